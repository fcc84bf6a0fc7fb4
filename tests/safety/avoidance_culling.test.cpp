// Tests of the certified pair culling of safety/avoidance.hpp (the segment-distance lower bound
// and the branch and bound for ESF_min). Oracles: the same arm evaluated with every pair exact
// (exact_all_pairs), and the direct link_esf() of every pair that was culled, on scenes built to
// put many pairs right at the culling threshold: obstacles at gaps around rho0, beside the links'
// end caps (where the distance to the segment is not the distance to its line), moving fast.
#include "rlfd/safety/avoidance.hpp"

#include "rlfd/robot/yumi.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <type_traits>
#include <vector>

namespace {

template <typename Scalar>
using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, Scalar>;
template <typename Scalar>
using Joints = typename Chain<Scalar>::JointVector;

/// Obstacles whose surface is `gap` from a capsule's surface, measured from a point on the axis
/// line that may lie beyond the segment's ends (t in [-0.5, 1.5] of the segment), at up to `speed`.
template <typename Scalar>
std::vector<rlfd::Obstacle<Scalar>> threshold_obstacles(const Chain<Scalar>& chain, const Joints<Scalar>& q, int count,
                                                        double gap_lo, double gap_hi, double speed,
                                                        std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  typename Chain<Scalar>::Data data;
  chain.forward_kinematics(q, data);
  std::vector<rlfd::Obstacle<Scalar>> out;
  for (int j = 0; j < count; ++j) {
    const int c = static_cast<int>(unit(rng) * Chain<Scalar>::num_capsules) % Chain<Scalar>::num_capsules;
    Eigen::Matrix<Scalar, 3, 1> a, b;
    chain.capsule_segment(data, c, a, b);
    const Eigen::Vector3d ad = a.template cast<double>(), bd = b.template cast<double>();
    const Eigen::Vector3d p = ad + (-0.5 + 2.0 * unit(rng)) * (bd - ad);
    const Eigen::Vector3d dir = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double radius = 0.01 + 0.06 * unit(rng);
    const double gap = gap_lo + (gap_hi - gap_lo) * unit(rng);
    rlfd::Obstacle<Scalar> o;
    o.radius = static_cast<Scalar>(radius);
    o.center = (p + dir * (static_cast<double>(chain.capsule_radius(c)) + radius + gap)).cast<Scalar>();
    o.velocity = (Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * speed / std::sqrt(3.0)).cast<Scalar>();
    out.push_back(o);
  }
  return out;
}

/// Joint positions inside the limits (5 %–95 % of each range).
template <typename Scalar>
Joints<Scalar> random_joints(const Chain<Scalar>& chain, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Joints<Scalar> q;
  for (int i = 0; i < Chain<Scalar>::dof; ++i) {
    const double lo = static_cast<double>(chain.position_lower()(i));
    const double hi = static_cast<double>(chain.position_upper()(i));
    q(i) = static_cast<Scalar>(lo + (hi - lo) * (0.05 + 0.9 * unit(rng)));
  }
  return q;
}

/// The culled and the every-pair-exact results: identical, bit for bit (the evaluated pairs run the
/// same code, and every pair's result depends only on its own capsule and obstacle).
template <typename Result>
void check_identical(const Result& rc, const Result& re) {
  CHECK(rc.esf_min == re.esf_min);
  CHECK(rc.closest_capsule == re.closest_capsule);
  CHECK(rc.closest_obstacle == re.closest_obstacle);
  CHECK(rc.closest.esf == re.closest.esf);
  CHECK(rc.active_pairs == re.active_pairs);
  CHECK(rc.qdot0 == re.qdot0);
  CHECK(rc.evaluated_pairs <= re.evaluated_pairs);
}

}  // namespace

TEMPLATE_TEST_CASE("whole arm: culled evaluation equals every-pair-exact evaluation", "[safety][avoidance][culling]",
                   float, double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(2718);
  rlfd::AvoidanceParams<Scalar> params;
  params.alpha = Scalar(0.05);
  params.rho0 = Scalar(0.1);
  rlfd::AvoidanceParams<Scalar> exact_params = params;
  exact_params.exact_all_pairs = true;
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar> culled(params, 32), exact(exact_params, 32);
  int culled_pairs = 0, near_threshold = 0, clear_scenes = 0;
  for (int scene = 0; scene < 300; ++scene) {
    const Joints<Scalar> q = random_joints(chain, rng);
    const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(1.5)).eval();
    const int count = 1 + scene % 32;
    // Some scenes entirely beyond rho0 (the branch and bound finds ESF_min), most around it.
    const double gap_lo = scene % 5 == 0 ? 0.25 : 0.0;
    const double speed = scene % 3 == 0 ? 2.0 : 0.5;
    const auto obstacles = threshold_obstacles(chain, q, count, gap_lo, gap_lo + 0.3, speed, rng);
    const auto status_c = culled.evaluate(chain, q, qdot, obstacles);
    const auto status_e = exact.evaluate(chain, q, qdot, obstacles);
    INFO("scene " << scene);
    REQUIRE(status_c == status_e);
    const auto& rc = culled.result();
    const auto& re = exact.result();
    check_identical(rc, re);
    if (re.active_pairs == 0) ++clear_scenes;
    // Every culled pair is certified: its exact ESF exceeds rho0 and ESF_min.
    for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
      for (int j = 0; j < count; ++j) {
        const Scalar e = exact.pair(c, j).esf;
        if (std::abs(e - params.rho0) < Scalar(0.05)) ++near_threshold;
        if (culled.pair_evaluated(c, j)) continue;
        ++culled_pairs;
        CHECK(e > params.rho0);
        CHECK(e >= rc.esf_min);
        CHECK(exact.pair(c, j).distance > Scalar(0));
      }
  }
  CHECK(culled_pairs > 1000);    // the culling is exercised...
  CHECK(near_threshold > 1000);  // ...close to its threshold
  CHECK(clear_scenes > 20);      // and the branch and bound too
}

// The SIMD passes compute the culling bound in single precision with a slack proportional to the
// scene's coordinates: far from the origin it must stay certified (and still cull). The whole scene
// (every frame and every obstacle) is translated; velocities are translation invariant.
TEMPLATE_TEST_CASE("whole arm: the culling stays certified far from the origin", "[safety][avoidance][culling]", float,
                   double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(31415);
  rlfd::AvoidanceParams<Scalar> params;
  params.alpha = Scalar(0.05);
  rlfd::AvoidanceParams<Scalar> exact_params = params;
  exact_params.exact_all_pairs = true;
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar> culled(params, 16), exact(exact_params, 16);
  // Float resolves 2 mm at 30 km but the ESF of a link then carries that rounding: 30 m is its test.
  const std::vector<double> offsets =
      std::is_same<Scalar, float>::value ? std::vector<double>{30.0} : std::vector<double>{30.0, 1000.0, 30000.0};
  for (const double offset : offsets) {
    const Eigen::Matrix<Scalar, 3, 1> shift = (Eigen::Vector3d(1.0, -0.6, 0.3) * offset).cast<Scalar>();
    int culled_pairs = 0;
    for (int scene = 0; scene < 60; ++scene) {
      const Joints<Scalar> q = random_joints(chain, rng);
      const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(1.5)).eval();
      const int count = 1 + scene % 16;
      auto obstacles = threshold_obstacles(chain, q, count, scene % 4 == 0 ? 0.2 : 0.0, 0.3, 1.0, rng);
      typename Chain<Scalar>::Data data;
      chain.forward_kinematics(q, data);
      chain.frame_velocities(qdot, data);
      for (auto& p : data.p) p += shift;
      data.p_tool += shift;
      for (auto& o : obstacles) o.center += shift;
      INFO("offset " << offset << " scene " << scene);
      REQUIRE(culled.evaluate(chain, data, obstacles.data(), count) ==
              exact.evaluate(chain, data, obstacles.data(), count));
      check_identical(culled.result(), exact.result());
      for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
        for (int j = 0; j < count; ++j)
          if (!culled.pair_evaluated(c, j)) {
            ++culled_pairs;
            CHECK(exact.pair(c, j).esf > params.rho0);
            CHECK(exact.pair(c, j).esf >= culled.result().esf_min);
          }
    }
    INFO("offset " << offset);
    // The bound still culls up to a kilometre; at 30 km its slack (2^-16 of the coordinates, ~0.7 m)
    // leaves nearly every pair to the exact kernel: slower, still exact (checked above).
    if (offset <= 1000.0) CHECK(culled_pairs > 100);
  }
}

// Clear scenes (every pair's lower bound beyond rho0: q̇0 = 0) take one batch pass for ESF_min:
// the pairs whose lower bound is below the smallest certified upper bound. Oracle: every pair exact,
// also far from the origin, where the single-precision slack of both bounds is coarse.
TEMPLATE_TEST_CASE("whole arm: clear scenes find the exact ESF_min in one pass", "[safety][avoidance][culling]", float,
                   double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(1618);
  rlfd::AvoidanceParams<Scalar> params;
  params.alpha = Scalar(0.03);
  params.rho0 = Scalar(0.1);
  rlfd::AvoidanceParams<Scalar> exact_params = params;
  exact_params.exact_all_pairs = true;
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar> culled(params, 16), exact(exact_params, 16);
  const std::vector<double> offsets =
      std::is_same<Scalar, float>::value ? std::vector<double>{0.0, 30.0} : std::vector<double>{0.0, 30.0, 1000.0};
  for (const double offset : offsets) {
    const Eigen::Matrix<Scalar, 3, 1> shift = (Eigen::Vector3d(-0.4, 1.0, 0.7) * offset).cast<Scalar>();
    int clear_scenes = 0, evaluated = 0, all_pairs = 0;
    for (int scene = 0; scene < 150; ++scene) {
      const Joints<Scalar> q = random_joints(chain, rng);
      const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(0.5)).eval();
      const int count = 1 + scene % 16;
      auto obstacles = threshold_obstacles(chain, q, count, 0.3, 0.8, 0.5, rng);
      typename Chain<Scalar>::Data data;
      chain.forward_kinematics(q, data);
      chain.frame_velocities(qdot, data);
      for (auto& p : data.p) p += shift;
      data.p_tool += shift;
      for (auto& o : obstacles) o.center += shift;
      INFO("offset " << offset << " scene " << scene);
      REQUIRE(culled.evaluate(chain, data, obstacles.data(), count) ==
              exact.evaluate(chain, data, obstacles.data(), count));
      const auto& rc = culled.result();
      const auto& re = exact.result();
      check_identical(rc, re);
      if (re.active_pairs != 0) continue;
      ++clear_scenes;
      evaluated += rc.evaluated_pairs;
      all_pairs += re.evaluated_pairs;
      CHECK(rc.evaluated_pairs >= 1);  // ESF_min is always an exact pair
      for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
        for (int j = 0; j < count; ++j)
          if (!culled.pair_evaluated(c, j)) CHECK(exact.pair(c, j).esf >= rc.esf_min);
    }
    INFO("offset " << offset);
    CHECK(clear_scenes > 100);
    // Near the origin the bounds are tight: a small fraction of the pairs is evaluated.
    if (offset <= 30.0) CHECK(evaluated * 4 < all_pairs);
  }
}

// AvoidanceParams::esf_min_horizon: ESF_min exact up to the horizon, a certified lower bound beyond
// it. Oracle: the same scenes with every pair exact and no horizon (the exact ESF_min of every
// pair). Scenes from contact to well beyond rho0, so that all three outcomes occur: a pair within
// rho0 (exact, as without a horizon), nothing within rho0 but a pair evaluated (the branch and
// bound skipped on the pairs not evaluated), and nothing evaluated at all (a clear scene).
TEMPLATE_TEST_CASE("whole arm: ESF_min beyond the horizon is a certified lower bound", "[safety][avoidance][culling]",
                   float, double, long double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(4242);
  rlfd::AvoidanceParams<Scalar> params;
  params.alpha = Scalar(0.04);
  params.rho0 = Scalar(0.1);
  rlfd::AvoidanceParams<Scalar> exact_params = params;
  exact_params.exact_all_pairs = true;
  rlfd::AvoidanceParams<Scalar> horizon_params = params;
  horizon_params.esf_min_horizon = params.rho0;
  rlfd::AvoidanceParams<Scalar> below_params = params;  // a horizon below rho0 acts as rho0
  below_params.esf_min_horizon = Scalar(-1);
  rlfd::AvoidanceParams<Scalar> far_params = params;  // a horizon beyond every ESF: always exact
  far_params.esf_min_horizon = Scalar(100);
  rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar> exact(exact_params, 16), horizon(horizon_params, 16),
      below(below_params, 16), far(far_params, 16);
  int within = 0, bound_after_pairs = 0, bound_clear = 0;
  for (int scene = 0; scene < 600; ++scene) {
    const Joints<Scalar> q = random_joints(chain, rng);
    const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(0.8)).eval();
    const int count = scene % 3 == 1 ? 1 + scene % 3 : 1 + scene % 16;
    // gaps 0–0.3 m (mostly within rho0), 0.1–0.2 m (just beyond it: pairs listed by their lower
    // bound, none within rho0), 0.3–0.6 m (clear)
    const double gap_lo = scene % 3 == 0 ? 0.0 : (scene % 3 == 1 ? 0.1 : 0.3);
    const double gap_hi = scene % 3 == 1 ? 0.2 : gap_lo + 0.3;
    const auto obstacles = threshold_obstacles(chain, q, count, gap_lo, gap_hi, 0.6, rng);
    INFO("scene " << scene);
    const auto status = exact.evaluate(chain, q, qdot, obstacles);
    REQUIRE(horizon.evaluate(chain, q, qdot, obstacles) == status);
    REQUIRE(below.evaluate(chain, q, qdot, obstacles) == status);
    REQUIRE(far.evaluate(chain, q, qdot, obstacles) == status);
    const auto& re = exact.result();
    const auto& rh = horizon.result();
    CHECK(re.esf_min_exact);
    CHECK(far.result().esf_min_exact);
    check_identical(far.result(), re);
    // Below rho0 the horizon changes nothing: the same evaluation as at rho0.
    CHECK(below.result().esf_min == rh.esf_min);
    CHECK(below.result().esf_min_exact == rh.esf_min_exact);
    CHECK(below.result().evaluated_pairs == rh.evaluated_pairs);
    CHECK(rh.qdot0 == re.qdot0);
    if (rh.esf_min_exact) {
      check_identical(rh, re);
      if (re.esf_min <= params.rho0) ++within;
      continue;
    }
    // Beyond the horizon: nothing within rho0, q̇0 = 0, and esf_min a lower bound above rho0.
    CHECK(re.active_pairs == 0);
    CHECK(status == rlfd::AvoidanceStatus::kClear);
    CHECK(rh.esf_min > params.rho0);
    CHECK(rh.esf_min <= re.esf_min);
    CHECK(rh.closest_capsule == -1);
    CHECK(rh.closest_obstacle == -1);
    CHECK(rh.qdot0.isZero());
    CHECK(rh.evaluated_pairs < re.evaluated_pairs);
    // The next cycle's esf_min_previous is the bound reported.
    const Scalar reported = rh.esf_min;
    horizon.evaluate(chain, q, qdot, obstacles);
    CHECK(horizon.result().esf_min_previous == reported);
    if (rh.evaluated_pairs > 0)
      ++bound_after_pairs;
    else
      ++bound_clear;
  }
  INFO("within rho0 " << within << ", bound after pairs " << bound_after_pairs << ", clear " << bound_clear);
  CHECK(within > 60);             // (each outcome seen often: the counts vary with the compiler's order of
  CHECK(bound_after_pairs > 10);  // evaluating the scene generator's random arguments)
  CHECK(bound_clear > 60);
}
