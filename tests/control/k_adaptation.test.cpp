// Tests of control/k_adaptation.hpp: every row of the k table, Eq. (17) against hand values, the
// guards, the recovery ramp, the order in which rows win, and k ∈ [0, 1] over long random runs.
#include "rlfd/control/k_adaptation.hpp"

#include <catch2/catch.hpp>

#include <limits>
#include <random>
#include <stdexcept>

namespace {

rlfd::KAdaptationParams<double> paper_params() {
  rlfd::KAdaptationParams<double> p;  // ρ0 = 0.3, ρ1 = 0.2, λ = 1
  p.recovery_time = 0.0;              // snapping k: the rows alone
  return p;
}

}  // namespace

TEST_CASE("k table: ESF_min > ρ0 gives the task alone with k = 1", "[control][k_adaptation]") {
  rlfd::KAdaptation<double> a(paper_params());
  const auto d = a.update(0.31, false, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kTask);
  CHECK(d.k == 1.0);
  CHECK_FALSE(d.use_avoidance);
  // Outside the tube changes nothing there.
  const auto d2 = a.update(5.0, true, 0.001);
  CHECK(d2.mode == rlfd::ControlMode::kTask);
  CHECK(d2.k == 1.0);
}

TEST_CASE("k table: ρ1 < ESF_min ≤ ρ0 gives standard CLIK with null-space avoidance", "[control][k_adaptation]") {
  rlfd::KAdaptation<double> a(paper_params());
  for (double esf : {0.3, 0.25, 0.2000001}) {
    const auto d = a.update(esf, false, 0.001);
    CHECK(d.mode == rlfd::ControlMode::kNullSpace);
    CHECK(d.k == 1.0);
    CHECK(d.use_avoidance);
  }
}

TEST_CASE("k table: ESF_min ≤ ρ1 gives the variant CLIK with Eq. (17), hand values", "[control][k_adaptation]") {
  rlfd::KAdaptation<double> a(paper_params());
  a.update(0.25, false, 0.001);  // k_last = 1, ESF_last = 0.25
  auto d = a.update(0.2, false, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kVariant);
  CHECK(d.use_avoidance);
  CHECK(d.k == Approx(1.0 * 0.2 / 0.25));  // 0.8
  d = a.update(0.1, false, 0.001);
  CHECK(d.k == Approx(0.8 * 0.1 / 0.2));  // 0.4
  d = a.update(0.05, false, 0.001);
  CHECK(d.k == Approx(0.4 * 0.05 / 0.1));  // 0.2
  d = a.update(0.1, false, 0.001);         // the obstacle recedes: Eq. (17) raises k again
  CHECK(d.k == Approx(0.2 * 0.1 / 0.05));  // 0.4
  d = a.update(0.19, false, 0.001);
  CHECK(d.k == Approx(0.4 * 0.19 / 0.1));  // 0.76
  d = a.update(0.2, false, 0.001);
  CHECK(d.k == Approx(0.76 * 0.2 / 0.19));  // 0.8
  CHECK(a.eq17(0.1) == Approx(0.8 * 0.1 / 0.2));
}

TEST_CASE("Eq. (17) guards: first cycle, ESF_min_last ≤ 0, clamped into [0, 1]", "[control][k_adaptation]") {
  rlfd::KAdaptation<double> a(paper_params());
  // First cycle already in the variant row: no ESF_min_last, ratio 1 → k = k_last = 1.
  auto d = a.update(0.1, false, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kVariant);
  CHECK(d.k == 1.0);
  // A rise from 0.1 to 0.15 would give 1.5: clamped to 1.
  d = a.update(0.15, false, 0.001);
  CHECK(d.k == 1.0);
  // Contact (ESF ≤ 0) stops; the next variant cycle divides by nothing: k = k_last = 0.
  d = a.update(-0.01, false, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kStop);
  d = a.update(0.05, false, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kVariant);
  CHECK(d.k == 0.0);
  CHECK(a.eq17(0.1) == 0.0);
}

TEST_CASE("k table: outside the tube while ESF_min ≤ ρ1 resets k to 1 (ramped)", "[control][k_adaptation]") {
  auto p = paper_params();
  p.recovery_time = 0.1;  // 0 → 1 in 0.1 s
  rlfd::KAdaptation<double> a(p);
  a.update(0.25, false, 0.01);
  a.update(0.1, false, 0.01);  // k = 0.4
  REQUIRE(a.k_last() == Approx(0.4));
  auto d = a.update(0.1, true, 0.01);
  CHECK(d.tube_reset);
  CHECK(d.mode == rlfd::ControlMode::kVariant);
  CHECK(d.k == Approx(0.5));  // one step of 0.01 / 0.1 towards 1
  d = a.update(0.1, true, 0.01);
  CHECK(d.k == Approx(0.6));
  for (int i = 0; i < 10; ++i) d = a.update(0.1, true, 0.01);
  CHECK(d.k == 1.0);
  // Back inside: Eq. (17) from k_last = 1.
  d = a.update(0.08, false, 0.01);
  CHECK_FALSE(d.tube_reset);
  CHECK(d.k == Approx(0.8));
}

TEST_CASE("k table: ESF_min ≤ 0 stops by default, evades with k = 0 on request", "[control][k_adaptation]") {
  rlfd::KAdaptation<double> a(paper_params());
  for (bool outside : {false, true}) {  // the stop wins over the tube reset
    const auto d = a.update(0.0, outside, 0.001);
    CHECK(d.mode == rlfd::ControlMode::kStop);
    CHECK(d.k == 0.0);
    CHECK_FALSE(d.use_avoidance);
  }
  auto p = paper_params();
  p.on_contact = rlfd::ContactPolicy::kEvadeOnly;
  rlfd::KAdaptation<double> b(p);
  const auto d = b.update(-0.5, true, 0.001);
  CHECK(d.mode == rlfd::ControlMode::kVariant);
  CHECK(d.k == 0.0);
  CHECK(d.use_avoidance);
  // A NaN ESF_min stops whatever the policy.
  CHECK(b.update(std::numeric_limits<double>::quiet_NaN(), false, 0.001).mode == rlfd::ControlMode::kStop);
}

TEST_CASE("k recovers towards 1 at 1/recovery_time per second once the danger has passed", "[control][k_adaptation]") {
  auto p = paper_params();
  p.recovery_time = 0.5;
  rlfd::KAdaptation<double> a(p);
  a.update(0.25, false, 0.001);
  a.update(0.05, false, 0.001);  // k = 0.2
  REQUIRE(a.k_last() == Approx(0.2));
  double k = a.k_last();
  int cycles = 0;
  rlfd::KDecision<double> d;
  do {
    d = a.update(0.5, false, 0.001);  // far away: task row, target 1
    CHECK(d.mode == rlfd::ControlMode::kTask);
    CHECK(d.k - k <= 0.001 / 0.5 + 1e-12);  // never faster than the ramp
    CHECK(d.k >= k);
    k = d.k;
    ++cycles;
  } while (d.k < 1.0 && cycles < 10000);
  CHECK(cycles == 400);  // 0.8 / (0.001 / 0.5)
  // k falls at once.
  a.update(0.25, false, 0.001);
  d = a.update(0.1, false, 0.001);
  CHECK(d.k == Approx(0.4));
}

TEST_CASE("k stays in [0, 1] and the rows follow ESF_min over long random runs", "[control][k_adaptation]") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-0.1, 0.5), step(-0.05, 0.05), dtu(0.0, 0.05);
  std::bernoulli_distribution jump(0.02), outside(0.1);
  for (double recovery : {0.0, 0.05, 1.0}) {
    auto p = paper_params();
    p.recovery_time = recovery;
    rlfd::KAdaptation<double> a(p);
    double esf = 0.4;
    for (int i = 0; i < 200000; ++i) {
      esf = jump(rng) ? u(rng) : esf + step(rng);
      const double dt = dtu(rng);
      const auto d = a.update(esf, outside(rng), dt);
      REQUIRE(d.k >= 0.0);
      REQUIRE(d.k <= 1.0);
      const rlfd::ControlMode expect = esf <= 0.0   ? rlfd::ControlMode::kStop
                                       : esf <= 0.2 ? rlfd::ControlMode::kVariant
                                       : esf <= 0.3 ? rlfd::ControlMode::kNullSpace
                                                    : rlfd::ControlMode::kTask;
      REQUIRE(d.mode == expect);
    }
  }
}

TEST_CASE("KAdaptationParams are validated, naming the parameter", "[control][k_adaptation]") {
  auto p = paper_params();
  p.rho1 = 0.4;  // above ρ0
  CHECK_THROWS_WITH(rlfd::KAdaptation<double>(p), Catch::Contains("rho0"));
  p = paper_params();
  p.rho1 = 0.0;
  CHECK_THROWS_WITH(rlfd::KAdaptation<double>(p), Catch::Contains("rho1"));
  p = paper_params();
  p.lambda = -1;
  CHECK_THROWS_WITH(rlfd::KAdaptation<double>(p), Catch::Contains("lambda"));
  p = paper_params();
  p.recovery_time = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(rlfd::KAdaptation<double>(p), Catch::Contains("recovery_time"));
  CHECK(std::string(rlfd::to_string(rlfd::ControlMode::kNullSpace)) == "null_space");
}
