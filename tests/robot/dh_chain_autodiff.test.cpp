// SerialChain compiles and runs with an autodiff scalar (Eigen::AutoDiffScalar, fixed-size
// derivatives), and forward-mode derivatives of FK agree with the analytic Jacobians.
#include "rlfd/robot/yumi.hpp"

#include "support/approx.hpp"

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include <random>

namespace {
using Derivatives = Eigen::Matrix<double, 7, 1>;
using AD = Eigen::AutoDiffScalar<Derivatives>;
}  // namespace

TEST_CASE("SerialChain<YumiLeftArm, AutoDiffScalar>: FK derivatives equal the analytic Jacobians",
          "[robot][dh_chain][autodiff]") {
  using ChainAD = rlfd::SerialChain<rlfd::YumiLeftArm, AD>;
  using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, double>;
  const ChainAD chain_ad;
  const Chain chain;
  ChainAD::Data data_ad;
  Chain::Data data;
  Chain::Jacobian J;
  Chain::LinearJacobian Jp;
  std::mt19937 rng(123u);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (int trial = 0; trial < 50; ++trial) {
    Chain::JointVector q;
    ChainAD::JointVector q_ad;
    for (int i = 0; i < 7; ++i) {
      q(i) = u(rng);
      q_ad(i) = AD(q(i), 7, i);  // seed d q_i / d q_i = 1
    }
    chain_ad.forward_kinematics(q_ad, data_ad);
    chain.forward_kinematics(q, data);
    chain.tool_jacobian(data, J);
    INFO("trial " << trial);
    Eigen::Matrix<double, 3, 7> Jv_ad;
    for (int r = 0; r < 3; ++r) Jv_ad.row(r) = data_ad.p_tool(r).derivatives().transpose();
    RLFD_CHECK_APPROX(Jv_ad, J.topRows<3>(), 1e-13, 0.0);
    // Angular part: skew(w_i) = dR/dq_i R^T.
    for (int i = 0; i < 7; ++i) {
      Eigen::Matrix3d dR, R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          dR(r, c) = data_ad.R_tool(r, c).derivatives()(i);
          R(r, c) = data_ad.R_tool(r, c).value();
        }
      const Eigen::Matrix3d W = dR * R.transpose();
      const Eigen::Vector3d w(W(2, 1), W(0, 2), W(1, 0));
      RLFD_CHECK_APPROX(w, (J.block<3, 1>(3, i)), 1e-13, 0.0);
    }
    // The frame-4 origin as a point on link 4 and on every later link: same position, so the
    // same Jacobian columns up to 4 (later joints do not move it when it is seen on link 4).
    chain.point_jacobian(data, 4, data.p[4], Jp);
    Eigen::Matrix<double, 3, 7> J4_ad;
    for (int r = 0; r < 3; ++r) J4_ad.row(r) = data_ad.p[4](r).derivatives().transpose();
    RLFD_CHECK_APPROX(J4_ad, Jp, 1e-13, 0.0);
  }
  // The limit helpers compile for the autodiff scalar too.
  ChainAD::JointVector q_ad = ChainAD::JointVector::Constant(AD(0.1));
  CHECK(chain_ad.within_limits(q_ad));
  CHECK(chain_ad.clamp_position(q_ad)(0).value() == 0.1);
}
