// The whole-arm avoidance for a scalar without SIMD lanes (long double: the one-lane instantiation
// of the passes of safety/detail/avoidance_passes.hpp, every pair by the scalar kernel) agrees with
// the SIMD-lane passes used for double.
// Oracle: the double evaluation of the same scenes (itself tested against brute force).
#include "rlfd/safety/avoidance.hpp"

#include "rlfd/robot/yumi.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <vector>

TEST_CASE("whole arm: the one-lane passes (long double) agree with the SIMD passes (double)",
          "[safety][avoidance][scalar_path]") {
  using LD = long double;
  static_assert(!rlfd::detail::EsfSimd<LD>::kEnabled && rlfd::detail::simd::kNativeLanes<LD> == 1,
                "long double takes the one-lane passes and the scalar kernel");
  const rlfd::SerialChain<rlfd::YumiLeftArm, LD> chain_l;
  const rlfd::SerialChain<rlfd::YumiLeftArm, double> chain_d;
  rlfd::AvoidanceParams<LD> params_l;
  rlfd::AvoidanceParams<double> params_d;
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, LD> avoid_l(params_l, 16);
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, double> avoid_d(params_d, 16);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int active_scenes = 0;
  for (int scene = 0; scene < 150; ++scene) {
    Eigen::Matrix<double, 7, 1> q, qdot;
    for (int i = 0; i < 7; ++i) q(i) = 0.8 * u(rng), qdot(i) = 0.5 * u(rng);
    const int count = 1 + scene % 16;
    std::vector<rlfd::Obstacle<double>> obs_d(static_cast<std::size_t>(count));
    std::vector<rlfd::Obstacle<LD>> obs_l(static_cast<std::size_t>(count));
    for (std::size_t j = 0; j < obs_d.size(); ++j) {
      obs_d[j].center = Eigen::Vector3d(0.3 + 0.3 * u(rng), 0.3 * u(rng), 0.3 + 0.3 * u(rng));
      obs_d[j].radius = 0.03 + 0.03 * (1.0 + u(rng));
      obs_d[j].velocity = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.4;
      obs_l[j].center = obs_d[j].center.cast<LD>();
      obs_l[j].radius = static_cast<LD>(obs_d[j].radius);
      obs_l[j].velocity = obs_d[j].velocity.cast<LD>();
    }
    const auto status_d = avoid_d.evaluate(chain_d, q, qdot, obs_d);
    const auto status_l = avoid_l.evaluate(chain_l, q.cast<LD>(), qdot.cast<LD>(), obs_l);
    INFO("scene " << scene);
    CHECK(status_l == status_d);
    CHECK(std::abs(static_cast<double>(avoid_l.esf_min()) - avoid_d.esf_min()) <= 1e-12);
    CHECK(avoid_l.result().closest_capsule == avoid_d.result().closest_capsule);
    CHECK(avoid_l.result().closest_obstacle == avoid_d.result().closest_obstacle);
    CHECK(avoid_l.result().active_pairs == avoid_d.result().active_pairs);
    CHECK((avoid_l.qdot0().cast<double>() - avoid_d.qdot0()).norm() <= 1e-10 * (1.0 + avoid_d.qdot0().norm()));
    for (int c = 0; c < 8; ++c) {
      const auto cl = avoid_l.capsule(c);
      const auto cd = avoid_d.capsule(c);
      CHECK((cl.a.cast<double>() - cd.a).norm() <= 1e-14);
      CHECK((cl.velocity_a.cast<double>() - cd.velocity_a).norm() <= 1e-13);
    }
    if (avoid_d.result().active_pairs > 0) ++active_scenes;
  }
  CHECK(active_scenes > 30);
}
