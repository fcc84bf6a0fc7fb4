// Safety field: the exact link ESF per capsule–obstacle pair (Eqs. 7–11), and the whole YuMi
// avoidance step (FK, frame velocities, 8 capsules x M obstacles, ESF_min, q̇0 of Eqs. 12–14).
//
//   rlfd_bench_safety --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// BM_whole_arm includes the arm's FK and frame velocities (evaluate(chain, q, qdot, ...));
// BM_whole_arm_data is the controller's use: kinematics computed once per cycle, evaluate(chain, data, ...).
#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/avoidance.hpp"
#include "rlfd/safety/esf.hpp"
#include "rlfd/safety/esf_batch.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <random>
#include <string>
#include <vector>

namespace {

using Model = rlfd::YumiLeftArm;
constexpr std::size_t kPairs = 1024;  // cycle through many pairs (no constant folding, honest branches)
constexpr std::size_t kScenes = 64;

template <typename Scalar>
using V3 = Eigen::Matrix<Scalar, 3, 1>;

/// Random capsule–obstacle pairs at link scale: 5–40 cm links, obstacles 2–40 cm from the axis,
/// link and obstacle speeds up to 1 m/s and 3 rad/s, alpha = 30 ms.
template <typename Scalar>
void random_pairs(std::vector<rlfd::MovingCapsule<Scalar>>& capsules, std::vector<rlfd::Obstacle<Scalar>>& obstacles,
                  bool moving) {
  std::mt19937_64 rng(1234);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto vec = [&](double scale) {
    return V3<Scalar>(Scalar(scale * u(rng)), Scalar(scale * u(rng)), Scalar(scale * u(rng)));
  };
  capsules.resize(kPairs);
  obstacles.resize(kPairs);
  for (std::size_t i = 0; i < kPairs; ++i) {
    auto& c = capsules[i];
    c.a = vec(0.5);
    c.b = c.a + vec(1.0).normalized() * Scalar(0.05 + 0.175 * (1.0 + u(rng)));
    c.radius = Scalar(0.04 + 0.02 * u(rng));
    c.velocity_a = moving ? vec(0.6) : V3<Scalar>::Zero();
    c.omega = moving ? vec(1.7) : V3<Scalar>::Zero();
    auto& o = obstacles[i];
    o.center = Scalar(0.5) * (c.a + c.b) + vec(0.25);
    o.radius = Scalar(0.05 + 0.04 * u(rng));
    o.velocity = moving ? vec(0.6) : V3<Scalar>::Zero();
  }
}

template <typename Scalar>
void BM_link_esf(benchmark::State& state) {
  std::vector<rlfd::MovingCapsule<Scalar>> capsules;
  std::vector<rlfd::Obstacle<Scalar>> obstacles;
  random_pairs(capsules, obstacles, state.range(0) != 0);
  const Scalar alpha = Scalar(0.03);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto e = rlfd::link_esf(capsules[i], obstacles[i], alpha);
    benchmark::DoNotOptimize(e);
    i = (i + 1) & (kPairs - 1);
  }
  state.SetLabel(state.range(0) != 0 ? "moving" : "static");
}

/// The same pairs with the capsule prepared once (what the whole-arm evaluation does: one
/// prepare_capsule() per capsule and cycle, then one link_esf() per obstacle).
template <typename Scalar>
void BM_link_esf_prepared(benchmark::State& state) {
  std::vector<rlfd::MovingCapsule<Scalar>> capsules;
  std::vector<rlfd::Obstacle<Scalar>> obstacles;
  random_pairs(capsules, obstacles, state.range(0) != 0);
  std::vector<rlfd::CapsuleAxis<Scalar>> prepared;
  for (const auto& c : capsules) prepared.push_back(rlfd::prepare_capsule(c));
  const Scalar alpha = Scalar(0.03);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto e = rlfd::link_esf(prepared[i], obstacles[i], alpha);
    benchmark::DoNotOptimize(e);
    i = (i + 1) & (kPairs - 1);
  }
  state.SetLabel(state.range(0) != 0 ? "moving" : "static");
}

/// Throughput of the pair kernels over a batch of kPairs independent prepared pairs (the same
/// pairs as BM_link_esf_prepared): one iteration evaluates all of them; the counter "per_pair" is
/// the CPU time per pair. Arg 0: the scalar kernel pair by pair; 1: link_esf_batch (SIMD lanes).
template <typename Scalar>
void BM_link_esf_throughput(benchmark::State& state) {
  std::vector<rlfd::MovingCapsule<Scalar>> capsules;
  std::vector<rlfd::Obstacle<Scalar>> obstacles;
  random_pairs(capsules, obstacles, true);
  std::vector<rlfd::CapsuleAxis<Scalar>> prepared;
  for (const auto& c : capsules) prepared.push_back(rlfd::prepare_capsule(c));
  std::vector<rlfd::LinkEsf<Scalar>> out(kPairs);
  const Scalar alpha = Scalar(0.03);
  const bool batched = state.range(0) != 0;
  // The two kernels agree to rounding (the batched one takes another route to the same minimum).
  double max_diff = 0;
  rlfd::link_esf_batch(prepared.data(), obstacles.data(), static_cast<int>(kPairs), alpha, out.data());
  for (std::size_t i = 0; i < kPairs; ++i)
    max_diff = std::max(
        max_diff, std::abs(static_cast<double>(out[i].esf - rlfd::link_esf(prepared[i], obstacles[i], alpha).esf)));
  // The fraction of lanes the fast path hands to the scalar kernel (counter "special").
  double special = 0;
  if constexpr (rlfd::detail::EsfSimd<Scalar>::kEnabled) {
    using L = rlfd::detail::EsfLanes<Scalar>;
    for (std::size_t base = 0; base + L::kN <= kPairs; base += L::kN) {
      const rlfd::CapsuleAxis<Scalar>* lk[L::kN];
      const rlfd::Obstacle<Scalar>* ob[L::kN];
      for (int l = 0; l < L::kN; ++l)
        lk[l] = &prepared[base + static_cast<std::size_t>(l)], ob[l] = &obstacles[base + static_cast<std::size_t>(l)];
      rlfd::detail::EsfBatchCapsules<Scalar> c;
      rlfd::detail::EsfBatchObstacles<Scalar> o;
      rlfd::detail::esf_batch_gather<Scalar>(lk, ob, c, o);
      rlfd::detail::EsfBatchResult<Scalar> r;
      rlfd::detail::link_esf_batch_lanes<Scalar>(c, o, alpha, r);
      for (int l = 0; l < L::kN; ++l) special += L::get(r.special, l) ? 1.0 : 0.0;
    }
  }
  for (auto _ : state) {
    if (batched) {
      rlfd::link_esf_batch(prepared.data(), obstacles.data(), static_cast<int>(kPairs), alpha, out.data());
    } else {
      for (std::size_t i = 0; i < kPairs; ++i) rlfd::detail::link_esf_into(prepared[i], obstacles[i], alpha, out[i]);
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_pair"] = benchmark::Counter(
      static_cast<double>(kPairs), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["max_diff"] = max_diff;
  state.counters["special"] = special / static_cast<double>(kPairs);
  state.SetLabel(batched ? "link_esf_batch, moving" : "scalar kernel, moving");
}

/// The pair kernel as the whole-arm evaluation runs it: the same kPairs pairs, already in SIMD
/// lanes (structure of arrays, one EsfBatchCapsules / EsfBatchObstacles per N pairs, what
/// WholeArmAvoidance gathers from its own arrays), through detail::link_esf_batch_lanes, the
/// results kept in lanes; the lanes the fast path does not certify are recomputed by the scalar
/// kernel after each batch, inside the timed loop. Counter "per_pair": CPU time per pair.
/// Arg 0: batches independent of each other; 1: each batch's first input depends on the previous
/// batch's result (an opaque zero times its gradient), so that batches cannot overlap: one batch's
/// latency. Reading them: 1 ≈ 0, independent batches gain nothing from overlapping in the
/// out-of-order window: a batch's cost is that of its instruction stream.
template <typename Scalar>
void BM_link_esf_lanes(benchmark::State& state) {
  using L = rlfd::detail::EsfLanes<Scalar>;
  constexpr std::size_t kLanes = static_cast<std::size_t>(L::kN);
  const int mode = static_cast<int>(state.range(0));
  std::vector<rlfd::MovingCapsule<Scalar>> capsules;
  std::vector<rlfd::Obstacle<Scalar>> obstacles;
  random_pairs(capsules, obstacles, true);
  std::vector<rlfd::CapsuleAxis<Scalar>> prepared;
  for (const auto& c : capsules) prepared.push_back(rlfd::prepare_capsule(c));
  constexpr std::size_t kBatches = kPairs / kLanes;
  std::vector<rlfd::detail::EsfBatchCapsules<Scalar>> caps(kBatches);
  std::vector<rlfd::detail::EsfBatchObstacles<Scalar>> obs(kBatches);
  std::vector<rlfd::detail::EsfBatchResult<Scalar>> out(kBatches);
  for (std::size_t b = 0; b < kBatches; ++b) {
    const rlfd::CapsuleAxis<Scalar>* lk[kLanes];
    const rlfd::Obstacle<Scalar>* ob[kLanes];
    for (std::size_t l = 0; l < kLanes; ++l) lk[l] = &prepared[b * kLanes + l], ob[l] = &obstacles[b * kLanes + l];
    rlfd::detail::esf_batch_gather<Scalar>(lk, ob, caps[b], obs[b]);
  }
  const Scalar alpha = Scalar(0.03);
  volatile Scalar opaque_zero = Scalar(0);  // read once: the compiler cannot fold the dependency away
  const typename L::V zero = L::splat(opaque_zero);
  rlfd::LinkEsf<Scalar> fallback;
  const auto uncertified_lanes = [&](std::size_t b) {  // the scalar kernel, as the whole arm does
    if (L::any(out[b].special))
      for (std::size_t l = 0; l < kLanes; ++l)
        if (L::get(out[b].special, static_cast<int>(l))) {
          rlfd::detail::link_esf_into(prepared[b * kLanes + l], obstacles[b * kLanes + l], alpha, fallback);
          benchmark::DoNotOptimize(fallback);
        }
  };
  for (auto _ : state) {
    if (mode == 1) {
      typename L::V carry = zero;
      for (std::size_t b = 0; b < kBatches; ++b) {
        rlfd::detail::EsfBatchCapsules<Scalar> c = caps[b];
        c.a.x = c.a.x + carry;
        rlfd::detail::link_esf_batch_lanes<Scalar>(c, obs[b], alpha, out[b]);
        uncertified_lanes(b);
        carry = L::sel(out[b].special, zero, out[b].gradient.x) * zero;  // (a special lane may hold NaN)
      }
    } else {
      for (std::size_t b = 0; b < kBatches; ++b) {
        rlfd::detail::link_esf_batch_lanes<Scalar>(caps[b], obs[b], alpha, out[b]);
        uncertified_lanes(b);
      }
    }
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_pair"] =
      benchmark::Counter(static_cast<double>(kBatches * kLanes),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(mode == 1 ? "lane kernel, pairs in lanes, moving, each batch after the previous one"
                           : "lane kernel, pairs in lanes, moving");
}

/// Roofline of the pair kernel: the throughput of its divide/square-root unit. Per pair the
/// batched kernel issues 2 divisions (the certified root, one 1/(rho^2 rho_near^2) for both
/// 1/rho^2) and 2 square roots (rho at the minimiser and at the nearest point). Arg 0: sqrt,
/// 1: division; the counter "per_element" is the CPU time per element over independent,
/// vectorised operations.
template <typename Scalar>
void BM_roofline_div_sqrt(benchmark::State& state) {
  constexpr std::size_t kN = 4096;
  std::vector<Scalar> x(kN), y(kN), z(kN);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.5, 2.0);
  for (std::size_t i = 0; i < kN; ++i) x[i] = Scalar(u(rng)), y[i] = Scalar(u(rng));
  const bool division = state.range(0) != 0;
  for (auto _ : state) {
    Scalar* __restrict zp = z.data();
    const Scalar* __restrict xp = x.data();
    const Scalar* __restrict yp = y.data();
    if (division) {
      for (std::size_t i = 0; i < kN; ++i) zp[i] = xp[i] / yp[i];
    } else {
      for (std::size_t i = 0; i < kN; ++i) zp[i] = std::sqrt(xp[i]);
    }
    benchmark::DoNotOptimize(z.data());
    benchmark::ClobberMemory();
  }
  state.counters["per_element"] = benchmark::Counter(
      static_cast<double>(kN), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.SetLabel(division ? "vdivp" : "vsqrtp");
}

/// YuMi scenes: joint positions inside the limits, joint rates up to 0.5 rad/s, obstacles (radius
/// 2–7 cm, speed up to 0.5 m/s) beside random links. "cluttered": their surfaces 0–30 cm from the
/// capsule, so that about a quarter of the pairs is within rho0 = 0.1 m; "sparse": 10–80 cm, a
/// shared cell where obstacles come close now and then (other links are often nearer than the
/// one an obstacle is placed by: a third of these scenes have no pair within rho0, and a quarter has
/// a contact); "clear": 20–80 cm, and no obstacle surface within 15 cm of any capsule (no pair
/// within rho0: the state of most control cycles, where only ESF_min is needed).
enum class SceneKind { kCluttered = 0, kSparse = 1, kClear = 2 };

const char* scene_name(SceneKind kind) {
  return kind == SceneKind::kCluttered ? "cluttered, " : kind == SceneKind::kSparse ? "sparse, " : "clear, ";
}

/// How the arm is evaluated: certified culling (the default parameters), every pair exact
/// (diagnostics), or culling with esf_min_horizon = rho0 (the reactive controller's setting: the
/// exact ESF_min only up to rho0).
enum class Mode { kCulling = 0, kEveryPairExact = 1, kHorizonRho0 = 2 };

const char* mode_name(Mode mode) {
  return mode == Mode::kCulling          ? "certified culling"
         : mode == Mode::kEveryPairExact ? "every pair exact"
                                         : "culling, ESF_min horizon rho0";
}

template <typename Scalar>
rlfd::AvoidanceParams<Scalar> mode_params(Mode mode) {
  rlfd::AvoidanceParams<Scalar> params;
  params.exact_all_pairs = mode == Mode::kEveryPairExact;
  if (mode == Mode::kHorizonRho0) params.esf_min_horizon = params.rho0;
  return params;
}

struct Scene {
  Eigen::Matrix<double, 7, 1> q, qdot;
  std::vector<rlfd::Obstacle<double>> obstacles;
};

/// Distance from p to the segment a–b.
double segment_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

std::vector<Scene> yumi_scenes(int num_obstacles, SceneKind kind) {
  using Chain = rlfd::SerialChain<Model, double>;
  const Chain chain;
  Chain::Data data;
  std::mt19937_64 rng(kind == SceneKind::kClear ? 7 : 99);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  // The gap between the surfaces, drawn for the capsule an obstacle is placed by.
  const auto gap = [&]() {
    return kind == SceneKind::kSparse  ? 0.1 + 0.7 * unit(rng)
           : kind == SceneKind::kClear ? 0.2 + 0.6 * unit(rng)
                                       : 0.3 * unit(rng);
  };
  std::vector<Scene> scenes(kScenes);
  for (auto& s : scenes) {
    for (int i = 0; i < 7; ++i) {
      const double lo = chain.position_lower()(i), hi = chain.position_upper()(i);
      s.q(i) = lo + (hi - lo) * (0.1 + 0.8 * unit(rng));
      s.qdot(i) = 0.5 * (2.0 * unit(rng) - 1.0);
    }
    chain.forward_kinematics(s.q, data);
    while (static_cast<int>(s.obstacles.size()) < num_obstacles) {
      const int c = static_cast<int>(unit(rng) * Chain::num_capsules) % Chain::num_capsules;
      Eigen::Vector3d a, b;
      chain.capsule_segment(data, c, a, b);
      const Eigen::Vector3d dir = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      rlfd::Obstacle<double> o;
      o.radius = 0.02 + 0.05 * unit(rng);
      o.center = a + unit(rng) * (b - a) + dir * (chain.capsule_radius(c) + o.radius + gap());
      o.velocity = Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * (0.5 / std::sqrt(3.0));
      bool keep = true;  // clear scenes: no obstacle surface within 15 cm of any capsule (rejection)
      for (int k = 0; kind == SceneKind::kClear && k < Chain::num_capsules; ++k) {
        chain.capsule_segment(data, k, a, b);
        keep = keep && segment_distance(a, b, o.center) - chain.capsule_radius(k) - o.radius >= 0.15;
      }
      if (keep) s.obstacles.push_back(o);
    }
  }
  return scenes;
}

template <typename Scalar>
void BM_whole_arm(benchmark::State& state) {
  using Chain = rlfd::SerialChain<Model, Scalar>;
  const int m = static_cast<int>(state.range(0));
  const auto mode = static_cast<Mode>(state.range(1));
  const auto kind = static_cast<SceneKind>(state.range(2));
  const Chain chain;
  const rlfd::AvoidanceParams<Scalar> params = mode_params<Scalar>(mode);
  rlfd::WholeArmAvoidance<Model, Scalar> avoidance(params, m);
  const auto scenes_d = yumi_scenes(m, kind);
  struct S {
    typename Chain::JointVector q, qdot;
    std::vector<rlfd::Obstacle<Scalar>> obstacles;
  };
  std::vector<S> scenes;
  double active = 0, evaluated = 0;
  for (const auto& sd : scenes_d) {
    S s{sd.q.cast<Scalar>(), sd.qdot.cast<Scalar>(), {}};
    for (const auto& o : sd.obstacles) {
      rlfd::Obstacle<Scalar> x;
      x.center = o.center.cast<Scalar>();
      x.radius = Scalar(o.radius);
      x.velocity = o.velocity.cast<Scalar>();
      s.obstacles.push_back(x);
    }
    avoidance.evaluate(chain, s.q, s.qdot, s.obstacles.data(), m);
    active += avoidance.result().active_pairs;
    evaluated += avoidance.result().evaluated_pairs;
    scenes.push_back(std::move(s));
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const S& s = scenes[i];
    const auto status = avoidance.evaluate(chain, s.q, s.qdot, s.obstacles.data(), m);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(avoidance.result());
    i = (i + 1) & (kScenes - 1);
  }
  state.counters["pairs"] = static_cast<double>(m * Chain::num_capsules);
  state.counters["active"] = active / static_cast<double>(kScenes);
  state.counters["exact"] = evaluated / static_cast<double>(kScenes);
  state.SetLabel(std::string(scene_name(kind)) + mode_name(mode));
}

/// The real use in a controller: the kinematics (FK and frame velocities) are computed once per
/// cycle by the controller, outside this measurement, and the avoidance runs on that Data.
/// Same scenes and arguments as BM_whole_arm.
template <typename Scalar>
void BM_whole_arm_data(benchmark::State& state) {
  using Chain = rlfd::SerialChain<Model, Scalar>;
  const int m = static_cast<int>(state.range(0));
  const auto mode = static_cast<Mode>(state.range(1));
  const auto kind = static_cast<SceneKind>(state.range(2));
  const Chain chain;
  const rlfd::AvoidanceParams<Scalar> params = mode_params<Scalar>(mode);
  rlfd::WholeArmAvoidance<Model, Scalar> avoidance(params, m);
  const auto scenes_d = yumi_scenes(m, kind);
  struct S {
    typename Chain::Data data;
    std::vector<rlfd::Obstacle<Scalar>> obstacles;
  };
  std::vector<S> scenes(kScenes);
  double active = 0, evaluated = 0, beyond_horizon = 0;
  for (std::size_t k = 0; k < kScenes; ++k) {
    const auto& sd = scenes_d[k];
    S& s = scenes[k];
    const typename Chain::JointVector q = sd.q.cast<Scalar>(), qdot = sd.qdot.cast<Scalar>();
    chain.forward_kinematics(q, s.data);
    chain.frame_velocities(qdot, s.data);
    for (const auto& o : sd.obstacles) {
      rlfd::Obstacle<Scalar> x;
      x.center = o.center.cast<Scalar>();
      x.radius = Scalar(o.radius);
      x.velocity = o.velocity.cast<Scalar>();
      s.obstacles.push_back(x);
    }
    avoidance.evaluate(chain, s.data, s.obstacles.data(), m);
    active += avoidance.result().active_pairs;
    evaluated += avoidance.result().evaluated_pairs;
    beyond_horizon += avoidance.result().esf_min_exact ? 0.0 : 1.0;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const S& s = scenes[i];
    const auto status = avoidance.evaluate(chain, s.data, s.obstacles.data(), m);
    benchmark::DoNotOptimize(status);
    benchmark::DoNotOptimize(avoidance.result());
    i = (i + 1) & (kScenes - 1);
  }
  state.counters["pairs"] = static_cast<double>(m * Chain::num_capsules);
  state.counters["active"] = active / static_cast<double>(kScenes);
  state.counters["exact"] = evaluated / static_cast<double>(kScenes);
  // The fraction of scenes whose ESF_min was beyond the horizon (reported as a lower bound).
  state.counters["beyond"] = beyond_horizon / static_cast<double>(kScenes);
  state.SetLabel(std::string("kinematics given, ") + scene_name(kind) + mode_name(mode));
}

}  // namespace

BENCHMARK_TEMPLATE(BM_link_esf, double)->Arg(1)->Arg(0);
BENCHMARK_TEMPLATE(BM_link_esf, float)->Arg(1);
BENCHMARK_TEMPLATE(BM_link_esf_prepared, double)->Arg(1)->Arg(0);
BENCHMARK_TEMPLATE(BM_link_esf_prepared, float)->Arg(1);
BENCHMARK_TEMPLATE(BM_link_esf_throughput, double)->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_link_esf_throughput, float)->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_link_esf_lanes, double)->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_link_esf_lanes, float)->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_roofline_div_sqrt, double)->Arg(0)->Arg(1);
BENCHMARK_TEMPLATE(BM_roofline_div_sqrt, float)->Arg(0)->Arg(1);
// Args: obstacles, mode (0 certified culling, 1 every pair exact, 2 culling with ESF_min horizon
// rho0), scene (0 cluttered, 1 sparse, 2 clear).
BENCHMARK_TEMPLATE(BM_whole_arm, double)
    ->Args({1, 0, 0})
    ->Args({8, 0, 0})
    ->Args({64, 0, 0})
    ->Args({8, 1, 0})
    ->Args({64, 1, 0})
    ->Args({1, 0, 1})
    ->Args({8, 0, 1})
    ->Args({64, 0, 1})
    ->Args({8, 1, 1})
    ->Args({8, 0, 2});
BENCHMARK_TEMPLATE(BM_whole_arm, float)->Args({8, 0, 0})->Args({8, 0, 1});
BENCHMARK_TEMPLATE(BM_whole_arm_data, double)
    ->Args({0, 0, 0})
    ->Args({1, 0, 0})
    ->Args({8, 0, 0})
    ->Args({64, 0, 0})
    ->Args({8, 1, 0})
    ->Args({1, 0, 1})
    ->Args({8, 0, 1})
    ->Args({64, 0, 1})
    ->Args({1, 0, 2})
    ->Args({8, 0, 2})
    ->Args({64, 0, 2})
    ->Args({8, 2, 0})
    ->Args({8, 2, 1})
    ->Args({8, 2, 2})
    ->Args({64, 2, 1})
    ->Args({64, 2, 2});
BENCHMARK_TEMPLATE(BM_whole_arm_data, float)
    ->Args({8, 0, 0})
    ->Args({8, 0, 1})
    ->Args({8, 0, 2})
    ->Args({8, 2, 1})
    ->Args({8, 2, 2});
