// Tests of control/task_clock.hpp: the model time against closed-form integrals of the rate law (full
// rate, a constant k, a stop and the resume ramp), the rate's bounds over long random k sequences, the
// bad-input guards, the parameter checks, and controller_time() against a CLIK evaluated by hand on
// known target paths.
#include "rlfd/control/task_clock.hpp"

#include "support/no_alloc.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

TEMPLATE_TEST_CASE("task clock: with k = 1 the model time is the wall-clock time", "[control][task_clock]", float,
                   double) {
  using S = TestType;
  rlfd::TaskClock<S> clock;
  const S dt = S(0.001);
  for (int i = 1; i <= 2000; ++i) {
    clock.advance(S(1), dt);
    REQUIRE(clock.rate() == S(1));
  }
  // 2000 steps of 1 ms: 2 s, up to the rounding of the sum.
  CHECK(clock.time() == Approx(2.0).epsilon(2000 * std::numeric_limits<S>::epsilon()));
}

TEMPLATE_TEST_CASE("task clock: a constant k runs the clock at the linear rate between k_stop and k_full",
                   "[control][task_clock]", float, double) {
  using S = TestType;
  rlfd::TaskClockParams<S> p;
  p.k_stop = S(0.2);
  p.k_full = S(0.8);
  p.resume_time = S(0.3);
  // Hand values of f(k) = clamp((k − 0.2)/0.6, 0, 1).
  const S k[] = {S(0), S(0.2), S(0.35), S(0.5), S(0.8), S(1)};
  const double rate[] = {0.0, 0.0, 0.25, 0.5, 1.0, 1.0};
  for (int i = 0; i < 6; ++i) {
    rlfd::TaskClock<S> clock(p);
    // The rate starts at 1 and falls at once, so after 1 s at this k: τ = f(k) · 1 s.
    for (int c = 0; c < 1000; ++c) clock.advance(k[i], S(0.001));
    INFO("k = " << k[i]);
    CHECK(clock.target_rate(k[i]) == Approx(rate[i]).margin(1e-6));
    CHECK(clock.time() == Approx(rate[i]).margin(1e-4));
  }
}

TEMPLATE_TEST_CASE("task clock: after a stop it resumes along the ramp's integral", "[control][task_clock]", float,
                   double) {
  using S = TestType;
  rlfd::TaskClockParams<S> p;
  p.resume_time = S(0.4);
  rlfd::TaskClock<S> clock(p);
  const double dt = 0.001, t_stop = 0.5, t_resume = 1.2;
  // k = 1 until t_stop, 0 until t_resume, 1 after. The continuous model time is
  //   τ(t) = t                                        for t ≤ t_stop
  //        = t_stop                                   for t_stop ≤ t ≤ t_resume
  //        = t_stop + s²/(2T)                         for s = t − t_resume ≤ T
  //        = t_stop + T/2 + (s − T)                   for s ≥ T
  // and the discrete clock follows it to within one cycle of rate, dt.
  const double T = 0.4;
  auto tau = [&](double t) {
    if (t <= t_stop) return t;
    if (t <= t_resume) return t_stop;
    const double s = t - t_resume;
    return s <= T ? t_stop + s * s / (2 * T) : t_stop + T / 2 + (s - T);
  };
  double worst = 0;
  for (int c = 1; c <= 2500; ++c) {
    const double t = c * dt;
    const double t_mid = t - 0.5 * dt;  // the cycle's k is that of its middle
    const S k = t_mid < t_stop || t_mid > t_resume ? S(1) : S(0);
    clock.advance(k, S(dt));
    worst = std::max(worst, std::abs(static_cast<double>(clock.time()) - tau(t)));
  }
  CHECK(worst <= 1.5 * dt);
  CHECK(static_cast<double>(clock.rate()) == 1.0);
}

TEST_CASE("task clock: over random k the rate stays in [0, f(k)], falls at once and rises by at most dt/T",
          "[control][task_clock]") {
  rlfd::TaskClockParams<double> p;
  p.k_stop = 0.1;
  p.k_full = 0.9;
  p.resume_time = 0.25;
  rlfd::TaskClock<double> clock(p);
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-0.2, 1.2), udt(0.0005, 0.03);
  double r_last = clock.rate(), tau_last = clock.time();
  for (int i = 0; i < 100000; ++i) {
    const double k = u(rng), dt = udt(rng);
    const double f = std::clamp((k - 0.1) / 0.8, 0.0, 1.0);
    clock.advance(k, dt);
    const double r = clock.rate();
    REQUIRE(r >= 0.0);
    REQUIRE(r <= f + 1e-15);
    REQUIRE(r - r_last <= dt / 0.25 + 1e-12);
    if (f <= r_last) REQUIRE(r == Approx(f).margin(1e-15));  // falls at once
    REQUIRE(clock.time() - tau_last == Approx(r * dt).margin(1e-12));
    r_last = r;
    tau_last = clock.time();
  }
}

TEST_CASE("task clock: resume_time 0 follows f(k) at once", "[control][task_clock]") {
  rlfd::TaskClockParams<double> p;
  p.resume_time = 0.0;
  rlfd::TaskClock<double> clock(p);
  clock.advance(0.0, 0.01);
  CHECK(clock.rate() == 0.0);
  clock.advance(0.75, 0.01);
  CHECK(clock.rate() == 0.75);
  CHECK(clock.time() == Approx(0.0075));
}

TEST_CASE("task clock: bad input stops the clock or is ignored, never poisons it", "[control][task_clock]") {
  rlfd::TaskClock<double> clock;
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  clock.advance(1.0, 0.1);
  const double tau = clock.time();
  // A k that is not a number stops the clock (the controller failed: do not run the task on).
  clock.advance(nan, 0.1);
  CHECK(clock.rate() == 0.0);
  CHECK(clock.time() == tau);
  clock.advance(inf, 0.1);  // not finite either
  CHECK(clock.rate() == 0.0);
  // A dt that is not finite or not positive changes nothing.
  for (double dt : {nan, inf, 0.0, -0.1}) {
    clock.advance(1.0, dt);
    CHECK(clock.time() == tau);
    CHECK(clock.rate() == 0.0);
  }
  clock.reset(nan);
  CHECK(clock.time() == 0.0);
  CHECK(clock.rate() == 1.0);
  clock.reset(2.5);
  CHECK(clock.time() == 2.5);
}

TEST_CASE("task clock: parameters are checked by name", "[control][task_clock]") {
  auto make = [](double k_stop, double k_full, double resume) {
    rlfd::TaskClockParams<double> p;
    p.k_stop = k_stop;
    p.k_full = k_full;
    p.resume_time = resume;
    return rlfd::TaskClock<double>(p);
  };
  CHECK_NOTHROW(make(0.0, 1.0, 0.0));
  CHECK_THROWS_WITH(make(-0.1, 1.0, 0.3), Catch::Contains("k_stop"));
  CHECK_THROWS_WITH(make(0.5, 0.5, 0.3), Catch::Contains("k_full"));
  CHECK_THROWS_WITH(make(0.0, 1.5, 0.3), Catch::Contains("k_full"));
  CHECK_THROWS_WITH(make(0.0, 1.0, -1.0), Catch::Contains("resume_time"));
  CHECK_THROWS_WITH(make(0.0, 1.0, std::numeric_limits<double>::quiet_NaN()), Catch::Contains("resume_time"));
  CHECK_THROWS_AS(make(0.0, 1.0, -1.0), std::invalid_argument);
}

TEST_CASE("task clock: controller_time gives a rate-1 feed-forward controller the clock's target velocity",
          "[control][task_clock]") {
  // A CLIK task velocity with feed-forward at rate 1, v(t) = K (x(t) − p) + ẋ(t), evaluated at
  // controller_time(K), against the velocity wanted at the clock, K (x(τ) − p) + r ẋ(τ).
  const double K = 10.0, p = 0.123;
  rlfd::TaskClockParams<double> params;
  params.resume_time = 0.5;
  for (double k : {0.0, 0.3, 0.6, 1.0}) {
    rlfd::TaskClock<double> clock(params);
    clock.reset(2.0);
    for (int i = 0; i < 40; ++i) clock.advance(k, 0.001);
    const double tau = clock.time(), r = clock.rate(), tc = clock.controller_time(K);
    INFO("k = " << k << ", r = " << r);
    // Linear path x = 0.4 + 0.25 t: exact.
    auto x1 = [](double t) { return 0.4 + 0.25 * t; };
    const double v1 = K * (x1(tc) - p) + 0.25, want1 = K * (x1(tau) - p) + r * 0.25;
    CHECK(v1 == Approx(want1).margin(1e-12));
    // Quadratic path x = 0.3 t + 0.5 t² (ẍ = 1): off by the second-order term only.
    auto x2 = [](double t) { return 0.3 * t + 0.5 * t * t; };
    auto dx2 = [](double t) { return 0.3 + t; };
    const double v2 = K * (x2(tc) - p) + dx2(tc), want2 = K * (x2(tau) - p) + r * dx2(tau);
    const double d = (1 - r) / K;  // the shift
    // By hand: K(x(τ−d) − x(τ)) + ẋ(τ−d) − r ẋ(τ) = K(−d ẋ + d²/2) + ẋ − d − r ẋ = K d²/2 − d (with K d = 1 − r).
    CHECK(v2 - want2 == Approx(K * d * d / 2 - d).margin(1e-12));
  }
  // A gain that is not positive leaves the time alone.
  rlfd::TaskClock<double> clock;
  clock.advance(0.0, 0.01);
  CHECK(clock.controller_time(0.0) == clock.time());
  CHECK(clock.controller_time(std::numeric_limits<double>::quiet_NaN()) == clock.time());
}

TEST_CASE("task clock: advance() does not allocate", "[control][task_clock]") {
  rlfd::TaskClock<double> clock;
  double sum = 0;
  RLFD_REQUIRE_NO_ALLOC {
    for (int i = 0; i < 1000; ++i) sum += clock.advance(0.001 * i, 0.001) + clock.controller_time(10.0);
  }
  CHECK(sum > 0);
}
