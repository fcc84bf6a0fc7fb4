#pragma once
/// \file
/// Shared pieces of the control tests: a small TP-GMM task for a serial chain built from the chain's
/// own forward kinematics (so its target poses are reachable), and a 6-DoF chain model.

#include "rlfd/core/quaternion.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/link_geometry.hpp"

#include <Eigen/Core>
#include <Eigen/SVD>

#include <array>
#include <cmath>

namespace rlfd {
namespace test {

/// A 6-DoF arm with the proportions of a UR5 (standard DH), three link capsules and a tool capsule.
struct SixDofArm {
  static constexpr int dof = 6;
  static constexpr double kHalfPi = 1.5707963267948966;
  static constexpr std::array<DhRow, 6> dh{{
      {0.0, kHalfPi, 0.089, 0.0},
      {-0.425, 0.0, 0.0, 0.0},
      {-0.392, 0.0, 0.0, 0.0},
      {0.0, kHalfPi, 0.109, 0.0},
      {0.0, -kHalfPi, 0.095, 0.0},
      {0.0, 0.0, 0.082, 0.0},
  }};
  static constexpr FixedTransform base = kIdentityTransform;
  static constexpr FixedTransform tool = translation_transform(0.0, 0.0, 0.05);
  static constexpr std::array<double, 6> q_min{-6.28, -6.28, -3.14, -6.28, -6.28, -6.28};
  static constexpr std::array<double, 6> q_max{6.28, 6.28, 3.14, 6.28, 6.28, 6.28};
  static constexpr std::array<double, 6> qd_max{3.14, 3.14, 3.14, 6.28, 6.28, 6.28};
  static constexpr std::array<CapsuleSpec, 4> capsules{{
      {2, {0.425, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.06},
      {3, {0.392, 0.0, 0.0}, {0.0, 0.0, 0.0}, 0.05},
      {5, {0.0, 0.0, -0.1}, {0.0, 0.0, 0.0}, 0.045},
      {6, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.05}, 0.04},
  }};
};

/// The oracle for the DLS pseudo-inverse: V diag(σ / (σ² + λ²)) Uᵀ from Eigen's JacobiSVD of J.
template <int DoF>
Eigen::Matrix<double, DoF, 6> svd_damped_pinv(const Eigen::Matrix<double, 6, DoF>& J, double lambda) {
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(J), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(DoF, 6);
  for (Eigen::Index i = 0; i < svd.singularValues().size(); ++i) {
    const double s = svd.singularValues()(i);
    S(i, i) = s / (s * s + lambda * lambda);
  }
  return svd.matrixV() * S * svd.matrixU().transpose();
}

/// The tool pose of q as an 8-D sample [t, x, y, z, qw, qx, qy, qz].
template <typename Model, typename Scalar>
Eigen::Matrix<Scalar, 8, 1> tool_sample(const SerialChain<Model, Scalar>& chain,
                                        const Eigen::Matrix<Scalar, Model::dof, 1>& q, Scalar t) {
  typename SerialChain<Model, Scalar>::Data d;
  chain.forward_kinematics(q, d);
  Eigen::Matrix<Scalar, 8, 1> x;
  x(0) = t;
  x.template segment<3>(1) = d.p_tool;
  Eigen::Matrix<Scalar, 4, 1> qt = rotation_to_quat(d.R_tool);
  if (qt(0) < Scalar(0)) qt = -qt;
  x.template tail<4>() = qt;
  return x;
}

/// A TP-GMM with K components along t in [0, 1] whose means are the tool poses of the joint path
/// q(t) = q_a + t (q_b − q_a) at t_i = i / (K − 1), the same Gaussians in P identical frames (the
/// identity frames give their product; any frame change moves it). Diagonal covariances: time
/// `time_var`, position `pos_var`, quaternion `quat_var` per frame.
template <typename Model, typename Scalar>
TaskParameterizedGmm<Scalar> joint_path_task(const Eigen::Matrix<Scalar, Model::dof, 1>& q_a,
                                             const Eigen::Matrix<Scalar, Model::dof, 1>& q_b, int K, int P,
                                             Scalar time_var = Scalar(0.02), Scalar pos_var = Scalar(1e-4),
                                             Scalar quat_var = Scalar(1e-4)) {
  SerialChain<Model, Scalar> chain;
  TaskParameterizedGmm<Scalar> m(K, P, 8);
  for (int i = 0; i < K; ++i) {
    const Scalar t = K > 1 ? Scalar(i) / Scalar(K - 1) : Scalar(0);
    const Eigen::Matrix<Scalar, Model::dof, 1> q = q_a + t * (q_b - q_a);
    const Eigen::Matrix<Scalar, 8, 1> x = tool_sample(chain, q, t);
    Eigen::Matrix<Scalar, 8, 8> c = Eigen::Matrix<Scalar, 8, 8>::Zero();
    c(0, 0) = time_var;
    for (int r = 1; r < 4; ++r) c(r, r) = pos_var;
    for (int r = 4; r < 8; ++r) c(r, r) = quat_var;
    for (int p = 0; p < P; ++p) {
      m.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = x;
      m.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = c;
    }
  }
  return m;
}

/// A TP-GMM whose every component sits at one pose (a still target), P identical frames.
template <typename Model, typename Scalar>
TaskParameterizedGmm<Scalar> still_task(const Eigen::Matrix<Scalar, Model::dof, 1>& q_target, int K, int P) {
  return joint_path_task<Model, Scalar>(q_target, q_target, K, P);
}

}  // namespace test
}  // namespace rlfd
