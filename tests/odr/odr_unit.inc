// The body of run_baseline / run_wide (odr_baseline.cpp, odr_wide.cpp): seeded random scenes of
// 1 to 16 moving obstacles around the YuMi left arm, evaluated with this unit's lanes.
#include <random>

namespace rlfd_odr {

UnitReport RLFD_ODR_RUN(int scenes) {
  UnitReport report;
  report.isa = rlfd::detail::simd::kIsaName;
  report.lanes_double = rlfd::detail::simd::kNativeLanes<double>;
  report.sizeof_avoidance = sizeof(Avoidance);
  report.sizeof_result = sizeof(Avoidance::Result);
  report.sizeof_link_esf = sizeof(rlfd::LinkEsf<double>);
  report.evaluate = &Avoidance::evaluate<rlfd::detail::simd::Isa>;
  const Avoidance::Chain chain;
  rlfd::AvoidanceParams<double> params;
  Avoidance avoidance(params, 16);
  std::mt19937_64 rng(20);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int scene = 0; scene < scenes; ++scene) {
    Avoidance::JointVector q, qdot;
    for (int i = 0; i < 7; ++i) q(i) = 0.8 * u(rng), qdot(i) = 0.5 * u(rng);
    std::vector<rlfd::Obstacle<double>> obstacles(static_cast<std::size_t>(1 + scene % 16));
    for (auto& o : obstacles) {
      o.center = Eigen::Vector3d(0.3 + 0.3 * u(rng), 0.3 * u(rng), 0.3 + 0.3 * u(rng));
      o.radius = 0.03 + 0.03 * (1.0 + u(rng));
      o.velocity = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.4;
    }
    report.status.push_back(static_cast<int>(avoidance.evaluate(chain, q, qdot, obstacles)));
    const auto& r = avoidance.result();
    report.esf_min.push_back(r.esf_min);
    report.closest_capsule.push_back(r.closest_capsule);
    report.closest_obstacle.push_back(r.closest_obstacle);
    report.active.push_back(r.active_pairs);
    for (int i = 0; i < 7; ++i) report.qdot0.push_back(r.qdot0(i));
  }
  return report;
}

}  // namespace rlfd_odr
