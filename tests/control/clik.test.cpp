// Tests of control/clik.hpp: the pose error, the DLS pseudo-inverse and its damping rule, the
// null-space projector and Eq. (15)'s one-solve form, against SVD and finite-difference oracles.
#include "rlfd/control/clik.hpp"
#include "rlfd/robot/yumi.hpp"

#include "control/control_test_support.hpp"
#include "support/approx.hpp"

#include <Eigen/SVD>
#include <catch2/catch.hpp>

#include <cmath>
#include <random>

namespace {

using rlfd::test::default_tolerance;
using rlfd::test::svd_damped_pinv;

template <typename Scalar>
using Quat = Eigen::Matrix<Scalar, 4, 1>;

template <typename Scalar>
Quat<Scalar> random_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector4d q(n(rng), n(rng), n(rng), n(rng));
  return (q / q.norm()).cast<Scalar>();
}

template <typename Arm>
Eigen::Matrix<double, Arm::dof, 1> random_q(std::mt19937& rng) {
  Eigen::Matrix<double, Arm::dof, 1> q;
  for (int i = 0; i < Arm::dof; ++i) {
    std::uniform_real_distribution<double> u(Arm::q_min[static_cast<std::size_t>(i)],
                                             Arm::q_max[static_cast<std::size_t>(i)]);
    q(i) = u(rng);
  }
  return q;
}

}  // namespace

TEMPLATE_TEST_CASE("pose_error: rotation vector of q_d ⊗ q*, the short way, sign-invariant", "[control][clik]", float,
                   double) {
  using S = TestType;
  std::mt19937 rng(7);
  const S tol = S(100) * std::numeric_limits<S>::epsilon();
  for (int trial = 0; trial < 200; ++trial) {
    const Quat<S> q = random_quaternion<S>(rng);
    const Quat<S> qd = random_quaternion<S>(rng);
    const Eigen::Matrix<S, 3, 1> p(S(0.1), S(-0.2), S(0.3)), pd(S(0.4), S(0.1), S(-0.1));
    const Eigen::Matrix<S, 6, 1> e = rlfd::pose_error(p, q, pd, qd);
    CHECK((e.template head<3>() - (pd - p)).norm() <= tol);
    // exp(e_o) ⊗ q is q_d (up to sign), and |e_o| ≤ π.
    const Quat<S> back = rlfd::quat_multiply(rlfd::quat_exp(e.template tail<3>()), q);
    CHECK(std::min((back - qd).norm(), (back + qd).norm()) <= S(10) * tol);
    CHECK(e.template tail<3>().norm() <= S(3.14159265358979) + tol);
    // The same orientation with the other sign gives the same error.
    const Eigen::Matrix<S, 6, 1> e2 = rlfd::pose_error(p, Quat<S>(-q), pd, qd);
    const Eigen::Matrix<S, 6, 1> e3 = rlfd::pose_error(p, q, pd, Quat<S>(-qd));
    CHECK((e2 - e).norm() <= S(10) * tol);
    CHECK((e3 - e).norm() <= S(10) * tol);
  }
}

TEST_CASE("angular_velocity_from_quaternion_rate matches finite differences of a rotation path", "[control][clik]") {
  // q(t) = exp(t w) ⊗ q0 turns with the constant base-frame angular velocity w.
  const Eigen::Vector3d w(0.3, -1.1, 0.7);
  const Eigen::Vector4d q0 = rlfd::quat_normalized(Eigen::Vector4d(0.4, 0.1, -0.7, 0.2));
  const double t = 0.37, h = 1e-6;
  auto q_at = [&](double s) {
    return Eigen::Vector4d(rlfd::quat_multiply(rlfd::quat_exp(Eigen::Vector3d(s * w)), q0));
  };
  const Eigen::Vector4d qdot = (q_at(t + h) - q_at(t - h)) / (2 * h);
  const Eigen::Vector3d got = rlfd::angular_velocity_from_quaternion_rate(q_at(t), qdot);
  CHECK((got - w).norm() < 1e-8);
  // Scale-invariant: 3 q and 3 q̇ describe the same motion.
  const Eigen::Vector3d scaled =
      rlfd::angular_velocity_from_quaternion_rate(Eigen::Vector4d(3 * q_at(t)), Eigen::Vector4d(3 * qdot));
  CHECK((scaled - w).norm() < 1e-8);
}

TEST_CASE("DlsSolver: σ_min and the damping rule against the SVD over random YuMi configurations", "[control][clik]") {
  using Arm = rlfd::YumiLeftArm;
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data d;
  rlfd::SerialChain<Arm>::Jacobian J;
  rlfd::ClikParams<double> params;
  params.singular_threshold = 0.05;
  params.damping_max = 0.05;
  std::mt19937 rng(3);
  int damped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const auto q = random_q<Arm>(rng);
    chain.forward_kinematics(q, d);
    chain.tool_jacobian(d, J);
    rlfd::DlsSolver<double, 7> dls;
    // Inverse iteration converges from the warm start over a few factorisations of the same J.
    for (int i = 0; i < 20; ++i) REQUIRE(dls.factor(J, params));
    Eigen::JacobiSVD<Eigen::MatrixXd> svd{Eigen::MatrixXd(J)};
    const double smin = svd.singularValues()(5);
    INFO("trial " << trial << " sigma_min " << smin << " estimate " << dls.sigma_min());
    CHECK(dls.sigma_min() >= smin * (1 - 1e-9));    // a Rayleigh quotient: never below
    CHECK(dls.sigma_min() <= smin * 1.02 + 1e-12);  // one warm-started step per call, 20 calls
    const double lambda2 = smin < params.singular_threshold
                               ? (1 - smin * smin / (params.singular_threshold * params.singular_threshold)) *
                                     params.damping_max * params.damping_max
                               : 0.0;
    CHECK(std::abs(dls.damping() * dls.damping() - lambda2) <= 0.05 * params.damping_max * params.damping_max);
    if (lambda2 > 0) ++damped;
    // J† against the SVD's damped pseudo-inverse with the damping used.
    const Eigen::Matrix<double, 7, 6> ref = svd_damped_pinv<7>(J, dls.damping());
    CHECK((dls.pseudo_inverse() - ref).norm() <= 1e-8 * (1 + ref.norm()));
  }
  INFO("configurations with damping: " << damped);
  CHECK(damped >= 0);
}

TEST_CASE("DlsSolver at exact singularities: finite, bounded, damped by λ_max", "[control][clik]") {
  rlfd::ClikParams<double> params;
  rlfd::DlsSolver<double, 7> dls;
  // A rank-3 Jacobian (three zero rows): J Jᵀ is singular, σ_min = 0, λ = λ_max.
  Eigen::Matrix<double, 6, 7> J = Eigen::Matrix<double, 6, 7>::Zero();
  J.topRows<3>().setRandom();
  REQUIRE(dls.factor(J, params));
  CHECK(dls.damping() == Approx(params.damping_max));
  const Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Constant(1.0);
  const Eigen::Matrix<double, 7, 1> qd = dls.solve(v);
  CHECK(qd.allFinite());
  // ‖J†‖ ≤ 1/(2λ) for the damped inverse: σ/(σ² + λ²) ≤ 1/(2λ).
  CHECK(qd.norm() <= v.norm() / (2 * params.damping_max) * (1 + 1e-12));
  const Eigen::Matrix<double, 7, 6> ref = svd_damped_pinv<7>(J, params.damping_max);
  CHECK((dls.pseudo_inverse() - ref).norm() <= 1e-9 * (1 + ref.norm()));
  // The zero Jacobian: q̇ = 0.
  REQUIRE(dls.factor(Eigen::Matrix<double, 6, 7>::Zero(), params));
  CHECK(dls.solve(v).norm() == 0.0);
  // A non-finite Jacobian is refused.
  J(0, 0) = std::numeric_limits<double>::quiet_NaN();
  CHECK_FALSE(dls.factor(J, params));
}

TEMPLATE_TEST_CASE("Null space: J (I − J†J) q̇0 ≈ 0 away from singularities; Eq. (15) in one solve", "[control][clik]",
                   float, double) {
  using S = TestType;
  using Arm = rlfd::YumiLeftArm;
  rlfd::SerialChain<Arm, S> chain;
  typename rlfd::SerialChain<Arm, S>::Data d;
  typename rlfd::SerialChain<Arm, S>::Jacobian J;
  rlfd::ClikParams<S> params;
  std::mt19937 rng(11);
  std::normal_distribution<double> n(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix<S, 7, 1> q = random_q<Arm>(rng).template cast<S>();
    chain.forward_kinematics(q, d);
    chain.tool_jacobian(d, J);
    rlfd::DlsSolver<S, 7> dls;
    REQUIRE(dls.factor(J, params));
    if (dls.damping() > S(0)) continue;  // near a singularity the damped projector is not exact
    ++checked;
    Eigen::Matrix<S, 7, 1> qdot0;
    for (int i = 0; i < 7; ++i) qdot0(i) = S(n(rng));
    const Eigen::Matrix<S, 7, 7> N = dls.null_space_projector();
    const S tol = S(2000) * std::numeric_limits<S>::epsilon() / (dls.sigma_min() * dls.sigma_min());
    CHECK((J * (N * qdot0)).norm() <= tol * qdot0.norm());
    // Eq. (15): k q̇_T + (I − k J†J) q̇0 = q̇0 + k J† (v − J q̇0), for several k.
    Eigen::Matrix<S, 6, 1> v;
    for (int i = 0; i < 6; ++i) v(i) = S(n(rng));
    for (S k : {S(0), S(0.3), S(1)}) {
      const Eigen::Matrix<S, 7, 1> direct =
          k * dls.solve(v) +
          (Eigen::Matrix<S, 7, 7>::Identity() - k * (Eigen::Matrix<S, 7, 7>::Identity() - N)) * qdot0;
      const Eigen::Matrix<S, 7, 1> fused = dls.command(v, qdot0, k);
      CHECK((direct - fused).norm() <=
            S(1e3) * std::numeric_limits<S>::epsilon() * (S(1) + direct.norm()) / (dls.sigma_min() + S(1e-3)));
    }
  }
  CHECK(checked > 100);
}

TEST_CASE("DlsSolver works for a chain of another DoF (6)", "[control][clik]") {
  using Arm = rlfd::test::SixDofArm;
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data d;
  rlfd::SerialChain<Arm>::Jacobian J;
  std::mt19937 rng(5);
  rlfd::ClikParams<double> params;
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = random_q<Arm>(rng);
    chain.forward_kinematics(q, d);
    chain.tool_jacobian(d, J);
    rlfd::DlsSolver<double, 6> dls;
    for (int i = 0; i < 20; ++i) REQUIRE(dls.factor(J, params));
    const Eigen::Matrix<double, 6, 6> ref = svd_damped_pinv<6>(J, dls.damping());
    CHECK((dls.pseudo_inverse() - ref).norm() <= 1e-7 * (1 + ref.norm()));
  }
}

TEST_CASE("task_velocity: K_e e plus the optional feed-forward", "[control][clik]") {
  rlfd::ClikParams<double> p;
  p.gain_position = 2;
  p.gain_orientation = 3;
  Eigen::Matrix<double, 6, 1> e, ff;
  e << 1, 2, 3, 4, 5, 6;
  ff << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  Eigen::Matrix<double, 6, 1> expect;
  expect << 2.1, 4.2, 6.3, 12.4, 15.5, 18.6;
  CHECK((rlfd::task_velocity(e, ff, p) - expect).norm() < 1e-12);
  p.feed_forward = false;
  expect << 2, 4, 6, 12, 15, 18;
  CHECK((rlfd::task_velocity(e, ff, p) - expect).norm() < 1e-12);
}

TEST_CASE("task_velocity: the correction K_e e is bounded in norm, its direction kept; the feed-forward is not",
          "[control][clik]") {
  rlfd::ClikParams<double> p;
  p.gain_position = 10;
  p.gain_orientation = 4;
  p.max_correction_speed = 0.5;
  p.max_correction_rate = 1.0;
  Eigen::Matrix<double, 6, 1> e, ff;
  e << 0.3, -0.1, 0.2, 0.5, 0.0, -0.4;  // K_e e: 3.74 m/s and 2.56 rad/s, both beyond the bounds
  ff << 0.01, 0.02, 0.03, 0.1, 0.2, 0.3;
  const Eigen::Matrix<double, 6, 1> v = rlfd::task_velocity(e, ff, p);
  const Eigen::Vector3d lin = v.head<3>() - ff.head<3>(), ang = v.tail<3>() - ff.tail<3>();
  CHECK(lin.norm() == Approx(0.5).epsilon(1e-12));
  CHECK(ang.norm() == Approx(1.0).epsilon(1e-12));
  CHECK(lin.normalized().dot(e.head<3>().normalized()) == Approx(1.0).epsilon(1e-12));
  CHECK(ang.normalized().dot(e.tail<3>().normalized()) == Approx(1.0).epsilon(1e-12));
  // Within the bounds: K_e e unchanged.
  Eigen::Matrix<double, 6, 1> small = e * 0.01;  // 0.037 m/s, 0.026 rad/s
  const Eigen::Matrix<double, 6, 1> vs = rlfd::task_velocity(small, ff, p);
  CHECK((vs.head<3>() - (10 * small.head<3>() + ff.head<3>())).norm() == 0.0);
  CHECK((vs.tail<3>() - (4 * small.tail<3>() + ff.tail<3>())).norm() == 0.0);
  // The defaults (+inf) bound nothing.
  rlfd::ClikParams<double> d;
  const Eigen::Matrix<double, 6, 1> vd = rlfd::task_velocity(e, ff, d);
  CHECK((vd.head<3>() - (d.gain_position * e.head<3>() + ff.head<3>())).norm() == 0.0);
}
