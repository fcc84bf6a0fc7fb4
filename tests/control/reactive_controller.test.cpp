// Tests of control/reactive_controller.hpp on the YuMi left arm (7 DoF) and a 6-DoF arm, in float and
// double: each row of the k table in a real scene, the command against an SVD oracle, closed-loop
// convergence and tracking, attached capsules, frames, limits, bad input, no allocation, robustness.
#include "rlfd/control/reactive_controller.hpp"
#include "rlfd/robot/yumi.hpp"

#include "control/control_test_support.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

namespace {

using Arm = rlfd::YumiLeftArm;
using rlfd::test::svd_damped_pinv;
using Vec7 = Eigen::Matrix<double, 7, 1>;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

Vec7 degrees(double a, double b, double c, double d, double e, double f, double g) {
  return (Vec7() << a, b, c, d, e, f, g).finished() * kDeg;
}
const Vec7 kHome = degrees(0, -130, 135, 30, 0, 40, 0);
const Vec7 kOther = degrees(-25, -95, 110, 5, 35, 55, 20);

rlfd::ReactiveControllerSettings<double> settings_snap() {
  rlfd::ReactiveControllerSettings<double> s;
  s.adaptation.recovery_time = 0.0;
  return s;
}

/// The task velocity v = K_e e + ẋ_n recomputed from the command's own pose error (ẋ_n left out: the
/// tests that compare the command switch the feed-forward off).
Eigen::Matrix<double, 6, 1> task_v(const rlfd::ReactiveController<Arm>::Command& c, const rlfd::ClikParams<double>& p) {
  Eigen::Matrix<double, 6, 1> v;
  v.head<3>() = p.gain_position * c.pose_error.head<3>();
  v.tail<3>() = p.gain_orientation * c.pose_error.tail<3>();
  return v;
}

/// The midpoint of the elbow link's capsule segment (capsule 3) for the arm at q.
Eigen::Vector3d elbow_midpoint(const Vec7& q) {
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data d;
  chain.forward_kinematics(q, d);
  Eigen::Vector3d a, b;
  chain.capsule_segment(d, 3, a, b);
  return 0.5 * (a + b);
}

/// An obstacle of radius r on the line from the elbow capsule's midpoint outward along `dir`, at the
/// largest distance along it where `pred(ESF_min)` holds for the arm at q (scanned inward in 1 mm steps).
template <typename Pred>
rlfd::Obstacle<double> obstacle_where(const Vec7& q, const Eigen::Vector3d& dir, double r, Pred pred, double* esf_out) {
  rlfd::SerialChain<Arm> chain;
  const Eigen::Vector3d mid = elbow_midpoint(q);
  rlfd::AvoidanceParams<double> ap;
  ap.rho0 = 0.3;
  rlfd::WholeArmAvoidance<Arm> av(ap, 1);
  for (double s = 1.5; s > 0.0; s -= 0.001) {
    rlfd::Obstacle<double> o;
    o.center = mid + s * dir.normalized();
    o.radius = r;
    av.evaluate(chain, q, Vec7::Zero(), &o, 1);
    if (pred(av.result().esf_min)) {
      if (esf_out) *esf_out = av.result().esf_min;
      return o;
    }
  }
  FAIL("no obstacle placement found");
  return {};
}

}  // namespace

TEMPLATE_TEST_CASE("Controller: the YuMi converges to a still target pose (no obstacles)", "[control][controller]",
                   float, double) {
  using S = TestType;
  using Q = Eigen::Matrix<S, 7, 1>;
  const auto model = rlfd::test::still_task<Arm, S>(kOther.cast<S>(), 3, 2);
  rlfd::ReactiveController<Arm, S> c(model);
  Q q = kHome.cast<S>();
  const S dt = S(0.001);
  typename rlfd::ReactiveController<Arm, S>::Command cmd;
  for (int i = 0; i < 4000; ++i) {
    cmd = c.step(S(0.5), q, nullptr, 0, dt);
    REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
    REQUIRE(cmd.mode == rlfd::ControlMode::kTask);
    REQUIRE(cmd.k == S(1));
    REQUIRE(c.chain().within_velocity_limits(cmd.qdot));
    q += cmd.qdot * dt;
  }
  const auto x = rlfd::test::tool_sample(c.chain(), q, S(0));
  const auto target = rlfd::test::tool_sample(rlfd::SerialChain<Arm, S>(), Q(kOther.cast<S>()), S(0));
  CHECK((x.template segment<3>(1) - target.template segment<3>(1)).norm() < S(1e-4));
  CHECK(rlfd::quat_angle(x.template tail<4>(), target.template tail<4>()) < S(1e-3));
  CHECK(c.chain().within_limits(q));
}

TEST_CASE("Controller: the YuMi tracks a moving target with the GMR feed-forward", "[control][controller]") {
  const auto model = rlfd::test::joint_path_task<Arm, double>(kHome, kOther, 6, 2, 0.01);
  auto s = rlfd::ReactiveControllerSettings<double>();
  const double T = 4.0;  // the model's t ∈ [0, 1] spans T seconds
  s.model_time_rate = 1.0 / T;
  rlfd::ReactiveController<Arm> c(model, s);
  auto s_no_ff = s;
  s_no_ff.clik.feed_forward = false;
  rlfd::ReactiveController<Arm> c_no_ff(model, s_no_ff);
  Vec7 q = kHome, q2 = kHome;
  const double dt = 0.001;
  double worst = 0, worst_no_ff = 0;
  for (int i = 0; i <= 4000; ++i) {
    const double t = i * dt / T;
    const auto& cmd = c.step(t, q, nullptr, 0, dt);
    const auto& cmd2 = c_no_ff.step(t, q2, nullptr, 0, dt);
    REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
    if (i > 200) {
      worst = std::max(worst, cmd.pose_error.head<3>().norm());
      worst_no_ff = std::max(worst_no_ff, cmd2.pose_error.head<3>().norm());
    }
    q += cmd.qdot * dt;
    q2 += cmd2.qdot * dt;
  }
  INFO("worst tracking error with feed-forward " << worst << " m, without " << worst_no_ff << " m");
  CHECK(worst < 2e-3);
  CHECK(worst < worst_no_ff);
  CHECK(c.command().pose_error.head<3>().norm() < 1e-3);
}

TEST_CASE("Controller: a varying model-time rate scales the feed-forward (set_time_rate)", "[control][controller]") {
  // The caller's clock runs the model time at r(t) = 0.6 + 0.4 sin(3t) (a task clock slowing and resuming):
  // with set_time_rate(r) the feed-forward is r ∂μ/∂t and the arm tracks the target; with the rate left at 1
  // it leads the target by (1 − r) ∂μ/∂t / K_e.
  const auto model = rlfd::test::joint_path_task<Arm, double>(kHome, kOther, 6, 2, 0.01);
  auto s = rlfd::ReactiveControllerSettings<double>();
  const double T = 4.0;
  s.model_time_rate = 1.0 / T;
  rlfd::ReactiveController<Arm> with_rate(model, s), without(model, s);
  CHECK_FALSE(with_rate.set_time_rate(-0.1));
  CHECK_FALSE(with_rate.set_time_rate(std::numeric_limits<double>::quiet_NaN()));
  CHECK(with_rate.time_rate() == 1.0);
  Vec7 q = kHome, q2 = kHome;
  const double dt = 0.001;
  double tau = 0, worst = 0, worst_without = 0;
  for (int i = 0; i <= 5000 && tau < 1.0; ++i) {
    const double r = 0.6 + 0.4 * std::sin(3 * i * dt);
    REQUIRE(with_rate.set_time_rate(r));
    const auto& cmd = with_rate.step(tau, q, nullptr, 0, dt);
    const auto& cmd2 = without.step(tau, q2, nullptr, 0, dt);
    REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
    if (i > 200) {
      worst = std::max(worst, cmd.pose_error.head<3>().norm());
      worst_without = std::max(worst_without, cmd2.pose_error.head<3>().norm());
    }
    q += cmd.qdot * dt;
    q2 += cmd2.qdot * dt;
    tau += r * dt / T;
  }
  INFO("worst tracking error with the rate " << worst << " m, without " << worst_without << " m");
  CHECK(worst < 2e-3);
  CHECK(worst < 0.5 * worst_without);
}

TEST_CASE("Controller, task row: q̇ = J† K_e e against the SVD pseudo-inverse", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 3);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  s.clik.gain_position = 0.5;  // small enough that no speed limit applies
  s.clik.gain_orientation = 0.5;
  rlfd::ReactiveController<Arm> c(model, s);
  const auto& cmd = c.step(0.3, kHome, nullptr, 0, 0.001);
  REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
  CHECK(cmd.mode == rlfd::ControlMode::kTask);
  CHECK(cmd.velocity_scale == 1.0);
  // The pose error from FK, independently of the controller's.
  const auto x = rlfd::test::tool_sample(c.chain(), kHome, 0.0);
  const auto xt = rlfd::test::tool_sample(c.chain(), kOther, 0.0);
  CHECK((cmd.pose_error.head<3>() - (xt.segment<3>(1) - x.segment<3>(1))).norm() < 1e-6);
  CHECK(std::abs(cmd.pose_error.tail<3>().norm() - rlfd::quat_angle(x.tail<4>(), xt.tail<4>())) < 1e-5);
  rlfd::SerialChain<Arm>::Jacobian J;
  c.chain().tool_jacobian(c.kinematics(), J);
  const Vec7 expect = svd_damped_pinv<7>(J, cmd.damping) * task_v(cmd, s.clik);
  CHECK((cmd.qdot - expect).norm() < 1e-9 * (1 + expect.norm()));
}

TEST_CASE("Controller, null-space row: ρ1 < ESF_min ≤ ρ0, q̇ = q̇_T + (I − J†J) q̇0, the tool keeps its motion",
          "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kHome, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  rlfd::ReactiveController<Arm> c(model, s);
  double esf = 0;
  const rlfd::Obstacle<double> o = obstacle_where(
      kHome, Eigen::Vector3d(0.2, 1.0, 0.3), 0.03, [](double e) { return e <= 0.26; }, &esf);
  REQUIRE(esf > 0.2);
  const auto& cmd = c.step(0.5, kHome, &o, 1, 0.001);
  REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
  CHECK(cmd.mode == rlfd::ControlMode::kNullSpace);
  CHECK(cmd.k == 1.0);
  CHECK(cmd.esf_min == Approx(esf).margin(1e-9));
  CHECK(cmd.esf_min_exact);
  const Vec7 qdot0 = c.avoidance().result().qdot0;
  REQUIRE(qdot0.norm() > 0);
  rlfd::SerialChain<Arm>::Jacobian J;
  c.chain().tool_jacobian(c.kinematics(), J);
  const Eigen::Matrix<double, 7, 6> P = svd_damped_pinv<7>(J, cmd.damping);
  const Vec7 expect = P * task_v(cmd, s.clik) + (Eigen::Matrix<double, 7, 7>::Identity() - P * J) * qdot0;
  CHECK((cmd.qdot - expect).norm() < 1e-9 * (1 + expect.norm()));
  // At the target the task velocity is 0: the tool does not move to first order, the arm does.
  CHECK((J * cmd.qdot).norm() <= 1e-9 * cmd.qdot.norm() + 1e-12);
  CHECK(cmd.qdot.norm() > 0);
}

TEST_CASE("Controller, variant row: ESF_min ≤ ρ1, k of Eq. (17), q̇ = k q̇_T + (I − k J†J) q̇0", "[control][controller]") {
  // A target a few millimetres away: inside the tube (σ ≈ 7 mm), so Eq. (17) applies.
  Vec7 q_near = kHome;
  q_near(0) += 0.2 * kDeg;
  const auto model = rlfd::test::still_task<Arm, double>(q_near, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  s.clik.gain_position = 0.2;
  s.clik.gain_orientation = 0.2;
  rlfd::ReactiveController<Arm> c(model, s);
  double e1 = 0, e2 = 0;
  const Eigen::Vector3d dir(0.2, 1.0, 0.3);
  const rlfd::Obstacle<double> o1 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.19; }, &e1);
  const rlfd::Obstacle<double> o2 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.12; }, &e2);
  const auto first = c.step(0.5, kHome, &o1, 1, 0.001);  // first cycle: k = k_last = 1
  CHECK(first.mode == rlfd::ControlMode::kVariant);
  CHECK(first.k == 1.0);
  // Same q and the arm's own motion left out (the measured q̇ = 0), so ESF_min is the scan's value.
  const auto& cmd = c.step(0.5, kHome, Vec7::Zero(), &o2, 1, 0.001);
  REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
  CHECK_FALSE(cmd.outside_tube);
  CHECK(cmd.pose_error.head<3>().norm() > 5e-4);
  CHECK(cmd.mode == rlfd::ControlMode::kVariant);
  CHECK(cmd.k == Approx(1.0 * e2 / first.esf_min));
  CHECK(cmd.esf_min == Approx(e2).margin(1e-9));
  rlfd::SerialChain<Arm>::Jacobian J;
  c.chain().tool_jacobian(c.kinematics(), J);
  const Eigen::Matrix<double, 7, 6> P = svd_damped_pinv<7>(J, cmd.damping);
  const Vec7 qdot0 = c.avoidance().result().qdot0;
  const Vec7 expect =
      cmd.k * (P * task_v(cmd, s.clik)) + (Eigen::Matrix<double, 7, 7>::Identity() - cmd.k * P * J) * qdot0;
  CHECK(cmd.velocity_scale == 1.0);
  CHECK((cmd.qdot - expect).norm() < 1e-9 * (1 + expect.norm()));
}

TEST_CASE("Controller with keep_orientation: the variant relaxes the position rows only", "[control][controller]") {
  // The same variant scene as above; with K = diag(k, k, k, 1, 1, 1) the tool's angular velocity is the
  // orientation task's own (J J† = I away from singularities), whatever q̇0 and k.
  Vec7 q_near = kHome;
  q_near(0) += 0.2 * kDeg;
  const auto model = rlfd::test::still_task<Arm, double>(q_near, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  s.clik.gain_position = 0.2;
  s.clik.gain_orientation = 0.2;
  s.keep_orientation = true;
  rlfd::ReactiveController<Arm> c(model, s);
  double e1 = 0, e2 = 0;
  const Eigen::Vector3d dir(0.2, 1.0, 0.3);
  const rlfd::Obstacle<double> o1 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.19; }, &e1);
  const rlfd::Obstacle<double> o2 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.08; }, &e2);
  c.step(0.5, kHome, Vec7::Zero(), &o1, 1, 0.001);
  const auto& cmd = c.step(0.5, kHome, Vec7::Zero(), &o2, 1, 0.001);
  REQUIRE(cmd.mode == rlfd::ControlMode::kVariant);
  REQUIRE(cmd.k < 0.9);
  REQUIRE(cmd.damping == 0.0);
  rlfd::SerialChain<Arm>::Jacobian J;
  c.chain().tool_jacobian(c.kinematics(), J);
  const Eigen::Matrix<double, 6, 1> v = task_v(cmd, s.clik);
  const Eigen::Matrix<double, 6, 1> xdot = J * cmd.qdot;
  CHECK((xdot.tail<3>() - v.tail<3>()).norm() <= 1e-9 * (1 + v.norm()));
  // The position rows: k v_p + (1 − k) J_p q̇0, the paper's Eq. (15) row by row.
  const Vec7 qdot0 = c.avoidance().result().qdot0;
  const Eigen::Vector3d expect_p = cmd.k * v.head<3>() + (1 - cmd.k) * (J.topRows<3>() * qdot0);
  CHECK((xdot.head<3>() - expect_p).norm() <= 1e-9 * (1 + expect_p.norm()));
}

TEST_CASE("Controller: ESF_min ≤ 0 stops; evade-only commands q̇0 alone", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  rlfd::Obstacle<double> o;
  o.center = elbow_midpoint(kHome) + Eigen::Vector3d(0, 0.05, 0);  // inside the elbow capsule's radius + its own
  o.radius = 0.05;
  rlfd::ReactiveController<Arm> stop(model, settings_snap());
  const auto& cmd = stop.step(0.5, kHome, &o, 1, 0.001);
  CHECK(cmd.status == rlfd::ControlStatus::kOk);
  CHECK(cmd.mode == rlfd::ControlMode::kStop);
  CHECK(cmd.esf_min <= 0);
  CHECK(cmd.qdot.norm() == 0.0);
  auto s = settings_snap();
  s.adaptation.on_contact = rlfd::ContactPolicy::kEvadeOnly;
  s.velocity_limit_scale = 1.0;
  rlfd::ReactiveController<Arm> evade(model, s);
  const auto& cmd2 = evade.step(0.5, kHome, &o, 1, 0.001);
  CHECK(cmd2.mode == rlfd::ControlMode::kVariant);
  CHECK(cmd2.k == 0.0);
  const Vec7 qdot0 = evade.avoidance().result().qdot0;
  REQUIRE(qdot0.norm() > 0);
  // q̇ = q̇0, up to the uniform speed-limit scale.
  CHECK((cmd2.qdot - cmd2.velocity_scale * qdot0).norm() <= 1e-12 * (1 + qdot0.norm()));
}

TEST_CASE("Controller: outside the tube while ESF_min ≤ ρ1 resets k towards 1, never above", "[control][controller]") {
  // The target is far from the start (outside the tube at once).
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  auto s = rlfd::ReactiveControllerSettings<double>();
  s.adaptation.recovery_time = 0.01;
  rlfd::ReactiveController<Arm> c(model, s);
  double e1 = 0, e2 = 0;
  const Eigen::Vector3d dir(0.2, 1.0, 0.3);
  const rlfd::Obstacle<double> o1 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.25; }, &e1);
  const rlfd::Obstacle<double> o2 = obstacle_where(
      kHome, dir, 0.03, [](double e) { return e <= 0.05; }, &e2);
  c.step(0.5, kHome, Vec7::Zero(), &o1, 1, 0.001);
  const auto cmd = c.step(0.5, kHome, Vec7::Zero(), &o2, 1, 0.001);
  CHECK(cmd.outside_tube);
  CHECK(cmd.tube_violation.maxCoeff() > 1.0);
  CHECK(cmd.mode == rlfd::ControlMode::kVariant);
  CHECK(cmd.tube_reset);
  CHECK(cmd.k == 1.0);  // k_last was 1: the reset holds it there instead of Eq. (17)'s e2/e1
  // Inside the tube (a still target at the current pose), the same scene follows Eq. (17).
  const auto model_here = rlfd::test::still_task<Arm, double>(kHome, 2, 2);
  rlfd::ReactiveController<Arm> inside(model_here, s);
  inside.step(0.5, kHome, Vec7::Zero(), &o1, 1, 0.001);
  const auto cmd2 = inside.step(0.5, kHome, Vec7::Zero(), &o2, 1, 0.001);
  CHECK_FALSE(cmd2.outside_tube);
  CHECK_FALSE(cmd2.tube_reset);
  CHECK(cmd2.k == Approx(e2 / inside.avoidance().result().esf_min_previous));
}

TEST_CASE("Controller: an attached capsule joins the collision model; detach_all removes it", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kHome, 2, 2);
  rlfd::ReactiveController<Arm> c(model, settings_snap());
  // A can held along the tool's z axis: 0.02 .. 0.14 m ahead of the TCP, radius 0.033.
  const Eigen::Vector3d p0(0, 0, 0.02), p1(0, 0, 0.14);
  REQUIRE(c.attach_capsule(p0, p1, 0.033) == 0);
  CHECK(c.attach_capsule(p0, p1, -1.0) == -1);
  rlfd::SerialChain<Arm>::Data d;
  c.chain().forward_kinematics(kHome, d);
  // An obstacle 0.1 m beyond the can's far end along the tool axis.
  rlfd::Obstacle<double> o;
  o.center = d.p_tool + d.R_tool * Eigen::Vector3d(0, 0, 0.14 + 0.033 + 0.1 + 0.02);
  o.radius = 0.02;
  const auto& cmd = c.step(0.5, kHome, Vec7::Zero(), &o, 1, 0.001);
  CHECK(cmd.closest_capsule == rlfd::ReactiveController<Arm>::num_arm_capsules);
  CHECK(cmd.closest_obstacle == 0);
  CHECK(cmd.closest_distance == Approx(0.1).margin(1e-9));
  CHECK(cmd.esf_min == Approx(0.1).margin(1e-9));  // nothing moves: the ESF is the distance
  CHECK(cmd.mode == rlfd::ControlMode::kVariant);
  c.detach_all();
  const auto& cmd2 = c.step(0.5, kHome, Vec7::Zero(), &o, 1, 0.001);
  CHECK(cmd2.closest_capsule < rlfd::ReactiveController<Arm>::num_arm_capsules);
  CHECK(cmd2.esf_min > 0.1);
  // The capacity is fixed at setup.
  auto s = settings_snap();
  s.attached_capsule_capacity = 1;
  rlfd::ReactiveController<Arm> one(model, s);
  CHECK(one.attach_capsule(p0, p1, 0.03) == 0);
  CHECK(one.attach_capsule(p0, p1, 0.03) == -1);
}

TEST_CASE("Controller: update_frames moves the target by the product of Gaussians (Eq. 4)", "[control][controller]") {
  // K = 1, P = 2: frame 0 broad (position variance 1), frame 1 tight (1e-4); a translation d of frame 1
  // moves the product's mean by d · (1/1e-4) / (1/1 + 1/1e-4).
  rlfd::TaskParameterizedGmm<double> m(1, 2, 8);
  const auto x = rlfd::test::tool_sample(rlfd::SerialChain<Arm>(), kHome, 0.5);
  for (int p = 0; p < 2; ++p) {
    m.means[0][static_cast<std::size_t>(p)] = x;
    Eigen::Matrix<double, 8, 8> cov = Eigen::Matrix<double, 8, 8>::Identity() * 1e-4;
    if (p == 0) cov.block<3, 3>(1, 1) = Eigen::Matrix3d::Identity();
    m.covariances[0][static_cast<std::size_t>(p)] = cov;
  }
  rlfd::ReactiveController<Arm> c(m, settings_snap());
  std::vector<rlfd::TaskFrame<double, 8>> frames(2, rlfd::TaskFrame<double, 8>());
  const Eigen::Vector3d shift(0.05, -0.02, 0.03);
  frames[1].b.segment<3>(1) = shift;
  CHECK(c.update_frames(frames) == rlfd::ControlStatus::kOk);
  const auto& cmd = c.step(0.5, kHome, nullptr, 0, 0.001);
  const double w = (1 / 1e-4) / (1.0 + 1 / 1e-4);
  CHECK((cmd.target_position - (x.segment<3>(1) + w * shift)).norm() < 1e-9);
  // A wrong count or a singular frame is refused and the frames kept.
  CHECK(c.update_frames(frames.data(), 1) == rlfd::ControlStatus::kInvalidFrame);
  auto bad = frames;
  bad[0].A.setZero();
  CHECK(c.update_frames(bad) == rlfd::ControlStatus::kInvalidFrame);
  const auto& cmd2 = c.step(0.5, kHome, nullptr, 0, 0.001);
  CHECK((cmd2.target_position - (x.segment<3>(1) + w * shift)).norm() < 1e-9);
  // A scaled frame is not rigid: refused with rigid_frames (the default), used without.
  auto scaled = frames;
  scaled[1].A *= 2.0;
  CHECK(c.update_frames(scaled) == rlfd::ControlStatus::kInvalidFrame);
  auto s = settings_snap();
  s.rigid_frames = false;
  rlfd::ReactiveController<Arm> general(m, s);
  CHECK(general.update_frames(scaled) == rlfd::ControlStatus::kOk);
  // Frame 1 maps local x to 2 x + b: its world Gaussian has mean 2 μ + b and variance 4 · 1e-4.
  const Eigen::Vector3d mu1 = 2.0 * x.segment<3>(1) + shift;
  const double w1 = (1 / 4e-4) / (1.0 + 1 / 4e-4);
  const auto& cmd3 = general.step(0.5, kHome, nullptr, 0, 0.001);
  CHECK((cmd3.target_position - ((1 - w1) * x.segment<3>(1) + w1 * mu1)).norm() < 1e-9);
}

TEST_CASE("Controller: joint position limits stop motion past them; speed limits scale q̇ uniformly",
          "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  s.clik.gain_position = 200;  // far beyond the speed limits
  s.clik.gain_orientation = 200;
  rlfd::ReactiveController<Arm> c(model, s);
  const auto& cmd = c.step(0.5, kHome, nullptr, 0, 0.001);
  CHECK(cmd.velocity_scale < 1.0);
  CHECK(c.chain().within_velocity_limits(cmd.qdot * (1 - 1e-12)));
  rlfd::SerialChain<Arm>::Jacobian J;
  c.chain().tool_jacobian(c.kinematics(), J);
  const Vec7 raw = svd_damped_pinv<7>(J, cmd.damping) * task_v(cmd, s.clik);
  CHECK((cmd.qdot - cmd.velocity_scale * raw).norm() < 1e-9 * raw.norm());  // the direction is kept
  // Joint 1 at its upper limit, the target beyond it: no motion further past the limit.
  Vec7 q_at = kOther;
  q_at(0) = Arm::q_max[0];
  Vec7 q_beyond = q_at;
  q_beyond(0) += 0.3;
  const auto model2 = rlfd::test::still_task<Arm, double>(q_beyond, 2, 2);
  rlfd::ReactiveController<Arm> c2(model2, settings_snap());
  Vec7 q = q_at;
  for (int i = 0; i < 500; ++i) {
    const auto& k = c2.step(0.5, q, nullptr, 0, 0.001);
    REQUIRE(q(0) + k.qdot(0) * 0.001 <= Arm::q_max[0] + 1e-12);
    q += k.qdot * 0.001;
  }
  CHECK(c2.command().position_limited_joints >= 1);
  CHECK(c2.chain().within_limits(q));
}

TEST_CASE("Controller: the joint acceleration bound limits each step's change of q̇, keeping its direction",
          "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  const double a_max = 10.0, dt = 0.001;
  s.joint_acceleration_limit = a_max;
  rlfd::ReactiveController<Arm> bounded(model, s);
  rlfd::SerialChain<Arm>::Jacobian J;
  Vec7 q = kHome, last = Vec7::Zero();
  int bound_active = 0;
  for (int i = 0; i < 2000; ++i) {
    const auto& c = bounded.step(0.5, q, nullptr, 0, dt);
    REQUIRE(c.status == rlfd::ControlStatus::kOk);
    REQUIRE(c.velocity_scale == 1.0);  // the bound keeps the arm below its speed limits here
    REQUIRE(c.position_limited_joints == 0);
    // The oracle: the unbounded law of the task row, q̇ = J† K_e e (SVD pseudo-inverse, the same damping).
    bounded.chain().tool_jacobian(bounded.kinematics(), J);
    const Vec7 wanted = svd_damped_pinv<7>(J, c.damping) * task_v(c, s.clik);
    const Vec7 change = c.qdot - last, wanted_change = wanted - last;
    REQUIRE(change.cwiseAbs().maxCoeff() <= a_max * dt * (1 + 1e-12));
    if (wanted_change.cwiseAbs().maxCoeff() > a_max * dt * (1 + 1e-6)) {
      ++bound_active;
      CHECK(c.acceleration_scale < 1.0);
      // Parallel to the change the unbounded law asks for, and as large as the bound allows.
      CHECK(change.dot(wanted_change) >= (1 - 1e-9) * change.norm() * wanted_change.norm());
      CHECK(change.cwiseAbs().maxCoeff() == Approx(a_max * dt).epsilon(1e-9));
    } else if (wanted_change.cwiseAbs().maxCoeff() < a_max * dt * (1 - 1e-6)) {
      CHECK((c.qdot - wanted).norm() <= 1e-9 * (1 + wanted.norm()));  // within the bound: the unbounded law
    }
    last = c.qdot;
    q += c.qdot * dt;
  }
  CHECK(bound_active > 10);  // the start from rest towards a far target is bounded
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data reached, target;
  chain.forward_kinematics(q, reached);
  chain.forward_kinematics(kOther, target);
  CHECK((reached.p_tool - target.p_tool).norm() < 1e-3);  // and still converges
  // The default is +inf: no bound, the paper's law (the other tests of the command run with it).
  CHECK(std::isinf(rlfd::ReactiveControllerSettings<double>{}.joint_acceleration_limit));
}

TEST_CASE("Controller: with the acceleration bound a protective stop brakes at it", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  auto s = settings_snap();
  const double a_max = 5.0, dt = 0.001;
  s.joint_acceleration_limit = a_max;
  rlfd::ReactiveController<Arm> c(model, s);
  Vec7 q = kHome;
  for (int i = 0; i < 400; ++i) q += c.step(0.5, q, nullptr, 0, dt).qdot * dt;  // moving towards kOther
  const Vec7 moving = c.command().qdot;
  REQUIRE(moving.cwiseAbs().maxCoeff() > 20 * a_max * dt);
  rlfd::Obstacle<double> o;
  o.center = elbow_midpoint(q);  // on the elbow link: ESF_min ≤ 0, the protective stop
  o.radius = 0.05;
  Vec7 last = moving;
  int steps = 0;
  while (last.norm() > 0 && steps < 10000) {
    const auto& k = c.step(0.5, q, &o, 1, dt);
    REQUIRE(k.mode == rlfd::ControlMode::kStop);
    REQUIRE((k.qdot - last).cwiseAbs().maxCoeff() <= a_max * dt * (1 + 1e-12));
    CHECK(k.qdot.dot(moving) >= 0);  // slows down along its motion, never reverses
    last = k.qdot;
    ++steps;
  }
  // Stopped in ceil(max |q̇_i| / (a dt)) cycles (the largest joint speed sets the pace).
  const int expected = static_cast<int>(std::ceil(moving.cwiseAbs().maxCoeff() / (a_max * dt)));
  CHECK(std::abs(steps - expected) <= 1);
}

TEST_CASE("Controller: saturation in the null space gives a held joint's share of the task to the others",
          "[control][controller]") {
  // Joint 1 at its upper limit, the target beyond it (as above). Without saturation the clamp loses joint 1's
  // share of the task velocity; with it the other six joints take it over: J q̇ = v (v from the command's own
  // pose error), joint 1 held, checked against the SVD damped pseudo-inverse of J without joint 1's column.
  Vec7 q_at = kOther;
  q_at(0) = Arm::q_max[0];
  Vec7 q_beyond = q_at;
  q_beyond(0) += 0.3;
  const auto model = rlfd::test::still_task<Arm, double>(q_beyond, 2, 2);
  auto s = settings_snap();
  s.clik.feed_forward = false;
  s.clik.gain_position = 0.5;  // no speed limit applies
  s.clik.gain_orientation = 0.5;
  rlfd::ReactiveController<Arm> plain(model, s);
  s.saturate_joint_limits = true;
  rlfd::ReactiveController<Arm> saturated(model, s);
  const auto& a = plain.step(0.5, q_at, nullptr, 0, 0.001);
  const auto& b = saturated.step(0.5, q_at, nullptr, 0, 0.001);
  REQUIRE(a.status == rlfd::ControlStatus::kOk);
  REQUIRE(b.status == rlfd::ControlStatus::kOk);
  REQUIRE(a.position_limited_joints == 1);
  CHECK(b.position_limited_joints == 1);
  CHECK(a.qdot(0) == 0.0);
  CHECK(b.qdot(0) == 0.0);
  rlfd::SerialChain<Arm>::Jacobian J;
  saturated.chain().tool_jacobian(saturated.kinematics(), J);
  const Eigen::Matrix<double, 6, 1> v = task_v(b, s.clik);
  rlfd::SerialChain<Arm>::Jacobian Js = J;
  Js.col(0).setZero();
  const Vec7 expected = svd_damped_pinv<7>(Js, 0.0) * v;
  CHECK((b.qdot - expected).norm() < 1e-9 * expected.norm());
  const double err_plain = (J * a.qdot - v).norm(), err_saturated = (J * b.qdot - v).norm();
  INFO("task velocity error: clamped " << err_plain << ", saturated " << err_saturated << ", |v| " << v.norm());
  CHECK(err_saturated < 1e-9 * v.norm());
  CHECK(err_plain > 0.1 * v.norm());
  // In a closed loop joint 1 never passes its limit.
  Vec7 q = q_at;
  for (int i = 0; i < 300; ++i) {
    const auto& k = saturated.step(0.5, q, nullptr, 0, 0.001);
    REQUIRE(q(0) + k.qdot(0) * 0.001 <= Arm::q_max[0] + 1e-12);
    q += k.qdot * 0.001;
  }
  CHECK(saturated.chain().within_limits(q));
}

TEST_CASE("Controller: bad input gives q̇ = 0 and a status naming it", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  rlfd::ReactiveController<Arm> c(model);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  rlfd::Obstacle<double> good;
  good.center = Eigen::Vector3d(2, 2, 2);
  good.radius = 0.1;
  auto expect_stop = [&](const rlfd::ReactiveController<Arm>::Command& cmd, rlfd::ControlStatus s) {
    CHECK(cmd.status == s);
    CHECK(cmd.mode == rlfd::ControlMode::kStop);
    CHECK(cmd.qdot.norm() == 0.0);
    CHECK(rlfd::is_failure(cmd.status));
  };
  expect_stop(c.step(nan, kHome, &good, 1, 0.001), rlfd::ControlStatus::kInvalidTime);
  expect_stop(c.step(0.5, kHome, &good, 1, 0.0), rlfd::ControlStatus::kInvalidTimeStep);
  expect_stop(c.step(0.5, kHome, &good, 1, inf), rlfd::ControlStatus::kInvalidTimeStep);
  Vec7 q = kHome;
  q(3) = nan;
  expect_stop(c.step(0.5, q, &good, 1, 0.001), rlfd::ControlStatus::kInvalidJointPosition);
  Vec7 qd = Vec7::Zero();
  qd(2) = inf;
  expect_stop(c.step(0.5, kHome, qd, &good, 1, 0.001), rlfd::ControlStatus::kInvalidJointVelocity);
  rlfd::Obstacle<double> bad = good;
  bad.velocity(1) = nan;
  expect_stop(c.step(0.5, kHome, &bad, 1, 0.001), rlfd::ControlStatus::kInvalidObstacle);
  bad = good;
  bad.radius = -0.1;
  expect_stop(c.step(0.5, kHome, &bad, 1, 0.001), rlfd::ControlStatus::kInvalidObstacle);
  expect_stop(c.step(0.5, kHome, &good, 17, 0.001), rlfd::ControlStatus::kTooManyObstacles);
  expect_stop(c.step(0.5, kHome, nullptr, 1, 0.001), rlfd::ControlStatus::kTooManyObstacles);
  CHECK(std::string(rlfd::to_string(rlfd::ControlStatus::kInvalidObstacle)) == "invalid_obstacle");
  // And then a good cycle works again.
  CHECK(c.step(0.5, kHome, &good, 1, 0.001).status == rlfd::ControlStatus::kOk);
}

TEST_CASE("Controller setup refuses bad settings and models, naming them", "[control][controller]") {
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  auto s = rlfd::ReactiveControllerSettings<double>();
  s.clik.gain_position = 0;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("gain_position"));
  s = {};
  s.clik.damping_max = -1;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("damping_max"));
  s = {};
  s.adaptation.rho1 = 0.5;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("rho0"));
  s = {};
  s.velocity_limit_scale = 1.5;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("velocity_limit_scale"));
  s = {};
  s.obstacle_capacity = -1;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("obstacle_capacity"));
  s = {};
  s.avoidance.alpha = -1;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("alpha"));
  s = {};
  s.joint_acceleration_limit = 0;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("joint_acceleration_limit"));
  s.joint_acceleration_limit = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("joint_acceleration_limit"));
  s = {};
  s.clik.max_correction_speed = -1;
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("max_correction_speed"));
  s = {};
  s.clik.max_correction_rate = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(model, s), Catch::Contains("max_correction_rate"));
  rlfd::TaskParameterizedGmm<double> wrong(2, 1, 3);
  CHECK_THROWS_WITH(rlfd::ReactiveController<Arm>(wrong), Catch::Contains("dimension 8"));
}

TEMPLATE_TEST_CASE("Controller: update_frames and step are noexcept and allocation-free",
                   "[control][controller][no_alloc]", float, double) {
  using S = TestType;
  using C = rlfd::ReactiveController<Arm, S>;
  const auto model = rlfd::test::joint_path_task<Arm, S>(kHome.cast<S>(), kOther.cast<S>(), 6, 3);
  C c(model);
  using Q = typename C::JointVector;
  const Q q_probe = Q::Zero();
  const S s_probe(0);
  const rlfd::Obstacle<S>* o_probe = nullptr;
  const typename C::Frame* f_probe = nullptr;
  static_assert(noexcept(c.step(s_probe, q_probe, o_probe, 0, s_probe)), "step is noexcept");
  static_assert(noexcept(c.update_frames(f_probe, 0)), "update_frames is noexcept");
  std::vector<rlfd::Obstacle<S>> obstacles(8);
  for (int i = 0; i < 8; ++i) {
    obstacles[static_cast<std::size_t>(i)].center = Eigen::Matrix<S, 3, 1>(S(0.3), S(0.1 * i), S(0.2));
    obstacles[static_cast<std::size_t>(i)].radius = S(0.03);
    obstacles[static_cast<std::size_t>(i)].velocity = Eigen::Matrix<S, 3, 1>(S(0), S(-0.2), S(0));
  }
  std::vector<typename C::Frame> frames(3, typename C::Frame());
  Q q = kHome.cast<S>();
  const S dt = S(0.001);
  c.step(S(0), q, obstacles.data(), 8, dt);
  RLFD_REQUIRE_NO_ALLOC {
    c.attach_capsule(Eigen::Matrix<S, 3, 1>(S(0), S(0), S(0.02)), Eigen::Matrix<S, 3, 1>(S(0), S(0), S(0.14)),
                     S(0.033));
    for (int i = 0; i < 200; ++i) {
      frames[1].b(1) = S(0.001) * S(i);
      frames[2].b(2) = S(-0.001) * S(i);
      c.update_frames(frames.data(), 3);
      const auto& cmd = c.step(S(i) / S(200), q, obstacles.data(), 8, dt);
      q += cmd.qdot * dt;
    }
    c.detach_all();
  }
  CHECK(c.command().status == rlfd::ControlStatus::kOk);
}

TEMPLATE_TEST_CASE("Controller for a 6-DoF arm converges to a still target", "[control][controller]", float, double) {
  using S = TestType;
  using Six = rlfd::test::SixDofArm;
  using Q = Eigen::Matrix<S, 6, 1>;
  Q q0, q1;
  q0 << S(0.2), S(-1.2), S(1.4), S(-1.5), S(-1.5), S(0.3);
  q1 << S(0.5), S(-1.0), S(1.2), S(-1.2), S(-1.4), S(0.6);
  const auto model = rlfd::test::still_task<Six, S>(q1, 2, 2);
  rlfd::ReactiveController<Six, S> c(model);
  Q q = q0;
  for (int i = 0; i < 4000; ++i) {
    const auto& cmd = c.step(S(0.5), q, nullptr, 0, S(0.001));
    REQUIRE(cmd.status == rlfd::ControlStatus::kOk);
    q += cmd.qdot * S(0.001);
  }
  CHECK(c.command().pose_error.norm() < S(1e-3));
}

TEST_CASE("Controller at a singular configuration: finite and bounded", "[control][controller]") {
  // The YuMi with joints 5 and 7 aligned (q5 = 0, the wrist singularity) and a target beyond reach.
  Vec7 q = kHome;
  q(5) = 0.0;
  const auto model = rlfd::test::still_task<Arm, double>(kOther, 2, 2);
  rlfd::ReactiveController<Arm> c(model);
  const auto& cmd = c.step(0.5, q, nullptr, 0, 0.001);
  CHECK(cmd.status == rlfd::ControlStatus::kOk);
  CHECK(cmd.qdot.allFinite());
  CHECK(c.chain().within_velocity_limits(cmd.qdot * (1 - 1e-12)));
  // A fully stretched arm (q = 0 is outside the limits of joint 2 on the YuMi; both still give bounded q̇).
  const auto& cmd2 = c.step(0.5, Vec7::Zero(), nullptr, 0, 0.001);
  CHECK(cmd2.qdot.allFinite());
  CHECK(c.chain().within_velocity_limits(cmd2.qdot * (1 - 1e-12)));
}

TEST_CASE("Controller robustness: seeded random calls never throw, q̇ finite and within the speed limits",
          "[control][controller][robustness]") {
  // RLFD_CONTROLLER_ROBUSTNESS_CALLS sets the count (CI: 1000000).
  long calls = 20000;
  if (const char* env = std::getenv("RLFD_CONTROLLER_ROBUSTNESS_CALLS")) calls = std::atol(env);
  const auto model = rlfd::test::joint_path_task<Arm, double>(kHome, kOther, 6, 3);
  auto s = rlfd::ReactiveControllerSettings<double>();
  s.attached_capsule_capacity = 2;
  rlfd::ReactiveController<Arm> c(model, s);
  rlfd::ReactiveController<Arm> clik(model, [] {
    auto s2 = rlfd::ReactiveControllerSettings<double>();
    s2.policy = rlfd::ControlPolicy::kClikOnly;
    s2.saturate_joint_limits = true;  // the saturation's re-solves meet q in and out of the limits too
    return s2;
  }());
  c.attach_capsule(Eigen::Vector3d(0, 0, 0.02), Eigen::Vector3d(0, 0, 0.14), 0.033);
  std::mt19937_64 rng(2026);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto sprinkle = [&](double x) {
    const double r = u(rng);
    return r < 0.002 ? nan : r < 0.004 ? inf : r < 0.005 ? -inf : x;
  };
  std::vector<rlfd::Obstacle<double>> obs(16);
  std::vector<rlfd::TaskFrame<double, 8>> frames(3, rlfd::TaskFrame<double, 8>());
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data d;
  long failures = 0;
  for (long call = 0; call < calls; ++call) {
    Vec7 q;
    const double kind = u(rng);
    for (int i = 0; i < 7; ++i) {
      const double lo = Arm::q_min[static_cast<std::size_t>(i)], hi = Arm::q_max[static_cast<std::size_t>(i)];
      q(i) = kind < 0.1 ? 0.0 : lo - 0.5 + (hi - lo + 1.0) * u(rng);  // singular, in and out of limits
      q(i) = sprinkle(q(i));
    }
    chain.forward_kinematics(kHome, d);
    const int n = static_cast<int>(u(rng) * 9);
    for (int o = 0; o < n; ++o) {
      auto& ob = obs[static_cast<std::size_t>(o)];
      const double where = u(rng);
      // Inside links, near, or far, at speeds up to 5 m/s.
      const Eigen::Vector3d around =
          where < 0.3 ? d.p[static_cast<std::size_t>(1 + o % 7)] : Eigen::Vector3d(0.3, 0.2, 0.2);
      const double spread = where < 0.3 ? 0.05 : where < 0.8 ? 0.5 : 20.0;
      for (int k = 0; k < 3; ++k) {
        ob.center(k) = sprinkle(around(k) + spread * (2 * u(rng) - 1));
        ob.velocity(k) = sprinkle(5.0 * (2 * u(rng) - 1));
      }
      ob.radius = sprinkle(u(rng) < 0.01 ? -0.1 : 0.2 * u(rng));
    }
    if (u(rng) < 0.05) {
      for (auto& f : frames) {
        Eigen::Vector4d qf(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1);
        if (qf.norm() < 1e-3) qf = Eigen::Vector4d(1, 0, 0, 0);
        f = rlfd::TaskFrame<double, 8>::from_pose(Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5),
                                                  Eigen::Vector4d(qf / qf.norm()));
        f.b(1) = sprinkle(f.b(1));
      }
      c.update_frames(frames);
      clik.update_frames(frames);
    }
    const double t = sprinkle(-0.5 + 2 * u(rng));
    const double dt = sprinkle(u(rng) < 0.01 ? -0.001 : 0.001 + 0.03 * u(rng));
    for (auto* ctrl : {&c, &clik}) {
      const auto& cmd = ctrl->step(t, q, obs.data(), n, dt);
      if (!cmd.qdot.allFinite() || !chain.within_velocity_limits(cmd.qdot * (1 - 1e-12))) {
        FAIL_CHECK("call " << call << ": q̇ " << cmd.qdot.transpose() << " status " << rlfd::to_string(cmd.status));
        ++failures;
      }
    }
  }
  CHECK(failures == 0);
}
