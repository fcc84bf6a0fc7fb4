// YuMi left arm: move the gripper TCP from a start configuration to a target pose with a
// damped-least-squares closed-loop IK at 250 Hz, respecting joint position and velocity limits.
// Prints time, position error [mm], orientation error [deg], smallest distance to a joint limit
// [deg]; exits 0 when the pose is reached. Joint order is PHYSICAL: joint_1, 2, 7, 3, 4, 5, 6.
#include "rlfd/core/quaternion.hpp"
#include "rlfd/robot/yumi.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace {

using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, double>;
using Vector7 = Chain::JointVector;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kDt = 1.0 / 250.0;          // 250 Hz control cycle
constexpr double kDuration = 6.0;            // seconds at most
constexpr double kGain = 4.0;                // 1/s, task-space error feedback
constexpr double kMaxLinear = 0.25;          // m/s, TCP speed cap
constexpr double kMaxAngular = 1.0;          // rad/s
constexpr double kDamping = 0.02;            // DLS damping lambda (m)
constexpr double kLimitBuffer = 2.0 * kDeg;  // stay this far from the position limits
constexpr double kTolPosition = 1e-4;        // m   (0.1 mm)
constexpr double kTolAngle = 0.1 * kDeg;     // rad (0.1 deg)

Vector7 degrees(double a, double b, double c, double d, double e, double f, double g) {
  return (Vector7() << a, b, c, d, e, f, g).finished() * kDeg;
}

}  // namespace

int main() {
  const Chain chain;
  Chain::Data data;
  Chain::Jacobian J;

  // Start: ABB's home pose of the left arm; target: the TCP pose of another configuration
  // (so it is reachable), given to the IK only as position + orientation.
  Vector7 q = degrees(0, -130, 135, 30, 0, 40, 0);
  chain.forward_kinematics(degrees(-25, -95, 110, 5, 35, 55, 20), data);
  const Eigen::Vector3d p_target = data.p_tool;
  const rlfd::Quaternion<double> o_target = rlfd::rotation_to_quat(data.R_tool);
  std::printf("YuMi left arm, TCP target p = (%.4f, %.4f, %.4f) m, quat (w,x,y,z) = (%.4f, %.4f, %.4f, %.4f)\n",
              p_target(0), p_target(1), p_target(2), o_target(0), o_target(1), o_target(2), o_target(3));
  std::printf("%8s %14s %14s %18s\n", "t [s]", "pos err [mm]", "ori err [deg]", "limit margin [deg]");

  const Vector7 lo = chain.position_lower().array() + kLimitBuffer;
  const Vector7 hi = chain.position_upper().array() - kLimitBuffer;
  double pos_err = 0.0, ori_err = 0.0, min_margin = 1e9, t = 0.0;
  bool converged = false;
  const int steps = static_cast<int>(kDuration / kDt);
  for (int k = 0; k <= steps; ++k) {
    t = k * kDt;
    chain.forward_kinematics(q, data);
    chain.tool_jacobian(data, J);
    // Task error: position difference and the rotation vector of target * current^-1 (base frame).
    const Eigen::Vector3d e_p = p_target - data.p_tool;
    const rlfd::Quaternion<double> o = rlfd::rotation_to_quat(data.R_tool);
    const Eigen::Vector3d e_o = rlfd::quat_log(rlfd::quat_multiply(o_target, rlfd::quat_conjugate(o)));
    pos_err = e_p.norm();
    ori_err = e_o.norm();
    const double margin = chain.limit_margin(q);
    min_margin = std::min(min_margin, margin);
    if (k % 50 == 0 || (pos_err < kTolPosition && ori_err < kTolAngle))
      std::printf("%8.3f %14.4f %14.4f %18.2f\n", t, pos_err * 1e3, ori_err / kDeg, margin / kDeg);
    if (pos_err < kTolPosition && ori_err < kTolAngle) {
      converged = true;
      break;
    }
    // Desired twist: proportional feedback, capped in speed.
    Vector6 v;
    v.head<3>() = kGain * e_p;
    v.tail<3>() = kGain * e_o;
    if (v.head<3>().norm() > kMaxLinear) v.head<3>() *= kMaxLinear / v.head<3>().norm();
    if (v.tail<3>().norm() > kMaxAngular) v.tail<3>() *= kMaxAngular / v.tail<3>().norm();
    // Damped least squares: qdot = J^T (J J^T + lambda^2 I)^-1 v.
    const Matrix6 A = J * J.transpose() + kDamping * kDamping * Matrix6::Identity();
    Vector7 qdot = J.transpose() * A.ldlt().solve(v);
    // Joint limits: scale the whole step into the speed limits (keeps its direction), then stop
    // any joint that would cross its (buffered) position limit.
    double scale = 1.0;
    for (int i = 0; i < 7; ++i) scale = std::min(scale, chain.velocity_limit()(i) / std::max(std::abs(qdot(i)), 1e-12));
    qdot *= scale;
    for (int i = 0; i < 7; ++i) qdot(i) = std::clamp(qdot(i), (lo(i) - q(i)) / kDt, (hi(i) - q(i)) / kDt);
    q = chain.clamp_position(q + kDt * chain.clamp_velocity(qdot));
  }
  std::printf(
      "%s after %.3f s: position error %.4f mm, orientation error %.4f deg, "
      "closest approach to a joint limit %.2f deg, within limits: %s\n",
      converged ? "CONVERGED" : "NOT CONVERGED", t, pos_err * 1e3, ori_err / kDeg, min_margin / kDeg,
      chain.within_limits(q) ? "yes" : "no");
  return converged ? 0 : 1;
}
