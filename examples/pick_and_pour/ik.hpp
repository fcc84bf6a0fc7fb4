#pragma once
// Inverse kinematics of the YuMi left arm for the scripted demonstrator: damped least squares on the
// TCP pose error (position, rotation vector), a posture term in the null space (the arm is redundant:
// 7 joints for a 6-D pose), and the joint position limits with a margin. Part of the example, not of
// the library.

#include "rlfd/core/quaternion.hpp"
#include "rlfd/robot/yumi.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pick_and_pour {

using Arm = rlfd::YumiLeftArm;
using Chain = rlfd::SerialChain<Arm, double>;
using JointVector = Chain::JointVector;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using Quat = rlfd::Quaternion<double>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

/// A TCP pose in the robot base frame (yumi_body): position and unit quaternion (w, x, y, z).
struct Pose {
  Vector3 p = Vector3::Zero();
  Quat q = Quat(1, 0, 0, 0);
};

/// Settings of the IK.
struct IkSettings {
  double limit_margin = 5.0 * kDeg;  ///< the solution keeps this far from every position limit [rad]
  double damping = 0.01;             ///< DLS damping λ
  double posture_gain = 0.1;         ///< pull toward the rest posture in the null space
  double position_tolerance = 1e-6;  ///< [m]
  double angle_tolerance = 1e-5;     ///< [rad]
  int max_iterations = 200;
};

/// Result of one IK solve.
struct IkResult {
  JointVector q = JointVector::Zero();
  double position_error = 0.0;  ///< [m]
  double angle_error = 0.0;     ///< [rad]
  bool converged = false;
};

/// Pose error (target − current): position difference and the rotation vector log(q_target ⊗ q_current*),
/// both in the base frame.
inline Eigen::Matrix<double, 6, 1> pose_error(const Pose& target, const Vector3& p, const Matrix3& R) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = target.p - p;
  const Quat q = rlfd::rotation_to_quat(R);
  e.tail<3>() = rlfd::quat_log(rlfd::quat_multiply(target.q, rlfd::quat_conjugate(q)));
  return e;
}

/// The TCP pose of a configuration.
inline Pose tcp_pose(const Chain& chain, const JointVector& q) {
  Chain::Data data;
  chain.forward_kinematics(q, data);
  return Pose{data.p_tool, rlfd::rotation_to_quat(data.R_tool)};
}

/// Solves FK(q) = target from `start` (Newton steps with damped least squares, posture in the null space,
/// q kept inside the limits minus the margin).
inline IkResult solve_ik(const Chain& chain, const Pose& target, const JointVector& start, const JointVector& rest,
                         const IkSettings& s = {}) {
  Chain::Data data;
  Chain::Jacobian J;
  const JointVector lo = chain.position_lower().array() + s.limit_margin;
  const JointVector hi = chain.position_upper().array() - s.limit_margin;
  IkResult r;
  r.q = start.cwiseMax(lo).cwiseMin(hi);
  for (int it = 0; it <= s.max_iterations; ++it) {
    chain.forward_kinematics(r.q, data);
    const Eigen::Matrix<double, 6, 1> e = pose_error(target, data.p_tool, data.R_tool);
    r.position_error = e.head<3>().norm();
    r.angle_error = e.tail<3>().norm();
    if (r.position_error < s.position_tolerance && r.angle_error < s.angle_tolerance) {
      r.converged = true;
      return r;
    }
    if (it == s.max_iterations) break;
    chain.tool_jacobian(data, J);
    // Task step by damped least squares; the posture acts through the (almost undamped) null-space
    // projector, so that it does not pull the pose off the target.
    const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose();
    const Eigen::Matrix<double, 6, 6> I6 = Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::Matrix<double, 7, 6> Jp = J.transpose() * (JJt + s.damping * s.damping * I6).ldlt().solve(I6);
    const Eigen::Matrix<double, 7, 6> Jn = J.transpose() * (JJt + 1e-10 * I6).ldlt().solve(I6);
    const Eigen::Matrix<double, 7, 7> N = Eigen::Matrix<double, 7, 7>::Identity() - Jn * J;
    JointVector dq = Jp * e + N * (s.posture_gain * (rest - r.q));
    const double step = dq.cwiseAbs().maxCoeff();
    if (step > 0.2) dq *= 0.2 / step;  // at most 0.2 rad per Newton step
    r.q = (r.q + dq).cwiseMax(lo).cwiseMin(hi);
  }
  return r;
}

}  // namespace pick_and_pour
