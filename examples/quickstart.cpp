// The README's usage example as a program: learn a time-driven GMM of synthetic demonstrations offline,
// then, as a controller would every cycle, get the GMR target and move the YuMi TCP towards it.
#include <rlfd/rlfd.hpp>

#include <cmath>
#include <cstdio>
#include <random>

int main() {
  // Offline: 5 noisy demonstrations of a 3-D path, rows t, x, y, z, one sample per column.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.002);
  Eigen::MatrixXd data(4, 5 * 200);
  for (int d = 0; d < 5; ++d) {
    for (int k = 0; k < 200; ++k) {
      const double t = k / 199.0;
      data.col(d * 200 + k) << t, 0.45 + 0.1 * t + noise(rng), 0.1 * std::sin(3.0 * t) + noise(rng), 0.30 + noise(rng);
    }
  }
  const rlfd::GmmFit<double> fit = rlfd::fit_gmm(data, 6);       // k-means++ init, EM
  const rlfd::Gmr<double, 1, 3> gmr(fit.model, {0}, {1, 2, 3});  // time -> position
  auto gmr_ws = gmr.make_workspace();                            // allocated once
  std::printf("GMM: %d components, %d EM iterations, status %s\n", fit.model.num_components(), fit.result.iterations,
              fit.result.status == rlfd::EmStatus::kConverged ? "converged" : "not converged");

  // Online: every 4 ms, the GMR target at t and a resolved-rate step of the YuMi TCP towards it.
  const rlfd::SerialChain<rlfd::YumiLeftArm, double> arm;  // compile-time DH model, TCP tool
  rlfd::SerialChain<rlfd::YumiLeftArm, double>::Data kin;  // preallocated kinematic data
  rlfd::SerialChain<rlfd::YumiLeftArm, double>::Jacobian J;
  Eigen::Matrix<double, 7, 1> q;
  q << 0.0, -0.8, 0.0, 0.4, 0.0, 0.6, 0.0;
  const double dt = 0.004;
  double error = 0.0;
  for (int step = 0; step <= 500; ++step) {
    const Eigen::Matrix<double, 1, 1> t(std::min(1.0, step * dt / 1.5));
    Eigen::Vector3d x_target;
    Eigen::Matrix3d sigma_target;
    if (gmr.predict(t, x_target, sigma_target, gmr_ws) != rlfd::GmrStatus::kOk) return 1;
    arm.forward_kinematics(q, kin);
    arm.tool_jacobian(kin, J);
    const Eigen::Vector3d e = x_target - kin.p_tool;
    error = e.norm();
    // Damped least squares on the position rows (orientation free in this small example).
    const Eigen::Matrix3d JJt = J.topRows<3>() * J.topRows<3>().transpose() + 1e-4 * Eigen::Matrix3d::Identity();
    const Eigen::Matrix<double, 7, 1> qdot = J.topRows<3>().transpose() * JJt.ldlt().solve(20.0 * e);
    q = arm.clamp_position(q + dt * arm.clamp_velocity(qdot));
    if (step % 100 == 0) {
      std::printf("t %.3f  target %.4f %.4f %.4f  tube sigma %.4f m  error %.2f mm\n", t(0), x_target.x(), x_target.y(),
                  x_target.z(), std::sqrt(sigma_target.trace() / 3.0), 1e3 * error);
    }
  }
  std::printf("final tracking error %.3f mm\n", 1e3 * error);
  return error < 0.005 ? 0 : 1;
}
