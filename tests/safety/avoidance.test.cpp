// Tests of safety/avoidance.hpp on the YuMi: Eqs. (12)–(14), ESF_min and the real-time contract.
// Oracles: a brute-force loop over every capsule–obstacle pair built from the robot model's own
// point velocities, q̇0 summed with the robot model's point Jacobians (the implementation uses a
// force/moment recursion instead), central differences of the ESF along q̇0.
#include "rlfd/safety/avoidance.hpp"

#include "rlfd/robot/yumi.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace {

template <typename Scalar>
using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, Scalar>;
template <typename Scalar>
using Avoidance = rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar>;
template <typename Scalar>
using Joints = typename Chain<Scalar>::JointVector;
template <typename Scalar>
using V3 = Eigen::Matrix<Scalar, 3, 1>;

template <typename Scalar>
Joints<Scalar> random_q(const Chain<Scalar>& chain, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Joints<Scalar> q;
  for (int i = 0; i < Chain<Scalar>::dof; ++i) {
    const double lo = static_cast<double>(chain.position_lower()(i));
    const double hi = static_cast<double>(chain.position_upper()(i));
    q(i) = static_cast<Scalar>(lo + (hi - lo) * (0.1 + 0.8 * unit(rng)));
  }
  return q;
}

/// Obstacles around the arm: each beside a random capsule, its surface `gap` away from the capsule's
/// surface (gap drawn from [gap_lo, gap_hi]), moving at up to `speed`.
template <typename Scalar>
std::vector<rlfd::Obstacle<Scalar>> obstacles_near(const Chain<Scalar>& chain, const Joints<Scalar>& q, int count,
                                                   double gap_lo, double gap_hi, double speed, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  typename Chain<Scalar>::Data data;
  chain.forward_kinematics(q, data);
  std::vector<rlfd::Obstacle<Scalar>> out;
  for (int j = 0; j < count; ++j) {
    const int c = static_cast<int>(unit(rng) * Chain<Scalar>::num_capsules) % Chain<Scalar>::num_capsules;
    V3<Scalar> a, b;
    chain.capsule_segment(data, c, a, b);
    const Eigen::Vector3d p = (a + static_cast<Scalar>(unit(rng)) * (b - a)).template cast<double>();
    const Eigen::Vector3d dir = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double radius = 0.01 + 0.05 * unit(rng);
    const double gap = gap_lo + (gap_hi - gap_lo) * unit(rng);
    rlfd::Obstacle<Scalar> o;
    o.radius = static_cast<Scalar>(radius);
    o.center = (p + dir * (static_cast<double>(chain.capsule_radius(c)) + radius + gap)).cast<Scalar>();
    o.velocity = (Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * speed / std::sqrt(3.0)).cast<Scalar>();
    out.push_back(o);
  }
  return out;
}

/// Brute force: every pair from the robot model's own kinematics, the minimum, and
/// q̇0 = Σ k_v J_{S,v}ᵀ Δp_S with the model's point Jacobians.
template <typename Scalar>
struct BruteForce {
  Scalar esf_min = Eigen::NumTraits<Scalar>::highest();
  int capsule = -1, obstacle = -1, active = 0;
  Joints<Scalar> qdot0 = Joints<Scalar>::Zero();
};

template <typename Scalar>
BruteForce<Scalar> brute_force(const Chain<Scalar>& chain, const Joints<Scalar>& q, const Joints<Scalar>& qdot,
                               const std::vector<rlfd::Obstacle<Scalar>>& obstacles,
                               const rlfd::AvoidanceParams<Scalar>& params) {
  typename Chain<Scalar>::Data data;
  chain.forward_kinematics(q, data);
  chain.frame_velocities(qdot, data);
  BruteForce<Scalar> out;
  for (int c = 0; c < Chain<Scalar>::num_capsules; ++c) {
    rlfd::MovingCapsule<Scalar> cap;
    chain.capsule_segment(data, c, cap.a, cap.b);
    cap.radius = chain.capsule_radius(c);
    const int frame = chain.capsule_frame(c);
    cap.velocity_a = chain.point_velocity(data, frame, cap.a);
    cap.omega = data.w[static_cast<std::size_t>(frame)];
    for (std::size_t j = 0; j < obstacles.size(); ++j) {
      const auto e = rlfd::link_esf(cap, obstacles[j], params.alpha);
      if (e.esf < out.esf_min) {
        out.esf_min = e.esf;
        out.capsule = c;
        out.obstacle = static_cast<int>(j);
      }
      if (e.esf <= params.rho0) {
        ++out.active;
        const Scalar gap = params.rho0 - e.esf;
        const V3<Scalar> dp = params.eta * gap * gap * e.gradient;
        typename Chain<Scalar>::LinearJacobian J;
        chain.point_jacobian(data, frame, e.point, J);
        out.qdot0 += params.k_v * J.transpose() * dp;
      }
    }
  }
  return out;
}

/// ESF of one pair for a static arm at q (the derivative test moves q along q̇0).
template <typename Scalar>
Scalar pair_esf_at(const Chain<Scalar>& chain, const Joints<Scalar>& q, int capsule,
                   const rlfd::Obstacle<Scalar>& obstacle, Scalar alpha) {
  typename Chain<Scalar>::Data data;
  chain.forward_kinematics(q, data);
  chain.frame_velocities(Joints<Scalar>::Zero(), data);
  rlfd::MovingCapsule<Scalar> cap;
  chain.capsule_segment(data, capsule, cap.a, cap.b);
  cap.radius = chain.capsule_radius(capsule);
  return rlfd::link_esf(cap, obstacle, alpha).esf;
}

}  // namespace

TEMPLATE_TEST_CASE("whole arm: ESF_min and q̇0 equal the brute-force oracle", "[safety][avoidance]", float, double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(31337);
  rlfd::AvoidanceParams<Scalar> params;
  params.rho0 = Scalar(0.1);
  params.eta = Scalar(40);
  params.k_v = Scalar(2);
  params.alpha = Scalar(0.03);
  for (const bool exact_all : {false, true}) {
    params.exact_all_pairs = exact_all;
    Avoidance<Scalar> avoidance(params, 64);
    int active_scenes = 0, clear_scenes = 0;
    for (int scene = 0; scene < 150; ++scene) {
      const Joints<Scalar> q = random_q(chain, rng);
      const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(0.8)).eval();
      const int count = 1 + scene % 12;
      const double gap_lo = scene % 4 == 0 ? 0.15 : 0.0;  // some scenes entirely clear of rho0
      const auto obstacles = obstacles_near(chain, q, count, gap_lo, gap_lo + 0.2, 0.6, rng);
      const auto status = avoidance.evaluate(chain, q, qdot, obstacles);
      const auto oracle = brute_force(chain, q, qdot, obstacles, params);
      const auto& r = avoidance.result();
      INFO("scene " << scene << " exact_all " << exact_all);
      REQUIRE(status != rlfd::AvoidanceStatus::kInvalidInput);
      const Scalar tol = 100 * rlfd::test::default_tolerance<Scalar>();
      CHECK(std::abs(r.esf_min - oracle.esf_min) <= tol);
      if (std::abs(r.esf_min - oracle.esf_min) <= tol && r.closest_capsule != oracle.capsule) {
        // a tie between two pairs: both must have the same value
        CHECK(std::abs(avoidance.pair(oracle.capsule, oracle.obstacle).esf - r.esf_min) <= tol);
      } else {
        CHECK(r.closest_capsule == oracle.capsule);
        CHECK(r.closest_obstacle == oracle.obstacle);
      }
      CHECK(r.closest_frame == chain.capsule_frame(r.closest_capsule));
      CHECK(r.active_pairs == oracle.active);
      const double scale = 1.0 + static_cast<double>(oracle.qdot0.norm());
      RLFD_CHECK_APPROX(r.qdot0, oracle.qdot0, 1000 * rlfd::test::default_tolerance<Scalar>() * scale,
                        1000 * rlfd::test::default_tolerance<Scalar>());
      if (oracle.active > 0) ++active_scenes;
      if (oracle.active == 0) {
        ++clear_scenes;
        CHECK(status == rlfd::AvoidanceStatus::kClear);
        CHECK(r.qdot0 == Joints<Scalar>::Zero());  // exactly zero when every ESF > rho0
      }
      if (exact_all) CHECK(r.evaluated_pairs == count * Chain<Scalar>::num_capsules);
      // Every exactly evaluated pair matches the direct pair ESF (the skipped ones were certified),
      // to rounding: the whole arm takes the axis direction from the link frame's constant one
      // (R_k u_local, not (b - a)/|b - a|), and the batched kernel rounds in its own order.
      for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
        for (int j = 0; j < count; ++j)
          if (avoidance.pair_evaluated(c, j)) {
            const auto direct =
                rlfd::link_esf(avoidance.capsule(c), obstacles[static_cast<std::size_t>(j)], params.alpha);
            CHECK(std::abs(avoidance.pair(c, j).esf - direct.esf) <= rlfd::test::default_tolerance<Scalar>());
            CHECK(avoidance.pair(c, j).status == direct.status);
          }
    }
    CHECK(active_scenes > 50);
    CHECK(clear_scenes > 10);
  }
}

/// Minimum ESF of one obstacle over every capsule of a static arm at q (oracle helper).
template <typename Scalar>
Scalar obstacle_min_esf(const Chain<Scalar>& chain, const Joints<Scalar>& q, const rlfd::Obstacle<Scalar>& obstacle,
                        Scalar alpha) {
  Scalar best = Eigen::NumTraits<Scalar>::highest();
  for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
    best = std::min(best, pair_esf_at(chain, q, c, obstacle, alpha));
  return best;
}

/// The avoidance potential Φ(q) = Σ_S (ρ0 − ESF_S)₊³ over every capsule–obstacle pair of a static
/// arm. With velocities fixed, ∂Φ/∂q = −3 Σ_S (ρ0 − ESF_S)² J_Sᵀ ∂ESF_S/∂x = −3/(η k_v) q̇0: Eq. (14)
/// is steepest descent on Φ, so Φ must fall along q̇0 in every scene, whatever the geometry.
template <typename Scalar>
Scalar danger(const Chain<Scalar>& chain, const Joints<Scalar>& q, const std::vector<rlfd::Obstacle<Scalar>>& obstacles,
              const rlfd::AvoidanceParams<Scalar>& params) {
  Scalar sum = 0;
  for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
    for (const auto& o : obstacles) {
      const Scalar gap = params.rho0 - pair_esf_at(chain, q, c, o, params.alpha);
      if (gap > 0) sum += gap * gap * gap;
    }
  return sum;
}

TEMPLATE_TEST_CASE("whole arm: q̇0 moves the closest link away", "[safety][avoidance]", float, double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(2024);
  rlfd::AvoidanceParams<Scalar> params;
  params.rho0 = Scalar(0.12);
  params.exact_all_pairs = true;
  Avoidance<Scalar> avoidance(params, 8);
  const Scalar h = Scalar(std::is_same<Scalar, float>::value ? 2e-3 : 1e-5);
  int several = 0, scenes = 0, isolated = 0, positive_all = 0;
  for (int scene = 0; scene < 1000 && scenes < 80; ++scene) {
    const Joints<Scalar> q = random_q(chain, rng);
    // One obstacle close to a link and, in most scenes, up to five more within rho0 of some link,
    // at least 5 cm farther than the closest one.
    // The close obstacle is kept only when a single capsule is near it (its second-nearest capsule
    // at least 5 cm farther), so that "the closest link" is well defined.
    auto obstacles = obstacles_near(chain, q, 1, 0.005, 0.02, 0.5, rng);
    Scalar closest = 0, second = 0;
    for (int attempt = 0; attempt < 50; ++attempt) {
      closest = second = Eigen::NumTraits<Scalar>::highest();
      for (int c = 0; c < Chain<Scalar>::num_capsules; ++c) {
        const Scalar e = pair_esf_at(chain, q, c, obstacles[0], params.alpha);
        if (e < closest) {
          second = closest;
          closest = e;
        } else if (e < second) {
          second = e;
        }
      }
      if (closest > Scalar(0) && second > closest + Scalar(0.05)) break;
      obstacles = obstacles_near(chain, q, 1, 0.005, 0.02, 0.5, rng);
    }
    if (!(closest > Scalar(0) && second > closest + Scalar(0.05))) continue;
    ++scenes;
    const int extra = scene % 6;
    for (int attempt = 0; attempt < 200 && static_cast<int>(obstacles.size()) < 1 + extra; ++attempt) {
      const auto candidate = obstacles_near(chain, q, 1, 0.04, 0.2, 0.5, rng);
      if (obstacle_min_esf(chain, q, candidate[0], params.alpha) > closest + Scalar(0.05))
        obstacles.push_back(candidate[0]);
    }
    if (obstacles.size() > 2) ++several;
    const Joints<Scalar> qdot = Joints<Scalar>::Zero();  // static arm: the field depends on q through S only
    const auto status = avoidance.evaluate(chain, q, qdot, obstacles);
    const auto& r = avoidance.result();
    INFO("scene " << scene << ", obstacles " << obstacles.size() << ", ESF_min " << r.esf_min);
    REQUIRE((status == rlfd::AvoidanceStatus::kActive || status == rlfd::AvoidanceStatus::kContact));
    REQUIRE(r.closest_obstacle == 0);
    const Joints<Scalar> dir = r.qdot0.normalized();

    // Always: the total danger falls along q̇0 (central differences in q).
    const Scalar d_danger = (danger(chain, (q + h * dir).eval(), obstacles, params) -
                             danger(chain, (q - h * dir).eval(), obstacles, params)) /
                            (Scalar(2) * h);
    CHECK(d_danger < Scalar(0));

    // The closest link moves away whenever its own push dominates q̇0 in joint space:
    // d ESF*/dt = ∇*ᵀ J* q̇0 = k_v (J*ᵀ∇*)·(J*ᵀΔp* + Σ_others J_cᵀΔp_c), which Cauchy–Schwarz makes
    // positive when |J*ᵀΔp*| > Σ_others |J_cᵀΔp_c| (Jacobians from the robot model). Otherwise it is
    // not guaranteed (an obstacle wedged between two links, or a strong push on a distal link that
    // swings a proximal one): then only the total danger must fall.
    typename Chain<Scalar>::Data data;
    chain.forward_kinematics(q, data);
    Scalar own = 0, others = 0;
    for (int c = 0; c < Chain<Scalar>::num_capsules; ++c)
      for (int j = 0; j < static_cast<int>(obstacles.size()); ++j) {
        const auto& e = avoidance.pair(c, j);
        if (!(e.esf <= params.rho0)) continue;
        typename Chain<Scalar>::LinearJacobian J;
        chain.point_jacobian(data, chain.capsule_frame(c), e.point, J);
        const Scalar gap = params.rho0 - e.esf;
        const Scalar push = (J.transpose() * (params.eta * gap * gap * e.gradient)).norm();
        if (c == r.closest_capsule && j == r.closest_obstacle)
          own = push;
        else
          others += push;
      }
    const bool dominated = own > others;
    {  // statistics over all scenes
      const Scalar p0 = pair_esf_at(chain, (q + h * dir).eval(), r.closest_capsule, obstacles[0], params.alpha);
      const Scalar m0 = pair_esf_at(chain, (q - h * dir).eval(), r.closest_capsule, obstacles[0], params.alpha);
      if (p0 > m0) ++positive_all;
    }
    if (!dominated) continue;
    ++isolated;
    const auto& obstacle = obstacles[0];
    const Scalar plus = pair_esf_at(chain, (q + h * dir).eval(), r.closest_capsule, obstacle, params.alpha);
    const Scalar minus = pair_esf_at(chain, (q - h * dir).eval(), r.closest_capsule, obstacle, params.alpha);
    CHECK((plus - minus) / (Scalar(2) * h) > Scalar(0));
    // ESF_min itself rises along q̇0.
    Avoidance<Scalar> probe(params, 8);
    probe.evaluate(chain, (q + Scalar(1e-3) * dir).eval(), qdot, obstacles);
    CHECK(probe.esf_min() > r.esf_min);
  }
  CHECK(scenes == 80);
  CHECK(several > 40);
  CHECK(isolated > 40);
  // Without the dominance condition the closest link still moves away in nearly every scene
  // (77 of 80 with GCC's random stream); the few exceptions are the wedged cases above.
  CHECK(positive_all >= scenes * 9 / 10);
}

TEMPLATE_TEST_CASE("whole arm: q̇0 is zero when every ESF exceeds rho0", "[safety][avoidance]", float, double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(77);
  rlfd::AvoidanceParams<Scalar> params;
  Avoidance<Scalar> avoidance(params, 16);
  int scenes = 0;
  for (int scene = 0; scene < 1000 && scenes < 50; ++scene) {
    const Joints<Scalar> q = random_q(chain, rng);
    const Joints<Scalar> qdot = (Joints<Scalar>::Random() * Scalar(0.3)).eval();
    const auto obstacles = obstacles_near(chain, q, 1 + scene % 16, 0.1, 0.5, 0.3, rng);
    const auto oracle = brute_force(chain, q, qdot, obstacles, params);
    if (!(oracle.esf_min > params.rho0)) continue;  // the premise: every ESF > rho0
    ++scenes;
    const auto status = avoidance.evaluate(chain, q, qdot, obstacles);
    INFO("scene " << scene);
    CHECK(status == rlfd::AvoidanceStatus::kClear);
    CHECK(avoidance.qdot0() == Joints<Scalar>::Zero());
    CHECK(avoidance.result().active_pairs == 0);
    CHECK(std::abs(avoidance.esf_min() - oracle.esf_min) <= 100 * rlfd::test::default_tolerance<Scalar>());
    CHECK(avoidance.result().closest_capsule == oracle.capsule);
    CHECK(avoidance.result().closest_obstacle == oracle.obstacle);
  }
  CHECK(scenes == 50);
  // No obstacle at all.
  const Joints<Scalar> q = random_q(chain, rng);
  CHECK(avoidance.evaluate(chain, q, Joints<Scalar>::Zero(), nullptr, 0) == rlfd::AvoidanceStatus::kClear);
  CHECK(avoidance.qdot0() == Joints<Scalar>::Zero());
  CHECK(avoidance.esf_min() == Eigen::NumTraits<Scalar>::highest());
  CHECK(avoidance.result().closest_capsule == -1);
}

TEMPLATE_TEST_CASE("whole arm: evaluate is noexcept and allocation-free", "[safety][avoidance][no_alloc]", float,
                   double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(5);
  rlfd::AvoidanceParams<Scalar> params;
  Avoidance<Scalar> avoidance(params, 8);
  const Joints<Scalar> q = random_q(chain, rng);
  const Joints<Scalar> qdot = Joints<Scalar>::Constant(Scalar(0.2));
  const auto obstacles = obstacles_near(chain, q, 8, 0.0, 0.2, 0.5, rng);
  typename Chain<Scalar>::Data data;
  static_assert(noexcept(avoidance.evaluate(chain, q, qdot, obstacles.data(), 8)), "evaluate must be noexcept");
  static_assert(noexcept(avoidance.evaluate(chain, data, obstacles.data(), 8)), "evaluate must be noexcept");
  rlfd::AvoidanceStatus status = rlfd::AvoidanceStatus::kClear;
  RLFD_REQUIRE_NO_ALLOC {
    for (int i = 0; i < 5; ++i) status = avoidance.evaluate(chain, q, qdot, obstacles.data(), 8);
    chain.forward_kinematics(q, data);
    chain.frame_velocities(qdot, data);
    status = avoidance.evaluate(chain, data, obstacles.data(), 8);
  }
  CHECK(status != rlfd::AvoidanceStatus::kInvalidInput);
  // The precomputed-kinematics entry point gives the same answer as the full one.
  const auto full = avoidance.evaluate(chain, q, qdot, obstacles.data(), 8);
  const Joints<Scalar> qdot0 = avoidance.qdot0();
  CHECK(avoidance.evaluate(chain, data, obstacles.data(), 8) == full);
  CHECK(avoidance.qdot0() == qdot0);
}

TEMPLATE_TEST_CASE("whole arm: bad input gives a safe output and a status", "[safety][avoidance][guards]", float,
                   double) {
  using Scalar = TestType;
  const Chain<Scalar> chain;
  std::mt19937_64 rng(9);
  rlfd::AvoidanceParams<Scalar> params;
  Avoidance<Scalar> avoidance(params, 4);
  const Joints<Scalar> q = random_q(chain, rng);
  const Joints<Scalar> qdot = Joints<Scalar>::Zero();
  auto obstacles = obstacles_near(chain, q, 4, 0.0, 0.05, 0.2, rng);
  const auto expect_safe = [&](rlfd::AvoidanceStatus expected, rlfd::AvoidanceStatus got) {
    CHECK(got == expected);
    CHECK(avoidance.result().status == expected);
    CHECK(avoidance.qdot0() == Joints<Scalar>::Zero());
    CHECK(avoidance.esf_min() == Scalar(0));
  };
  SECTION("NaN obstacle") {
    obstacles[2].center.y() = std::numeric_limits<Scalar>::quiet_NaN();
    expect_safe(rlfd::AvoidanceStatus::kInvalidInput, avoidance.evaluate(chain, q, qdot, obstacles));
  }
  SECTION("infinite obstacle velocity") {
    obstacles[1].velocity.x() = std::numeric_limits<Scalar>::infinity();
    expect_safe(rlfd::AvoidanceStatus::kInvalidInput, avoidance.evaluate(chain, q, qdot, obstacles));
  }
  SECTION("negative obstacle radius") {
    obstacles[0].radius = Scalar(-0.01);
    expect_safe(rlfd::AvoidanceStatus::kInvalidInput, avoidance.evaluate(chain, q, qdot, obstacles));
  }
  SECTION("NaN joint position or rate") {
    Joints<Scalar> bad = q;
    bad(3) = std::numeric_limits<Scalar>::quiet_NaN();
    expect_safe(rlfd::AvoidanceStatus::kInvalidInput, avoidance.evaluate(chain, bad, qdot, obstacles));
    expect_safe(rlfd::AvoidanceStatus::kInvalidInput, avoidance.evaluate(chain, q, bad, obstacles));
  }
  SECTION("more obstacles than the capacity, a null list, a negative count") {
    obstacles.push_back(obstacles[0]);
    expect_safe(rlfd::AvoidanceStatus::kCapacityExceeded, avoidance.evaluate(chain, q, qdot, obstacles));
    expect_safe(rlfd::AvoidanceStatus::kCapacityExceeded, avoidance.evaluate(chain, q, qdot, nullptr, 2));
    expect_safe(rlfd::AvoidanceStatus::kCapacityExceeded, avoidance.evaluate(chain, q, qdot, obstacles.data(), -1));
    // A good call afterwards works again.
    obstacles.pop_back();
    CHECK(avoidance.evaluate(chain, q, qdot, obstacles) != rlfd::AvoidanceStatus::kInvalidInput);
  }
  SECTION("an obstacle inside a link: contact, negative ESF_min, a push away") {
    typename Chain<Scalar>::Data data;
    chain.forward_kinematics(q, data);
    V3<Scalar> a, b;
    chain.capsule_segment(data, 3, a, b);
    rlfd::Obstacle<Scalar> inside;
    const V3<Scalar> axis = (b - a).normalized();
    V3<Scalar> side = axis.unitOrthogonal();
    inside.center = (Scalar(0.5) * (a + b) + Scalar(0.03) * side).eval();
    inside.radius = Scalar(0.02);
    std::vector<rlfd::Obstacle<Scalar>> one{inside};
    const auto status = avoidance.evaluate(chain, q, qdot, one);
    CHECK(status == rlfd::AvoidanceStatus::kContact);
    CHECK(avoidance.esf_min() < Scalar(0));
    CHECK(avoidance.result().closest.status == rlfd::EsfStatus::kPenetration);
    CHECK(avoidance.qdot0().norm() > Scalar(0));
    CHECK(std::isfinite(static_cast<double>(avoidance.qdot0().norm())));
  }
  SECTION("out-of-range pair queries") {
    avoidance.evaluate(chain, q, qdot, obstacles);
    CHECK(avoidance.pair(-1, 0).status == rlfd::EsfStatus::kInvalidInput);
    CHECK(avoidance.pair(0, 4).status == rlfd::EsfStatus::kInvalidInput);
    CHECK_FALSE(avoidance.pair_evaluated(8, 0));
  }
}

TEST_CASE("whole arm: setup validates the gains", "[safety][avoidance][setup]") {
  rlfd::AvoidanceParams<double> good;
  CHECK_NOTHROW(Avoidance<double>(good, 0));
  const auto message_of = [](const rlfd::AvoidanceParams<double>& p, int capacity) {
    try {
      Avoidance<double> a(p, capacity);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  auto p = good;
  p.rho0 = 0;
  CHECK_THAT(message_of(p, 4), Catch::Contains("rho0"));
  p = good;
  p.alpha = -0.1;
  CHECK_THAT(message_of(p, 4), Catch::Contains("alpha"));
  p = good;
  p.eta = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(message_of(p, 4), Catch::Contains("eta"));
  p = good;
  p.k_v = -1;
  CHECK_THAT(message_of(p, 4), Catch::Contains("k_v"));
  p = good;
  p.esf_min_horizon = std::numeric_limits<double>::quiet_NaN();
  CHECK_THAT(message_of(p, 4), Catch::Contains("esf_min_horizon"));
  p = good;
  p.esf_min_horizon = 0.1;  // finite, infinite and values below rho0 are all valid
  CHECK_NOTHROW(Avoidance<double>(p, 4));
  CHECK_THAT(message_of(good, -3), Catch::Contains("obstacle_capacity"));
}

TEST_CASE("whole arm: previous ESF_min for the k adaptation", "[safety][avoidance]") {
  const Chain<double> chain;
  std::mt19937_64 rng(3);
  Avoidance<double> avoidance(rlfd::AvoidanceParams<double>{}, 4);
  const Joints<double> q = random_q(chain, rng);
  auto obstacles = obstacles_near(chain, q, 2, 0.02, 0.05, 0.0, rng);
  avoidance.evaluate(chain, q, Joints<double>::Zero(), obstacles);
  const double first = avoidance.esf_min();
  CHECK(avoidance.result().esf_min_previous == first);
  obstacles[0].center += Eigen::Vector3d(0.01, 0.0, 0.0);
  avoidance.evaluate(chain, q, Joints<double>::Zero(), obstacles);
  CHECK(avoidance.result().esf_min_previous == first);
  avoidance.reset();
  avoidance.evaluate(chain, q, Joints<double>::Zero(), obstacles);
  CHECK(avoidance.result().esf_min_previous == avoidance.esf_min());
}

TEMPLATE_TEST_CASE("Eq. (12): the repulsive displacement", "[safety][avoidance]", float, double) {
  using Scalar = TestType;
  const V3<Scalar> g(Scalar(0.6), Scalar(0.8), Scalar(0));
  CHECK(rlfd::repulsive_displacement(Scalar(0.2), g, Scalar(0.1), Scalar(5)) == V3<Scalar>::Zero());
  CHECK(rlfd::repulsive_displacement(Scalar(0.1), g, Scalar(0.1), Scalar(5)) == V3<Scalar>::Zero());
  const V3<Scalar> dp = rlfd::repulsive_displacement(Scalar(0.04), g, Scalar(0.1), Scalar(5));
  RLFD_CHECK_APPROX(dp, (Scalar(5 * 0.06 * 0.06) * g).eval(), rlfd::test::default_tolerance<Scalar>(), 0);
  // Grows as the field shrinks, and keeps growing inside (negative ESF).
  CHECK(rlfd::repulsive_displacement(Scalar(-0.01), g, Scalar(0.1), Scalar(5)).norm() > dp.norm());
}
