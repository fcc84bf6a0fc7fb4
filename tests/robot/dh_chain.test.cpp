// SerialChain and DynamicSerialChain: a 3-DoF planar arm against its closed form (float and double),
// the run-time chain against the compile-time one, limits helpers, bad-input handling, no allocation.
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"

#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace {

constexpr double kL1 = 0.5, kL2 = 0.35, kL3 = 0.2;

/// A planar RRR arm in the x–y plane: all alpha = 0, d = 0.
struct PlanarArm {
  static constexpr int dof = 3;
  static constexpr std::array<rlfd::DhRow, 3> dh{{{kL1, 0.0, 0.0, 0.0}, {kL2, 0.0, 0.0, 0.0}, {kL3, 0.0, 0.0, 0.0}}};
  static constexpr rlfd::FixedTransform base = rlfd::kIdentityTransform;
  static constexpr rlfd::FixedTransform tool = rlfd::translation_transform(0.1, 0.0, 0.0);
  static constexpr std::array<double, 3> q_min{-1.0, -2.0, -3.0};
  static constexpr std::array<double, 3> q_max{1.0, 2.0, 3.0};
  static constexpr std::array<double, 3> qd_max{0.5, 1.0, 1.5};
  // Link k spans from joint k to joint k+1: from (-L_k, 0, 0) to (0, 0, 0) in DH frame k.
  static constexpr std::array<rlfd::CapsuleSpec, 3> capsules{{{1, {-kL1, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.05},
                                                              {2, {-kL2, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.04},
                                                              {3, {-kL3, 0.0, 0.0}, {0.1, 0.0, 0.0}, 0.03}}};
};

template <typename Scalar>
Scalar tol() {
  return Scalar(64) * std::numeric_limits<Scalar>::epsilon();
}

}  // namespace

TEMPLATE_TEST_CASE("planar 3-DoF arm matches its closed form", "[robot][dh_chain]", double, float) {
  using Scalar = TestType;
  using Chain = rlfd::SerialChain<PlanarArm, Scalar>;
  STATIC_REQUIRE(Chain::dof == 3);
  STATIC_REQUIRE(Chain::num_capsules == 3);
  const Chain chain;
  typename Chain::Data data;
  typename Chain::Jacobian J;
  typename Chain::LinearJacobian Jp;
  std::mt19937 rng(3u);
  std::uniform_real_distribution<double> angle(-4.0, 4.0);
  std::uniform_real_distribution<double> rate(-2.0, 2.0);
  const double L3t = kL3 + 0.1;  // last link plus the tool offset
  for (int trial = 0; trial < 500; ++trial) {
    const double q1 = angle(rng), q2 = angle(rng), q3 = angle(rng);
    const double d1 = rate(rng), d2 = rate(rng), d3 = rate(rng);
    typename Chain::JointVector q(static_cast<Scalar>(q1), static_cast<Scalar>(q2), static_cast<Scalar>(q3));
    typename Chain::JointVector qd(static_cast<Scalar>(d1), static_cast<Scalar>(d2), static_cast<Scalar>(d3));
    // Use the rounded angles in the closed form so that float is compared fairly.
    const double a1 = static_cast<double>(q(0)), a12 = a1 + static_cast<double>(q(1)),
                 a123 = a12 + static_cast<double>(q(2));
    const Eigen::Vector3d o1(kL1 * std::cos(a1), kL1 * std::sin(a1), 0.0);
    const Eigen::Vector3d o2 = o1 + Eigen::Vector3d(kL2 * std::cos(a12), kL2 * std::sin(a12), 0.0);
    const Eigen::Vector3d tip = o2 + Eigen::Vector3d(L3t * std::cos(a123), L3t * std::sin(a123), 0.0);
    Eigen::Matrix<double, 6, 3> J_cf = Eigen::Matrix<double, 6, 3>::Zero();
    J_cf.row(0) << -(tip(1)), -(tip(1) - o1(1)), -(tip(1) - o2(1));
    J_cf.row(1) << tip(0), tip(0) - o1(0), tip(0) - o2(0);
    J_cf.row(5) << 1.0, 1.0, 1.0;
    Eigen::Matrix3d R_cf;
    R_cf << std::cos(a123), -std::sin(a123), 0.0, std::sin(a123), std::cos(a123), 0.0, 0.0, 0.0, 1.0;

    chain.forward_kinematics(q, data);
    chain.tool_jacobian(data, J);
    chain.frame_velocities(qd, data);
    INFO("trial " << trial);
    const double t = static_cast<double>(tol<Scalar>());
    RLFD_CHECK_APPROX(data.p[1].template cast<double>(), o1, t, 0.0);
    RLFD_CHECK_APPROX(data.p[2].template cast<double>(), o2, t, 0.0);
    RLFD_CHECK_APPROX(data.p_tool.template cast<double>(), tip, t, 0.0);
    RLFD_CHECK_APPROX(data.R_tool.template cast<double>(), R_cf, t, 0.0);
    RLFD_CHECK_APPROX(J.template cast<double>(), J_cf, t, 0.0);
    // Velocity of the tip = J qdot; angular velocity of frame 3 = sum of rates about z.
    const Eigen::Vector3d qdd = qd.template cast<double>();
    const Eigen::Vector3d w3(0.0, 0.0, qdd.sum());
    RLFD_CHECK_APPROX(data.w[3].template cast<double>(), w3, t, 0.0);
    const Eigen::Vector3d v_tip = J_cf.topRows<3>() * qdd;
    RLFD_CHECK_APPROX(chain.point_velocity(data, 3, data.p_tool).template cast<double>(), v_tip, 4 * t, 0.0);
    // Point Jacobian of the elbow (frame 2 origin): only joint 1 moves it.
    chain.point_jacobian(data, 2, data.p[2], Jp);
    Eigen::Matrix<double, 3, 3> Jp_cf = Eigen::Matrix3d::Zero();
    Jp_cf(0, 0) = -o2(1);
    Jp_cf(1, 0) = o2(0);
    Jp_cf(0, 1) = -(o2(1) - o1(1));
    Jp_cf(1, 1) = o2(0) - o1(0);
    RLFD_CHECK_APPROX(Jp.template cast<double>(), Jp_cf, t, 0.0);
    // Capsule 2 = the segment joint 2 -> joint 3.
    typename Chain::Vector3 a, b;
    chain.capsule_segment(data, 1, a, b);
    RLFD_CHECK_APPROX(a.template cast<double>(), o1, t, 0.0);
    RLFD_CHECK_APPROX(b.template cast<double>(), o2, t, 0.0);
  }
}

TEMPLATE_TEST_CASE("limit helpers", "[robot][dh_chain][limits]", double, float) {
  using Scalar = TestType;
  using Chain = rlfd::SerialChain<PlanarArm, Scalar>;
  using V = typename Chain::JointVector;
  const Chain chain;
  CHECK(chain.within_limits(V(Scalar(0), Scalar(0), Scalar(0))));
  CHECK(chain.within_limits(V(Scalar(1), Scalar(-2), Scalar(3))));  // on the boundary is inside
  CHECK_FALSE(chain.within_limits(V(Scalar(1.001), Scalar(0), Scalar(0))));
  CHECK_FALSE(chain.within_limits(V(Scalar(0), Scalar(0), Scalar(-3.5))));
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK_FALSE(chain.within_limits(V(Scalar(0), nan, Scalar(0))));

  const V clamped = chain.clamp_position(V(Scalar(5), Scalar(-5), nan));
  CHECK(clamped(0) == Scalar(1));
  CHECK(clamped(1) == Scalar(-2));
  CHECK(clamped(2) == Scalar(0));  // NaN -> middle of the range
  CHECK(chain.within_limits(clamped));
  const V inside(Scalar(0.25), Scalar(-0.5), Scalar(2));
  CHECK(chain.clamp_position(inside) == inside);

  const V vel = chain.clamp_velocity(V(Scalar(3), Scalar(-0.5), nan));
  CHECK(vel(0) == Scalar(0.5));
  CHECK(vel(1) == Scalar(-0.5));
  CHECK(vel(2) == Scalar(0));
  CHECK(chain.within_velocity_limits(vel));
  CHECK_FALSE(chain.within_velocity_limits(V(Scalar(0), Scalar(1.5), Scalar(0))));

  // An infinite entry is as invalid as a NaN: the middle of the range, a zero velocity.
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  const V clamped_inf = chain.clamp_position(V(inf, -inf, Scalar(2)));
  CHECK(clamped_inf(0) == Scalar(0));
  CHECK(clamped_inf(1) == Scalar(0));
  CHECK(clamped_inf(2) == Scalar(2));
  const V vel_inf = chain.clamp_velocity(V(inf, -inf, Scalar(0.25)));
  CHECK(vel_inf(0) == Scalar(0));
  CHECK(vel_inf(1) == Scalar(0));
  CHECK(vel_inf(2) == Scalar(0.25));

  // Margin: the smallest distance to a limit, negative outside.
  CHECK(chain.limit_margin(V(Scalar(0), Scalar(0), Scalar(0))) == Scalar(1));
  CHECK(std::abs(chain.limit_margin(V(Scalar(0.75), Scalar(0), Scalar(0))) - Scalar(0.25)) < tol<Scalar>());
  CHECK(chain.limit_margin(V(Scalar(0), Scalar(-2.5), Scalar(0))) < Scalar(0));
}

TEST_CASE("bad indices give NaN, never a crash; out-of-limit q is fine for FK", "[robot][dh_chain]") {
  using Chain = rlfd::SerialChain<PlanarArm, double>;
  const Chain chain;
  Chain::Data data;
  chain.forward_kinematics(Chain::JointVector(10.0, -10.0, 20.0), data);  // far outside the limits
  CHECK(data.p_tool.allFinite());
  CHECK(std::abs(data.R_tool.determinant() - 1.0) < 1e-12);
  Chain::LinearJacobian J;
  chain.point_jacobian(data, 4, data.p_tool, J);
  CHECK(J.array().isNaN().all());
  chain.point_jacobian(data, -1, data.p_tool, J);
  CHECK(J.array().isNaN().all());
  chain.point_jacobian(data, 0, data.p_tool, J);  // frame 0: nothing moves it
  CHECK(J.isZero(0.0));
  Chain::Vector3 a, b;
  chain.capsule_segment(data, 3, a, b);
  CHECK(a.array().isNaN().all());
  CHECK(b.array().isNaN().all());
  CHECK(std::isnan(chain.capsule_radius(-1)));
  CHECK(chain.capsule_frame(7) == -1);
  CHECK(chain.capsule_radius(2) == 0.03);
  // NaN in q propagates as NaN (the caller sees it), it does not crash.
  chain.forward_kinematics(Chain::JointVector(std::nan(""), 0.0, 0.0), data);
  CHECK_FALSE(data.p_tool.allFinite());
}

namespace {

rlfd::DynamicChainSpec yumi_spec() {
  using M = rlfd::YumiLeftArm;
  rlfd::DynamicChainSpec spec;
  spec.dh.assign(M::dh.begin(), M::dh.end());
  spec.base = M::base;
  spec.tool = M::tool;
  spec.q_min.assign(M::q_min.begin(), M::q_min.end());
  spec.q_max.assign(M::q_max.begin(), M::q_max.end());
  spec.qd_max.assign(M::qd_max.begin(), M::qd_max.end());
  spec.capsules.assign(M::capsules.begin(), M::capsules.end());
  return spec;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEMPLATE_TEST_CASE("DynamicSerialChain reproduces the compile-time chain", "[robot][dh_chain][dynamic]", double,
                   float) {
  using Scalar = TestType;
  using Static = rlfd::SerialChain<rlfd::YumiLeftArm, Scalar>;
  using Dynamic = rlfd::DynamicSerialChain<Scalar>;
  const Static fixed;
  const Dynamic dyn(yumi_spec());
  REQUIRE(dyn.dof() == 7);
  REQUIRE(dyn.num_capsules() == 8);
  typename Static::Data sd;
  typename Dynamic::Data dd = dyn.make_data();
  typename Static::Jacobian sJ;
  typename Dynamic::Jacobian dJ(6, 7);
  typename Static::LinearJacobian sJp;
  typename Dynamic::LinearJacobian dJp(3, 7);
  std::mt19937 rng(11u);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    typename Static::JointVector q, qd;
    for (int i = 0; i < 7; ++i) {
      q(i) = Scalar(u(rng));
      qd(i) = Scalar(u(rng));
    }
    const typename Dynamic::JointVector qx = q, qdx = qd;
    fixed.forward_kinematics(q, sd);
    fixed.tool_jacobian(sd, sJ);
    fixed.frame_velocities(qd, sd);
    REQUIRE(dyn.forward_kinematics(qx, dd));
    REQUIRE(dyn.tool_jacobian(dd, dJ));
    REQUIRE(dyn.frame_velocities(qdx, dd));
    // Same algorithm, same operations: bitwise equal is expected, allow a few ulps anyway.
    const double t = static_cast<double>(tol<Scalar>());
    RLFD_CHECK_APPROX(dd.p_tool, sd.p_tool, t, t);
    RLFD_CHECK_APPROX(dd.R_tool, sd.R_tool, t, t);
    RLFD_CHECK_APPROX(dJ, sJ, t, t);
    for (std::size_t k = 0; k <= 7; ++k) {
      RLFD_CHECK_APPROX(dd.v[k], sd.v[k], t, t);
      RLFD_CHECK_APPROX(dd.w[k], sd.w[k], t, t);
    }
    for (int c = 0; c < 8; ++c) {
      typename Static::Vector3 a1, b1, a2, b2;
      fixed.capsule_segment(sd, c, a1, b1);
      dyn.capsule_segment(dd, c, a2, b2);
      RLFD_CHECK_APPROX(a1, a2, t, t);
      RLFD_CHECK_APPROX(b1, b2, t, t);
      CHECK(fixed.capsule_radius(c) == dyn.capsule_radius(c));
      fixed.point_jacobian(sd, fixed.capsule_frame(c), b1, sJp);
      REQUIRE(dyn.point_jacobian(dd, dyn.capsule_frame(c), b1, dJp));
      RLFD_CHECK_APPROX(dJp, sJp, t, t);
    }
    CHECK(dyn.within_limits(qx) == fixed.within_limits(q));
  }
}

TEST_CASE("DynamicSerialChain: size mismatches are reported, not crashed on", "[robot][dh_chain][dynamic]") {
  const rlfd::DynamicSerialChain<double> dyn(yumi_spec());
  auto data = dyn.make_data();
  Eigen::VectorXd q6 = Eigen::VectorXd::Zero(6);
  CHECK_FALSE(dyn.forward_kinematics(q6, data));
  CHECK_FALSE(dyn.within_limits(q6));
  rlfd::DynamicSerialChain<double>::Data empty;
  CHECK_FALSE(dyn.forward_kinematics(Eigen::VectorXd::Zero(7), empty));
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 5);
  CHECK_FALSE(dyn.tool_jacobian(data, J));
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, 7);
  CHECK_FALSE(dyn.point_jacobian(data, 9, Eigen::Vector3d::Zero(), Jp));
  CHECK(Jp.array().isNaN().all());
}

TEST_CASE("DynamicSerialChain: setup errors name the input", "[robot][dh_chain][dynamic]") {
  using rlfd::DynamicSerialChain;
  CHECK(error_of([] { DynamicSerialChain<double>{rlfd::DynamicChainSpec{}}; }).find("empty") != std::string::npos);
  {
    auto spec = yumi_spec();
    spec.dh[3].d = std::numeric_limits<double>::infinity();
    const std::string msg = error_of([&] { DynamicSerialChain<double>{spec}; });
    CHECK(msg.find("DH row 4 d") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.q_max.pop_back();
    const std::string msg = error_of([&] { DynamicSerialChain<double>{spec}; });
    CHECK(msg.find("q_max has 6 entries") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.q_min[1] = 3.0;
    const std::string msg = error_of([&] { DynamicSerialChain<double>{spec}; });
    CHECK(msg.find("joint 2 has q_min > q_max") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.qd_max[6] = 0.0;
    CHECK(error_of([&] { DynamicSerialChain<double>{spec}; }).find("qd_max of joint 7") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.capsules[5].frame = 8;
    const std::string msg = error_of([&] { DynamicSerialChain<double>{spec}; });
    CHECK(msg.find("capsule 5 names frame 8") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.capsules[0].radius = -0.1;
    CHECK(error_of([&] { DynamicSerialChain<double>{spec}; }).find("capsule 0") != std::string::npos);
  }
  {
    auto spec = yumi_spec();
    spec.base.rotation[4] = std::nan("");
    CHECK(error_of([&] { DynamicSerialChain<double>{spec}; }).find("base rotation entry 4") != std::string::npos);
  }
  {  // no limits at all is allowed: unlimited joints
    rlfd::DynamicChainSpec spec;
    spec.dh = {{0.3, 0.0, 0.0, 0.0}};
    const DynamicSerialChain<double> chain(spec);
    CHECK(chain.within_limits(Eigen::VectorXd::Constant(1, 1e6)));
  }
}

TEST_CASE("DynamicSerialChain online calls do not allocate", "[robot][dh_chain][dynamic][no_alloc]") {
  const rlfd::DynamicSerialChain<double> dyn(yumi_spec());
  auto data = dyn.make_data();
  Eigen::Matrix<double, 6, Eigen::Dynamic> J(6, 7);
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp(3, 7);
  const Eigen::VectorXd q = Eigen::VectorXd::Constant(7, 0.2);
  const Eigen::Matrix<double, 7, 1> q_fixed = q;  // a fixed-size vector binds to the Ref as well
  Eigen::Vector3d a, b;
  bool ok = true;
  RLFD_REQUIRE_NO_ALLOC {
    ok = ok && dyn.forward_kinematics(q, data);
    ok = ok && dyn.forward_kinematics(q_fixed, data);
    ok = ok && dyn.tool_jacobian(data, J);
    ok = ok && dyn.frame_velocities(q, data);
    for (int c = 0; c < dyn.num_capsules(); ++c) {
      dyn.capsule_segment(data, c, a, b);
      ok = ok && dyn.point_jacobian(data, dyn.capsule_frame(c), b, Jp);
    }
    ok = ok && dyn.within_limits(q);
  }
  CHECK(ok);
}

// ------------------------------------------------------------------------------------------------
// A chain with general twists, offsets, base and tool, against the naive product of 4x4 DH matrices.

namespace {

struct SkewArm {
  static constexpr int dof = 5;
  static constexpr std::array<rlfd::DhRow, 5> dh{{{0.1, 0.3, 0.2, 0.1},
                                                  {-0.25, -1.2, 0.0, -0.7},
                                                  {0.0, 1.5707963267948966, 0.15, 0.0},
                                                  {0.3, 2.9, -0.05, 1.0},
                                                  {0.05, -1.5707963267948966, 0.12, 3.0}}};
  // base: rotation about (1,1,1)/sqrt(3) by 120 degrees (a permutation) and a shift
  static constexpr rlfd::FixedTransform base{{0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}, {0.2, -0.1, 0.5}};
  // tool: rotation about x by 90 degrees and a shift
  static constexpr rlfd::FixedTransform tool{{1.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0}, {0.01, 0.02, 0.08}};
  static constexpr std::array<double, 5> q_min{-3, -3, -3, -3, -3};
  static constexpr std::array<double, 5> q_max{3, 3, 3, 3, 3};
  static constexpr std::array<double, 5> qd_max{1, 1, 1, 1, 1};
  static constexpr std::array<rlfd::CapsuleSpec, 1> capsules{{{5, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.1}, 0.02}}};
};

Eigen::Matrix4d dh_matrix(const rlfd::DhRow& r, double q) {
  const double th = q + r.theta_offset;
  Eigen::Matrix4d Rz = Eigen::Matrix4d::Identity(), Tz = Eigen::Matrix4d::Identity(), Tx = Eigen::Matrix4d::Identity(),
                  Rx = Eigen::Matrix4d::Identity();
  Rz(0, 0) = std::cos(th);
  Rz(0, 1) = -std::sin(th);
  Rz(1, 0) = std::sin(th);
  Rz(1, 1) = std::cos(th);
  Tz(2, 3) = r.d;
  Tx(0, 3) = r.a;
  Rx(1, 1) = std::cos(r.alpha);
  Rx(1, 2) = -std::sin(r.alpha);
  Rx(2, 1) = std::sin(r.alpha);
  Rx(2, 2) = std::cos(r.alpha);
  return Rz * Tz * Tx * Rx;
}

Eigen::Matrix4d homogeneous(const rlfd::FixedTransform& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T(r, c) = t.rotation[static_cast<std::size_t>(3 * r + c)];
    T(r, 3) = t.translation[static_cast<std::size_t>(r)];
  }
  return T;
}

}  // namespace

TEMPLATE_TEST_CASE("general DH chain matches the naive 4x4 product, FD Jacobians", "[robot][dh_chain]", double, float) {
  using Scalar = TestType;
  using Chain = rlfd::SerialChain<SkewArm, Scalar>;
  const Chain chain;
  const rlfd::DynamicSerialChain<double> dyn(rlfd::DynamicChainSpec{
      std::vector<rlfd::DhRow>(SkewArm::dh.begin(), SkewArm::dh.end()), SkewArm::base, SkewArm::tool, {}, {}, {}, {}});
  typename Chain::Data data;
  typename Chain::Jacobian J;
  std::mt19937 rng(5u);
  std::uniform_real_distribution<double> u(-3.5, 3.5);
  const double t = std::max(1e-13, static_cast<double>(Scalar(256) * std::numeric_limits<Scalar>::epsilon()));
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Matrix<double, 5, 1> qd;
    for (int i = 0; i < 5; ++i) qd(i) = u(rng);
    const typename Chain::JointVector q = qd.cast<Scalar>();
    const Eigen::Matrix<double, 5, 1> qr = q.template cast<double>();  // the rounded angles
    chain.forward_kinematics(q, data);
    chain.tool_jacobian(data, J);
    Eigen::Matrix4d T = homogeneous(SkewArm::base);
    INFO("trial " << trial);
    for (std::size_t k = 0; k <= 5; ++k) {
      if (k > 0) T = T * dh_matrix(SkewArm::dh[k - 1], qr(static_cast<Eigen::Index>(k - 1)));
      RLFD_CHECK_APPROX(data.R[k].template cast<double>(), (T.topLeftCorner<3, 3>()), t, 0.0);
      RLFD_CHECK_APPROX(data.p[k].template cast<double>(), (T.topRightCorner<3, 1>()), t, 0.0);
    }
    const Eigen::Matrix4d T_tool = T * homogeneous(SkewArm::tool);
    RLFD_CHECK_APPROX(data.R_tool.template cast<double>(), (T_tool.topLeftCorner<3, 3>()), t, 0.0);
    RLFD_CHECK_APPROX(data.p_tool.template cast<double>(), (T_tool.topRightCorner<3, 1>()), t, 0.0);
    if (std::is_same<Scalar, double>::value) {
      // Tool Jacobian by central differences of the naive product (position and rotation).
      auto tool_position = [&](const Eigen::VectorXd& x) -> Eigen::VectorXd {
        Eigen::Matrix4d M = homogeneous(SkewArm::base);
        for (std::size_t k = 0; k < 5; ++k) M = M * dh_matrix(SkewArm::dh[k], x(static_cast<Eigen::Index>(k)));
        return (M * homogeneous(SkewArm::tool)).topRightCorner<3, 1>();
      };
      const Eigen::MatrixXd Jv = rlfd::test::central_jacobian<double>(tool_position, Eigen::VectorXd(qr));
      RLFD_CHECK_APPROX(J.template topRows<3>().template cast<double>(), Jv, 1e-8, 0.0);
      // The run-time chain (general step for every row) agrees with the compile-time one.
      auto dd = dyn.make_data();
      rlfd::DynamicSerialChain<double>::Jacobian dJ(6, 5);
      REQUIRE(dyn.forward_kinematics(qr, dd));
      REQUIRE(dyn.tool_jacobian(dd, dJ));
      RLFD_CHECK_APPROX(dJ, J.template cast<double>(), 1e-14, 0.0);
    }
  }
}

TEST_CASE("batched sin/cos agrees with std::sin/std::cos", "[robot][dh_chain][sin_cos]") {
  std::mt19937 rng(17u);
  std::uniform_real_distribution<double> small(-10.0, 10.0);
  std::uniform_real_distribution<double> large(-1e5, 1e5);
  double worst = 0.0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::array<double, 8> x, s, c;
    for (std::size_t i = 0; i < 8; ++i) x[i] = (trial % 4 == 0) ? large(rng) : small(rng);
    rlfd::detail::sin_cos_batch<8>(x, s, c);
    for (std::size_t i = 0; i < 8; ++i) {
      worst = std::max(worst, std::abs(s[i] - std::sin(x[i])));
      worst = std::max(worst, std::abs(c[i] - std::cos(x[i])));
    }
  }
  CHECK(worst <= 4 * std::numeric_limits<double>::epsilon());
  // Edge cases: exact multiples of pi/2 (quadrant boundaries), signed zero, huge, non-finite.
  const double pi = 3.141592653589793;
  std::array<double, 8> x{0.0,
                          -0.0,
                          pi / 2,
                          -pi / 2,
                          pi,
                          1e6,
                          std::numeric_limits<double>::infinity(),
                          std::numeric_limits<double>::quiet_NaN()};
  std::array<double, 8> s, c;
  rlfd::detail::sin_cos_batch<8>(x, s, c);
  for (std::size_t i = 0; i < 6; ++i) {
    INFO("x = " << x[i]);
    CHECK(std::abs(s[i] - std::sin(x[i])) <= 4 * std::numeric_limits<double>::epsilon());
    CHECK(std::abs(c[i] - std::cos(x[i])) <= 4 * std::numeric_limits<double>::epsilon());
  }
  CHECK(std::isnan(s[6]));
  CHECK(std::isnan(c[6]));
  CHECK(std::isnan(s[7]));
  CHECK(std::isnan(c[7]));
}
