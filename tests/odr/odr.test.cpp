// Two translation units built with different -march (odr_baseline.cpp: x86-64, SSE2 lanes;
// odr_wide.cpp: x86-64-v3, AVX2 and FMA lanes) in one program, both using the whole-arm avoidance:
// they must not share the lane code (each has its own instantiation of evaluate()), the public
// types must have one size, an object built in one unit must work in the other, and the results
// must agree (to rounding: FMA contracts products in the wide unit). Oracle: the other unit.
#include "odr_scenes.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

namespace {

bool cpu_runs_wide_unit() {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
  return false;
#endif
}

}  // namespace

TEST_CASE("two instruction sets in one program: one layout, separate lane code, equal results", "[odr][safety]") {
  constexpr int kScenes = 200;
  const rlfd_odr::UnitReport base = rlfd_odr::run_baseline(kScenes);
#if RLFD_SIMD_VECTOR
  CHECK(base.isa == "sse2");
  CHECK(base.lanes_double == 2);
#else  // RLFD_DISABLE_SIMD: one lane in both units
  CHECK(base.isa == "scalar");
  CHECK(base.lanes_double == 1);
#endif
  CHECK(base.sizeof_avoidance == sizeof(rlfd_odr::Avoidance));
  CHECK(base.sizeof_result == sizeof(rlfd_odr::Avoidance::Result));
  CHECK(base.sizeof_link_esf == sizeof(rlfd::LinkEsf<double>));
  if (!cpu_runs_wide_unit()) {
    WARN("this CPU has no AVX2/FMA: the x86-64-v3 unit is linked but not run");
    return;
  }
  const rlfd_odr::UnitReport wide = rlfd_odr::run_wide(kScenes);
#if RLFD_SIMD_VECTOR
  CHECK(wide.isa == "avx2");
  CHECK(wide.lanes_double == 4);
  CHECK(wide.evaluate != base.evaluate);  // two instantiations, not one picked by the linker
#else
  CHECK(wide.isa == "scalar");
  CHECK(wide.lanes_double == 1);
#endif
  CHECK(wide.sizeof_avoidance == base.sizeof_avoidance);
  CHECK(wide.sizeof_result == base.sizeof_result);
  CHECK(wide.sizeof_link_esf == base.sizeof_link_esf);
  int active_scenes = 0;
  for (int s = 0; s < kScenes; ++s) {
    const auto i = static_cast<std::size_t>(s);
    INFO("scene " << s);
    CHECK(wide.status[i] == base.status[i]);
    CHECK(wide.closest_capsule[i] == base.closest_capsule[i]);
    CHECK(wide.closest_obstacle[i] == base.closest_obstacle[i]);
    CHECK(wide.active[i] == base.active[i]);
    CHECK(std::abs(wide.esf_min[i] - base.esf_min[i]) <= 1e-12 * (1.0 + std::abs(base.esf_min[i])));
    double norm = 0.0, diff = 0.0;
    for (std::size_t k = 7 * i; k < 7 * i + 7; ++k) {
      norm += base.qdot0[k] * base.qdot0[k];
      diff += (wide.qdot0[k] - base.qdot0[k]) * (wide.qdot0[k] - base.qdot0[k]);
    }
    CHECK(std::sqrt(diff) <= 1e-10 * (1.0 + std::sqrt(norm)));
    if (base.active[i] > 0) ++active_scenes;
  }
  CHECK(active_scenes > 30);

  // An object constructed here (this unit's build) and evaluated by the wide unit: its result and
  // pairs read here equal this unit's own evaluation of the same scene.
  const rlfd_odr::Avoidance::Chain chain;
  rlfd::AvoidanceParams<double> params;
  params.exact_all_pairs = true;
  rlfd_odr::Avoidance here(params, 8), there(params, 8);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int scene = 0; scene < 50; ++scene) {
    rlfd_odr::Avoidance::JointVector q, qdot;
    for (int k = 0; k < 7; ++k) q(k) = 0.8 * u(rng), qdot(k) = 0.5 * u(rng);
    std::vector<rlfd::Obstacle<double>> obstacles(8);
    for (auto& o : obstacles) {
      o.center = Eigen::Vector3d(0.3 + 0.3 * u(rng), 0.3 * u(rng), 0.3 + 0.3 * u(rng));
      o.radius = 0.05;
      o.velocity = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.4;
    }
    INFO("object scene " << scene);
    const auto status_here = here.evaluate(chain, q, qdot, obstacles);
    const auto status_there = rlfd_odr::evaluate_wide(there, chain, q, qdot, obstacles);
    CHECK(status_there == status_here);
    CHECK(there.result().closest_capsule == here.result().closest_capsule);
    CHECK(std::abs(there.esf_min() - here.esf_min()) <= 1e-12);
    for (int c = 0; c < rlfd_odr::Avoidance::num_capsules; ++c)
      for (int j = 0; j < 8; ++j) {
        REQUIRE(there.pair_evaluated(c, j));
        CHECK(there.pair(c, j).status == here.pair(c, j).status);
        CHECK(std::abs(there.pair(c, j).esf - here.pair(c, j).esf) <= 1e-12);
        CHECK((there.pair(c, j).gradient - here.pair(c, j).gradient).norm() <= 1e-9);
      }
  }
}
