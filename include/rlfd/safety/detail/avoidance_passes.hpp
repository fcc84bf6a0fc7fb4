#pragma once
/// \file
/// Internals of safety/avoidance.hpp: the workspace of WholeArmAvoidance (structures of arrays, the
/// same layout in every build) and the passes of one evaluation in the lanes of
/// core/detail/simd.hpp (native width for float and double, one lane for other scalars and with
/// RLFD_DISABLE_SIMD). Not public API.
///
/// Passes: (1) every capsule in the base frame with its rigid-body motion (Eq. (5)); (2) a certified
/// single-precision lower bound of every pair's ESF, d_seg − (reach_c + reach_o), and the pairs
/// whose bound does not exceed ρ0 listed; (3) the exact link ESF of the listed pairs (Eqs. (8)–(11),
/// the batched kernel of safety/esf_batch.hpp; the scalar kernel for the lanes it does not certify
/// and for scalars without a batched kernel), their Δp_S (Eq. (12)) summed per DH frame as a force
/// and a moment, and the running ESF_min; (4) only when no pair is within ρ0, a branch and bound for
/// the exact ESF_min among the skipped pairs. Pass (5), q̇0, is WholeArmAvoidance::finish().

#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/detail/simd.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/safety/esf.hpp"
#include "rlfd/safety/esf_batch.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

namespace rlfd {
namespace detail {

/// 2^-16: the relative and absolute slack of the single-precision culling bound (it covers the
/// float rounding of positions, axes, reaches and the comparison itself with a wide margin).
constexpr float kCullSlack = 1.0f / 65536.0f;

/// The x, y and z of a sequence of 3-vectors, each in its own array.
template <typename Array>
struct Xyz {
  Array x{}, y{}, z{};
  template <typename Vector3>
  void set(std::size_t i, const Vector3& v) noexcept {
    x[i] = v.x(), y[i] = v.y(), z[i] = v.z();
  }
  template <typename Scalar>
  Eigen::Matrix<Scalar, 3, 1> at(std::size_t i) const noexcept {
    return Eigen::Matrix<Scalar, 3, 1>(x[i], y[i], z[i]);
  }
  void assign(std::size_t n) { x.assign(n, {}), y.assign(n, {}), z.assign(n, {}); }
};

/// The settings the passes read (from AvoidanceParams, fixed at setup).
template <typename Scalar>
struct ArmPassSettings {
  Scalar alpha, rho0, eta;
  bool exact_all_pairs;
  bool finite_horizon;  ///< esf_min_horizon < +inf
  Scalar horizon;       ///< max(esf_min_horizon, rho0)
};

/// The workspace of WholeArmAvoidance<Model, Scalar>: what the passes read and write, as plain
/// arrays (per capsule padded to whole vectors of the widest build, per obstacle and per pair
/// sized at setup), so that its layout is the same whatever the instruction set.
template <typename Scalar, int NumCapsules, int DoF>
struct WholeArmWorkspace {
  static constexpr std::size_t kCapsPadded =
      (static_cast<std::size_t>(NumCapsules) + simd::kMaxFloatLanes - 1) / simd::kMaxFloatLanes * simd::kMaxFloatLanes;
  template <typename T>
  using PerCapsule = std::array<T, kCapsPadded>;

  /// Constants of the model, in the link's own frame: a rigid link's axis has a fixed length and
  /// direction there (a degenerate axis gives a sphere: u = 0, length 0).
  struct CapsuleModel {
    PerCapsule<int> frame{};
    PerCapsule<Scalar> radius{}, length{};
    Xyz<PerCapsule<Scalar>> p0, axis;  ///< end a and the unit axis direction u_local
    PerCapsule<float> radius_f{}, length_f{};
  };
  /// Per cycle, in the base frame: a, u, omega x u, omega and v_a of every capsule (b = a + L u).
  struct CapsuleMotion {
    Xyz<PerCapsule<Scalar>> a, u, omega_cross_u, omega, velocity_a;
  };
  /// The single-precision culling bound: capsules (a, u, reach_c rounded up), obstacles (centre,
  /// radius, reach_o rounded up) and per pair (d2, reach; rows of kCapsPadded per obstacle).
  struct CullCapsules {
    Xyz<PerCapsule<float>> a, u;
    PerCapsule<float> reach{};
  };
  struct CullObstacles {
    Xyz<std::vector<float>> center;
    std::vector<float> radius, reach;
  };
  struct CullPairs {
    std::vector<float> d2, reach;
  };
  /// The exact results of the evaluated pairs, batch by batch: batch b (of `lanes` lanes, the
  /// width of the passes that ran) holds field f of lane l at blocks[(b kFields + f) lanes + l]; a
  /// pair's slot is b lanes + l.
  struct PairResults {
    static constexpr int kFields = 12;  // esf, s, distance, point, point_velocity, gradient
    enum Field { kEsf = 0, kS = 1, kDistance = 2, kPoint = 3, kPointVelocity = 6, kGradient = 9 };
    std::vector<Scalar> blocks;
    std::vector<unsigned char> status;  ///< EsfStatus, by slot
    std::vector<unsigned> special;      ///< per batch: its lanes for the scalar kernel
    std::vector<unsigned> penetration;  ///< per batch: its lanes with status kPenetration
    int lanes = 1;
    int batches = 0;  ///< batches used by this evaluation
    Scalar& at(int slot, int field) noexcept {
      const int b = slot / lanes, l = slot % lanes;
      return blocks[static_cast<std::size_t>((b * kFields + field) * lanes + l)];
    }
    const Scalar& at(int slot, int field) const noexcept {
      const int b = slot / lanes, l = slot % lanes;
      return blocks[static_cast<std::size_t>((b * kFields + field) * lanes + l)];
    }
  };

  CapsuleModel model;
  CapsuleMotion motion;
  CullCapsules cull_capsules;
  CullObstacles cull_obstacles;
  CullPairs cull_pairs;
  PairResults results;
  std::vector<unsigned char> pair_evaluated;  ///< per pair index (obstacle-major)
  std::vector<int> eval_list;                 ///< pair indices of the evaluated pairs, in order
  std::vector<int> pair_position;             ///< per pair index: its slot in results
  /// Per DH frame k (0..dof): Σ Δp_S (force, [0..2]) and Σ S × Δp_S (moment, [3..5]) of the points S
  /// on the capsules of frame k, Eq. (12); [6..7] pad a row to 8 scalars.
  std::array<std::array<Scalar, 8>, static_cast<std::size_t>(DoF) + 1> frame_sums{};

  /// Room for `capacity` obstacles.
  void allocate(int capacity) {
    const auto n = static_cast<std::size_t>(capacity);
    const std::size_t pairs = n * static_cast<std::size_t>(NumCapsules);
    const std::size_t room = pairs + 2 * static_cast<std::size_t>(simd::kMaxFloatLanes);  // whole-vector stores
    const std::size_t n_padded = (n + simd::kMaxFloatLanes - 1) / simd::kMaxFloatLanes * simd::kMaxFloatLanes;
    cull_obstacles.center.assign(n_padded);
    cull_obstacles.radius.assign(n_padded, 0.0f);
    cull_obstacles.reach.assign(n_padded, 0.0f);
    cull_pairs.d2.assign(n * kCapsPadded, 0.0f);
    cull_pairs.reach.assign(n * kCapsPadded, 0.0f);
    // Batches of any width up to the widest build's: every pair once, and each of the (at most three)
    // calls of the pair pass pads one batch.
    const std::size_t slots = pairs + 3 * static_cast<std::size_t>(simd::kMaxFloatLanes);
    results.blocks.assign(slots * static_cast<std::size_t>(PairResults::kFields), Scalar(0));
    results.status.assign(slots, 0);
    results.special.assign(slots, 0u);
    results.penetration.assign(slots, 0u);
    pair_evaluated.assign(pairs, 0);
    eval_list.assign(room, 0);
    pair_position.assign(pairs, 0);
  }

  /// The exact ESF of the evaluated pair in `slot` as a LinkEsf.
  LinkEsf<Scalar> pair_result(int slot) const noexcept {
    using F = typename PairResults::Field;
    const auto v3 = [&](int f) {
      return Eigen::Matrix<Scalar, 3, 1>(results.at(slot, f), results.at(slot, f + 1), results.at(slot, f + 2));
    };
    LinkEsf<Scalar> out;
    out.esf = results.at(slot, F::kEsf);
    out.s = results.at(slot, F::kS);
    out.point = v3(F::kPoint);
    out.point_velocity = v3(F::kPointVelocity);
    out.gradient = v3(F::kGradient);
    out.distance = results.at(slot, F::kDistance);
    out.status = static_cast<EsfStatus>(results.status[static_cast<std::size_t>(slot)]);
    return out;
  }
  /// Capsule c prepared as a CapsuleAxis (what the scalar kernel takes).
  CapsuleAxis<Scalar> axis(int c) const noexcept {
    const auto i = static_cast<std::size_t>(c);
    CapsuleAxis<Scalar> out;
    out.a = motion.a.template at<Scalar>(i);
    out.u = motion.u.template at<Scalar>(i);
    out.c = motion.omega_cross_u.template at<Scalar>(i);
    out.velocity_a = motion.velocity_a.template at<Scalar>(i);
    out.length = model.length[i];
    out.radius = model.radius[i];
    out.valid = true;  // (a capsule with a non-finite frame fails the whole evaluation first)
    return out;
  }
  /// Index of the pair (capsule, obstacle) in the bound arrays (rows padded to whole vectors).
  static std::size_t bound_index(int capsule, int obstacle) noexcept {
    return static_cast<std::size_t>(obstacle) * kCapsPadded + static_cast<std::size_t>(capsule);
  }
};

/// What the passes found: the caller (WholeArmAvoidance::finish) forms q̇0 and the result.
template <typename Scalar>
struct ArmPassOutcome {
  bool invalid = false;         ///< a non-finite input or an invalid pair
  int active = 0;               ///< pairs with ESF <= ρ0
  int evaluated = 0;            ///< pairs evaluated exactly (the list's length)
  int closest_slot = -1;        ///< list position of ESF_min (-1: none)
  int closest_pair = -1;        ///< its pair index
  bool beyond_horizon = false;  ///< ESF_min not sought: `lower` is its certified lower bound
  Scalar lower = Scalar(0);
};

inline namespace RLFD_SIMD_ISA {

/// The passes (1)–(4) of one evaluation on the workspace W, in the lanes of simd::Lanes<Scalar>;
/// the culling bound in single-precision lanes (simd::Lanes<float>).
template <typename Model, typename Scalar>
struct WholeArmPasses {
  using Chain = SerialChain<Model, Scalar>;
  using Data = typename Chain::Data;
  static constexpr int kCapsules = Chain::num_capsules;
  using Workspace = WholeArmWorkspace<Scalar, kCapsules, Chain::dof>;
  using Settings = ArmPassSettings<Scalar>;
  using L = simd::Lanes<Scalar>;
  using V = typename L::V;
  using M = typename L::M;
  static constexpr int kLanes = L::kN;
  using LN = simd::Lanes<float, kLanes>;  // the float image of a Scalar vector
  using FN = typename LN::V;
  using LF = simd::Lanes<float>;  // the culling passes' lanes
  using VF = typename LF::V;
  using MF = typename LF::M;
  static constexpr int kFloatLanes = LF::kN;
  static constexpr bool kBatchKernel = EsfSimd<Scalar>::kEnabled;

  /// The running ESF_min: the smallest ESF, ties to the smallest pair index (so that the answer does
  /// not depend on which pairs the culling skipped).
  struct Closest {
    Scalar esf = Eigen::NumTraits<Scalar>::highest();
    int pair = -1;
    int slot = -1;
    void offer(const Scalar& e, int p, int s) noexcept {
      if (pair < 0 || e < esf || (e == esf && p < pair)) esf = e, pair = p, slot = s;
    }
  };

  /// The passes (1)–(4): a noexcept, allocation-free evaluation of `num_obstacles` obstacles
  /// (0 <= num_obstacles <= the workspace's capacity). Not inlined: every evaluation of a program
  /// runs the same machine code, so that equal inputs give equal bits (an inlined copy may contract
  /// other products into FMAs).
  RLFD_SIMD_NOINLINE static ArmPassOutcome<Scalar> run(const Settings& set, Workspace& w, const Data& data,
                                                       const Obstacle<Scalar>* obstacles, int num_obstacles) noexcept {
    ArmPassOutcome<Scalar> out;
    w.results.lanes = kLanes;
    w.results.batches = 0;
    if (!prepare_capsules(set, w, data) || !prepare_obstacles(set, w, obstacles, num_obstacles)) {
      out.invalid = true;
      return out;
    }
    // (2) the bound and the list, (3) the listed pairs.
    int evaluated = bound_and_select(set, w, num_obstacles);
    Closest closest;
    if (evaluated > 0) evaluate_pairs(set, w, obstacles, 0, evaluated, closest, out);
    // (4) Only when nothing is within ρ0: the exact ESF_min among the skipped pairs (a skipped pair
    // can only beat the running minimum when its lower bound does) — unless every skipped pair's
    // lower bound is beyond the horizon, where an exact ESF_min is not asked for.
    if (num_obstacles > 0 && !(closest.pair >= 0 && closest.esf <= set.rho0)) {
      Scalar lower = Scalar(0);
      if (set.finite_horizon) lower = smallest_lower_bound(w, num_obstacles, evaluated > 0);
      // (a pair evaluated at or below every skipped pair's lower bound is the exact ESF_min: the
      // branch and bound then lists nothing)
      out.beyond_horizon = lower > set.horizon && !(closest.pair >= 0 && closest.esf <= lower);
      out.lower = lower;
      bool min_certified = out.beyond_horizon;
      if (!out.beyond_horizon && evaluated == 0) {
        // A clear scene (every lower bound > ρ0, so q̇0 = 0): one batch pass below U, the smallest
        // certified upper bound of a pair's ESF. The minimum m found is <= U (the pair that gives U
        // is listed), and then exact: every other pair's ESF is >= its lower bound >= U. (Checked
        // all the same: should rounding ever break it, the general branch and bound runs after it.)
        const Scalar upper = smallest_upper_bound(w, num_obstacles);
        evaluated = select_below(w, num_obstacles, upper, 0);
        evaluate_pairs(set, w, obstacles, 0, evaluated, closest, out);
        min_certified = closest.pair >= 0 && closest.esf <= upper;
      }
      if (!min_certified) {
        // The branch and bound below the running minimum (or, with nothing evaluated, below U).
        const int begin = evaluated;
        const Scalar best = closest.pair >= 0 ? closest.esf : smallest_upper_bound(w, num_obstacles);
        evaluated = select_below(w, num_obstacles, best, evaluated);
        evaluate_pairs(set, w, obstacles, begin, evaluated, closest, out);
      }
    }
    out.evaluated = evaluated;
    if (!out.beyond_horizon) out.closest_slot = closest.slot, out.closest_pair = closest.pair;
    return out;
  }

  /// True when no lane of v is NaN or infinite (the exponent bits).
  static RLFD_SIMD_INLINE bool all_finite(const V& v) noexcept { return !L::any(~L::finite(v)); }

  /// Pass (1), N capsules at a time, in registers: from the frames (gathered), a = o_k + R_k p0,
  /// u = R_k u_local (the link frame's constant axis), c = omega x u and v_a = v_k + w_k x (a − o_k)
  /// (Eq. (5)); the velocity reach of the culling bound; the single-precision image of the axis.
  /// False when a frame is not finite. (Not inlined, as the next pass: a function of its own keeps
  /// its live vectors within the registers.)
  RLFD_SIMD_NOINLINE static bool prepare_capsules(const Settings& set, Workspace& w, const Data& data) noexcept {
    const V one = L::splat(Scalar(1));
    const FN slack = LN::splat(kCullSlack), one_slack = LN::splat(1.0f + kCullSlack);
    const FN alpha = LN::splat(static_cast<float>(set.alpha));
    const auto& model = w.model;
    auto& motion = w.motion;
    auto& cull = w.cull_capsules;
    const auto store = [](auto& array, int base, const V& v)
                           RLFD_SIMD_LAMBDA_INLINE { L::store(array.data() + base, v); };
    const auto store3 = [&](auto& xyz, int base, const V& x, const V& y, const V& z) RLFD_SIMD_LAMBDA_INLINE {
      store(xyz.x, base, x), store(xyz.y, base, y), store(xyz.z, base, z);
    };
    const auto store_float = [](auto& array, int base, const V& v)
                                 RLFD_SIMD_LAMBDA_INLINE { LN::store(array.data() + base, L::to_float(v)); };
    const auto load = [](const auto& array, int base) RLFD_SIMD_LAMBDA_INLINE { return L::load(array.data() + base); };
    constexpr int kBlocks = (kCapsules + kLanes - 1) / kLanes;
    V check = L::splat(Scalar(0));
    FN speed2f[kBlocks], scalef[kBlocks];
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC unroll 4  // (Clang's loop pragmas warn when they cannot unroll: left to Clang)
#endif
    for (int base = 0; base < kCapsules; base += kLanes) {
      // Frame of each lane (padding lanes repeat the last capsule's frame), from the model: a
      // constant once the loop is unrolled, so that every load below has a constant offset. Each
      // input is loaded where it is first used and every result stored as soon as it is final,
      // which keeps the live vectors within the registers.
      const auto frame = [&](int l) {
        const int c = base + l < kCapsules ? base + l : kCapsules - 1;
        return static_cast<std::size_t>(Model::capsules[static_cast<std::size_t>(c)].frame);
      };
      const auto vec = [&](const auto& array, V& x, V& y, V& z) RLFD_SIMD_LAMBDA_INLINE {
        x = L::gather([&](int l) { return array[frame(l)](0); });
        y = L::gather([&](int l) { return array[frame(l)](1); });
        z = L::gather([&](int l) { return array[frame(l)](2); });
      };
      const auto rot = [&](int i, int j) { return L::gather([&](int l) { return data.R[frame(l)](i, j); }); };
      const V r00 = rot(0, 0), r01 = rot(0, 1), r02 = rot(0, 2), r10 = rot(1, 0), r11 = rot(1, 1), r12 = rot(1, 2);
      const V r20 = rot(2, 0), r21 = rot(2, 1), r22 = rot(2, 2);
      const V p0x = load(model.p0.x, base), p0y = load(model.p0.y, base), p0z = load(model.p0.z, base);
      const V ulx = load(model.axis.x, base), uly = load(model.axis.y, base), ulz = load(model.axis.z, base);
      const V rx = r00 * p0x + r01 * p0y + r02 * p0z;  // a - o_k = R_k p0
      const V ry = r10 * p0x + r11 * p0y + r12 * p0z;
      const V rz = r20 * p0x + r21 * p0y + r22 * p0z;
      const V ux = r00 * ulx + r01 * uly + r02 * ulz;  // u = R_k u_local (0 for a degenerate axis)
      const V uy = r10 * ulx + r11 * uly + r12 * ulz;
      const V uz = r20 * ulx + r21 * uly + r22 * ulz;
      store3(motion.u, base, ux, uy, uz);
      // The single-precision image for the bound: a, u, and reach_c = radius + alpha max|v_P|
      // (a float square root: the bound needs no more), rounded up with a slack that also covers
      // the float rounding of a, u and of the pair's distance, kCullSlack (1 + |a|_1 + L).
      store_float(cull.u.x, base, ux), store_float(cull.u.y, base, uy), store_float(cull.u.z, base, uz);
      V px, py, pz;
      vec(data.p, px, py, pz);
      const V a0 = px + rx, a1 = py + ry, a2 = pz + rz;
      store3(motion.a, base, a0, a1, a2);
      store_float(cull.a.x, base, a0), store_float(cull.a.y, base, a1), store_float(cull.a.z, base, a2);
      const V abs_a = L::abs(a0) + L::abs(a1) + L::abs(a2), sum_a = (a0 + a1) + a2;
      V ox, oy, oz;
      vec(data.w, ox, oy, oz);
      store3(motion.omega, base, ox, oy, oz);
      const V cx = oy * uz - oz * uy, cy = oz * ux - ox * uz, cz = ox * uy - oy * ux;  // omega x u
      store3(motion.omega_cross_u, base, cx, cy, cz);
      V lx, ly, lz;
      vec(data.v, lx, ly, lz);
      const V v0 = lx + (oy * rz - oz * ry), v1 = ly + (oz * rx - ox * rz), v2 = lz + (ox * ry - oy * rx);
      store3(motion.velocity_a, base, v0, v1, v2);
      // The velocity reach: |v_P| <= max(|v_a|, |v_b|) on the axis (v_P is affine in s, its norm
      // convex), v_b = v_a + L (omega x u).
      const V length = load(model.length, base);
      const V bx = v0 + length * cx, by = v1 + length * cy, bz = v2 + length * cz;
      const V va2 = v0 * v0 + v1 * v1 + v2 * v2;
      const V vb2 = bx * bx + by * by + bz * bz;
      const V speed2 = L::max(va2, vb2);
      const V scale = one + abs_a + length;
      speed2f[base / kLanes] = L::to_float(speed2);
      scalef[base / kLanes] = L::to_float(scale);
      // NaN or inf anywhere in the frames reaches a or the speeds (v_a, omega, u through v_b).
      check = check + (speed2 + sum_a);
    }
    // reach_c after the loop: the square root's latency then ends no block's dependency chain.
    for (int base = 0; base < kCapsules; base += kLanes) {
      const FN reach = LN::load(model.radius_f.data() + base) + alpha * LN::sqrt(speed2f[base / kLanes]);
      LN::store(cull.reach.data() + base, reach * one_slack + slack * scalef[base / kLanes]);
    }
    return all_finite(check);
  }

  /// The obstacles' single-precision image for the bound of pass (2): centre, radius, and reach_o =
  /// radius + alpha |v_O| rounded up (the float roundings of the radius, |v_O|^2, the square root
  /// and the products, a few 2^-24 relative, are covered by the factor 1 + kCullSlack), plus
  /// kCullSlack |o|_1 for the float rounding of the centre; N obstacles at a time (the last batch
  /// repeats the last obstacle, whose lanes land in the padding of the float arrays). False for a
  /// non-finite obstacle or a negative radius.
  RLFD_SIMD_NOINLINE static bool prepare_obstacles(const Settings& set, Workspace& w, const Obstacle<Scalar>* obstacles,
                                                   int num_obstacles) noexcept {
    V check = L::splat(Scalar(0));
    const V zero = L::splat(Scalar(0)), nan = L::splat(Eigen::NumTraits<Scalar>::quiet_NaN());
    const FN alpha = LN::splat(static_cast<float>(set.alpha));
    const FN one_slack = LN::splat(1.0f + kCullSlack), slack = LN::splat(kCullSlack);
    auto& cull = w.cull_obstacles;
    for (int j = 0; j < num_obstacles; j += kLanes) {
      const Obstacle<Scalar>* ob[kLanes];
      for (int l = 0; l < kLanes; ++l) ob[l] = obstacles + (j + l < num_obstacles ? j + l : num_obstacles - 1);
      const EsfBatchObstacles<Scalar> o = esf_batch_gather_obstacles<Scalar>(ob);
      const V v2 = o.velocity.x * o.velocity.x + o.velocity.y * o.velocity.y + o.velocity.z * o.velocity.z;
      check = check + L::sel(L::ge(o.radius, zero), (v2 + ((o.center.x + o.center.y) + o.center.z)) + o.radius, nan);
      const FN fx = L::to_float(o.center.x), fy = L::to_float(o.center.y), fz = L::to_float(o.center.z);
      const FN radius = L::to_float(o.radius);
      const FN reach = radius + alpha * LN::sqrt(L::to_float(v2));
      const FN scale = LN::abs(fx) + LN::abs(fy) + LN::abs(fz);
      LN::store(cull.center.x.data() + j, fx);
      LN::store(cull.center.y.data() + j, fy);
      LN::store(cull.center.z.data() + j, fz);
      LN::store(cull.radius.data() + j, radius);
      LN::store(cull.reach.data() + j, reach * one_slack + slack * scale);
    }
    return all_finite(check);
  }

  /// Pass (2) in single-precision lanes (all capsules of one obstacle at a time): for each pair the
  /// squared distance d2 of the obstacle centre to the axis segment and reach = reach_c + reach_o
  /// (each rounded up), so that the ESF of the pair is certainly >= sqrt(d2) − reach (ESF >= d_seg −
  /// radii − alpha max|v_O − v_P|); the pairs with d2 <= (ρ0 + reach)^2 (all with exact_all_pairs)
  /// are listed in eval_list (obstacle-major, increasing pair index), compacted branch-free.
  /// Returns the count.
  static int bound_and_select(const Settings& set, Workspace& w, int num_obstacles) noexcept {
    const VF zero = LF::splat(0.0f);
    const VF rho0 = LF::splat(static_cast<float>(set.rho0) * (1.0f + kCullSlack));
    const unsigned all = set.exact_all_pairs ? ~0u : 0u;
    // Local pointers: the byte stores below would otherwise make the compiler reload every member.
    unsigned char* const flags = w.pair_evaluated.data();
    int* const list = w.eval_list.data();
    float* const d2_out = w.cull_pairs.d2.data();
    float* const reach_out = w.cull_pairs.reach.data();
    const auto& caps = w.cull_capsules;
    const auto& obs = w.cull_obstacles;
    int listed = 0;
    for (int j = 0; j < num_obstacles; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const VF ox = LF::splat(obs.center.x[jj]), oy = LF::splat(obs.center.y[jj]), oz = LF::splat(obs.center.z[jj]);
      const VF reach_o = LF::splat(obs.reach[jj]);
      for (int base = 0; base < kCapsules; base += kFloatLanes) {
        const auto b = static_cast<std::size_t>(base);
        const VF rx = ox - LF::load(&caps.a.x[b]), ry = oy - LF::load(&caps.a.y[b]), rz = oz - LF::load(&caps.a.z[b]);
        const VF ux = LF::load(&caps.u.x[b]), uy = LF::load(&caps.u.y[b]), uz = LF::load(&caps.u.z[b]);
        const VF length = LF::load(&w.model.length_f[b]);
        const VF sigma = rx * ux + ry * uy + rz * uz;
        const VF t = LF::min(LF::max(sigma, zero), length);
        const VF px = rx - t * ux, py = ry - t * uy, pz = rz - t * uz;
        const VF d2 = px * px + py * py + pz * pz;
        const VF reach = LF::load(&caps.reach[b]) + reach_o;
        LF::store(d2_out + Workspace::bound_index(base, j), d2);
        LF::store(reach_out + Workspace::bound_index(base, j), reach);
        const VF limit = rho0 + reach;
        const MF beyond = LF::gt(d2, limit * limit);
        const int lanes = kCapsules - base < kFloatLanes ? kCapsules - base : kFloatLanes;
        const unsigned needed = (~LF::bits(beyond) | all) & ((1u << lanes) - 1u);
        const int idx0 = j * kCapsules + base;
        const std::uint64_t bytes = simd::kByteForm.bytes[needed & 0xFFu];  // these lanes' flags
        std::memcpy(flags + idx0, &bytes, static_cast<std::size_t>(lanes));
        listed = simd::append_set_lanes(list, listed, idx0, needed);
      }
    }
    return listed;
  }

  /// The smallest of bound(d, reach, radii) over the pairs (or, with kSkipEvaluated, over the pairs
  /// not evaluated) in single-precision lanes, d = sqrt(d2) and reach from pass (2), radii = both
  /// radii; NumTraits<float>::highest() when there is none. Padding lanes never count.
  template <bool kSkipEvaluated, typename Bound>
  static RLFD_SIMD_INLINE Scalar smallest_over_pairs(const Workspace& w, int num_obstacles,
                                                     const Bound& bound) noexcept {
    const VF highest = LF::splat(Eigen::NumTraits<float>::highest());
    const VF lane = LF::gather([](int l) { return static_cast<float>(l); });
    VF best = highest;
    for (int j = 0; j < num_obstacles; ++j) {
      const VF radius_o = LF::splat(w.cull_obstacles.radius[static_cast<std::size_t>(j)]);
      for (int base = 0; base < kCapsules; base += kFloatLanes) {
        const std::size_t bi = Workspace::bound_index(base, j);
        const VF d = LF::sqrt(LF::load(&w.cull_pairs.d2[bi]));
        const VF reach = LF::load(&w.cull_pairs.reach[bi]);
        const VF radii = LF::load(&w.model.radius_f[static_cast<std::size_t>(base)]) + radius_o;
        MF counts = LF::lt(lane, LF::splat(static_cast<float>(kCapsules - base)));
        if constexpr (kSkipEvaluated) {
          std::uint64_t flag_bytes = 0;
          const int lanes = kCapsules - base < kFloatLanes ? kCapsules - base : kFloatLanes;
          std::memcpy(&flag_bytes, w.pair_evaluated.data() + j * kCapsules + base, static_cast<std::size_t>(lanes));
          const unsigned flagged = simd::bits_of_bytes(flag_bytes);
          counts = counts & LF::gather_mask([&](int l) { return ((flagged >> l) & 1u) == 0u; });
        }
        best = LF::min(best, LF::sel(counts, bound(d, reach, radii), highest));
      }
    }
    float m = LF::get(best, 0);
    for (int l = 1; l < kFloatLanes; ++l) m = LF::get(best, l) < m ? LF::get(best, l) : m;
    return static_cast<Scalar>(m);
  }

  /// Pass (4) when nothing is within ρ0 and nothing was evaluated: the smallest certified upper
  /// bound of a pair's ESF,
  /// ESF <= ESF(s_near) <= d_seg − radii + alpha max|v_O − v_P| <= sqrt(d2) + reach − 2 radii (1 − 2^-16)
  /// (reach = radii + alpha (max|v_P| + |v_O|) inflated by kCullSlack, which also covers
  /// d_seg − sqrt(d2)), rounded up by kCullSlack times the magnitudes involved.
  static Scalar smallest_upper_bound(const Workspace& w, int num_obstacles) noexcept {
    const VF two_down = LF::splat(2.0f * (1.0f - kCullSlack)), two = LF::splat(2.0f), slack = LF::splat(kCullSlack);
    return smallest_over_pairs<false>(w, num_obstacles,
                                      [&](const VF& d, const VF& reach, const VF& radii) RLFD_SIMD_LAMBDA_INLINE {
                                        return (d + reach - two_down * radii) + slack * (d + reach + two * radii);
                                      });
  }

  /// Before pass (4), with a finite esf_min_horizon: the smallest certified lower bound
  /// sqrt(d2) − reach of a pair's ESF (rounded down by kCullSlack times the magnitudes) over every
  /// pair, or with `skip_evaluated` over the pairs not evaluated.
  static Scalar smallest_lower_bound(const Workspace& w, int num_obstacles, bool skip_evaluated) noexcept {
    const VF slack = LF::splat(kCullSlack);
    const auto lower = [&](const VF& d, const VF& reach, const VF&)
                           RLFD_SIMD_LAMBDA_INLINE { return (d - reach) - slack * (d + reach); };
    return skip_evaluated ? smallest_over_pairs<true>(w, num_obstacles, lower)
                          : smallest_over_pairs<false>(w, num_obstacles, lower);
  }

  /// Pass (4): appends to eval_list (from `listed` on) every pair not yet evaluated whose lower
  /// bound sqrt(d2) − reach is below `best` (rounded up); returns the new count.
  static int select_below(Workspace& w, int num_obstacles, const Scalar& best, int listed) noexcept {
    float best_up = static_cast<float>(best);
    best_up += (best_up < 0.0f ? -best_up : best_up) * kCullSlack + 1e-30f;
    const VF vbest = LF::splat(best_up), zero = LF::splat(0.0f);
    unsigned char* const flags = w.pair_evaluated.data();
    int* const list = w.eval_list.data();
    const bool fresh = listed == 0;
    for (int j = 0; j < num_obstacles; ++j) {
      for (int base = 0; base < kCapsules; base += kFloatLanes) {
        const std::size_t bi = Workspace::bound_index(base, j);
        const VF d2 = LF::load(&w.cull_pairs.d2[bi]);
        const VF reach = vbest + LF::load(&w.cull_pairs.reach[bi]);
        const MF below = LF::gt(reach, zero) & LF::lt(d2, reach * reach);
        const unsigned bits = LF::bits(below);
        const int lanes = kCapsules - base < kFloatLanes ? kCapsules - base : kFloatLanes;
        const int idx0 = j * kCapsules + base;
        // The lanes not yet flagged, flagged and listed branch-free as in bound_and_select (a
        // branch on "any lane below" mispredicts: which rows have one is random). With nothing
        // listed before (the clear-scene pass) no lane is flagged.
        std::uint64_t flag_bytes = 0;
        std::memcpy(&flag_bytes, flags + idx0, static_cast<std::size_t>(lanes));
        const unsigned take = bits & ~(fresh ? 0u : simd::bits_of_bytes(flag_bytes)) & ((1u << lanes) - 1u);
        flag_bytes |= simd::kByteForm.bytes[take];
        std::memcpy(flags + idx0, &flag_bytes, static_cast<std::size_t>(lanes));
        listed = simd::append_set_lanes(list, listed, idx0, take);
      }
    }
    return listed;
  }

  /// Pass (3): the exact link ESF of the listed pairs eval_list[begin, end), N pairs per batch (the
  /// last batch padded by repeating its last pair), the results stored by list position; Δp_S of
  /// each pair within ρ0 summed per DH frame (Eq. (12)), in list order; ESF_min offered to
  /// `closest`. Lanes the batched kernel does not certify (every lane, for a scalar without one) run
  /// the scalar kernel (link_esf_into) on the same capsule data.
  static void evaluate_pairs(const Settings& set, Workspace& w, const Obstacle<Scalar>* obstacles, int begin, int end,
                             Closest& closest, ArmPassOutcome<Scalar>& out) noexcept {
    const V zero = L::splat(Scalar(0)), rho0 = L::splat(set.rho0), eta = L::splat(set.eta);
    const V highest = L::splat(Eigen::NumTraits<Scalar>::highest());
    const Scalar alpha = set.alpha;
    auto& res = w.results;
    const int* const list = w.eval_list.data();
    using F = typename Workspace::PairResults::Field;
    constexpr int kFields = Workspace::PairResults::kFields;
    const int first_batch = res.batches;
    // Loop 1: the kernel, batch by batch (a tight loop: the results go straight to their block).
    if constexpr (kBatchKernel) {
      const auto& motion = w.motion;
      for (int k = begin; k < end; k += kLanes) {
        const int left = end - k;
        int cap[kLanes];
        const Obstacle<Scalar>* ob[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          const int idx = list[l < left ? k + l : end - 1];  // pad: repeat the last
          cap[l] = idx % kCapsules;
          ob[l] = obstacles + idx / kCapsules;
        }
        const auto lane = [&](const auto& array) RLFD_SIMD_LAMBDA_INLINE {
          return L::gather([&](int l) { return array[static_cast<std::size_t>(cap[l])]; });
        };
        const auto lane3 = [&](const auto& xyz) RLFD_SIMD_LAMBDA_INLINE {
          return LaneVector3<Scalar>{lane(xyz.x), lane(xyz.y), lane(xyz.z)};
        };
        EsfBatchCapsules<Scalar> caps;
        caps.a = lane3(motion.a), caps.u = lane3(motion.u), caps.c = lane3(motion.omega_cross_u);
        caps.velocity_a = lane3(motion.velocity_a);
        caps.length = lane(w.model.length);
        caps.radius = lane(w.model.radius);
        caps.valid = L::mask(true);  // an invalid capsule fails the evaluation before any pair
        const EsfBatchObstacles<Scalar> obs = esf_batch_gather_obstacles<Scalar>(ob);
        EsfBatchResult<Scalar> r;
        link_esf_batch_lanes<Scalar>(caps, obs, alpha, r);
        const int batch = res.batches++;
        Scalar* const block = res.blocks.data() + static_cast<std::size_t>(batch) * kFields * kLanes;
        const auto put = [&](int field, const V& v) RLFD_SIMD_LAMBDA_INLINE { L::store(block + field * kLanes, v); };
        // (a special lane's ESF stored as +highest, so that the lanes' running minimum below skips
        // it; the scalar kernel's result replaces it)
        put(F::kEsf, L::sel(r.special, highest, r.esf)), put(F::kS, r.s), put(F::kDistance, r.distance);
        put(F::kPoint, r.point.x), put(F::kPoint + 1, r.point.y), put(F::kPoint + 2, r.point.z);
        put(F::kPointVelocity, r.point_velocity.x), put(F::kPointVelocity + 1, r.point_velocity.y);
        put(F::kPointVelocity + 2, r.point_velocity.z);
        put(F::kGradient, r.gradient.x), put(F::kGradient + 1, r.gradient.y), put(F::kGradient + 2, r.gradient.z);
        res.special[static_cast<std::size_t>(batch)] = L::bits(r.special);
        res.penetration[static_cast<std::size_t>(batch)] = L::bits(r.penetration);
      }
    } else {
      for (int k = begin; k < end; k += kLanes) {
        const int batch = res.batches++;
        res.special[static_cast<std::size_t>(batch)] = 1u, res.penetration[static_cast<std::size_t>(batch)] = 0u;
        res.blocks[static_cast<std::size_t>(batch) * kFields * kLanes + F::kEsf * kLanes] =
            Eigen::NumTraits<Scalar>::highest();
      }
    }
    // Loop 2: per batch, the uncertified lanes by the scalar kernel, Δp_S, the statuses, ESF_min.
    V best = highest;
    V best_slot = L::splat(Scalar(-1));
    const V iota = L::gather([](int l) { return Scalar(l); });
    int* const positions = w.pair_position.data();
    unsigned char* const statuses = res.status.data();
    static_assert(static_cast<int>(EsfStatus::kOk) == 0 && static_cast<int>(EsfStatus::kPenetration) == 1,
                  "a batch's statuses are stored as the byte form of its penetration lanes");
    for (int k = begin, batch = first_batch; k < end; k += kLanes, ++batch) {
      const int left = end - k;
      const Scalar* const block = res.blocks.data() + static_cast<std::size_t>(batch) * kFields * kLanes;
      const auto get = [&](int field) RLFD_SIMD_LAMBDA_INLINE { return L::load(block + field * kLanes); };
      // Δp_S = η (ρ0 − ESF)² ∂ESF/∂x where ESF <= ρ0 (Eq. (12)), and S × Δp_S, in the lanes.
      const V esf = get(F::kEsf);
      const M act = L::ge(rho0, esf);  // ESF <= ρ0
      const V gap = rho0 - esf;
      const V weight = eta * gap * gap;
      const V gx = get(F::kGradient), gy = get(F::kGradient + 1), gz = get(F::kGradient + 2);
      // (each sum formed as a whole vector, hidden from the compiler: a lane's sums added to the
      // frame's below must round alike whichever lane the pair is in, so no product may be
      // contracted into an FMA with the addition of one lane)
      const V dpx = L::opaque(L::sel(act, weight * gx, zero)), dpy = L::opaque(L::sel(act, weight * gy, zero)),
              dpz = L::opaque(L::sel(act, weight * gz, zero));
      const V px = get(F::kPoint), py = get(F::kPoint + 1), pz = get(F::kPoint + 2);
      const V mx = L::opaque(py * dpz - pz * dpy), my = L::opaque(pz * dpx - px * dpz),
              mz = L::opaque(px * dpy - py * dpx);
      // The lanes by bit sets: the slots of the batch's pairs, in decreasing lane order so that a
      // padding lane (a repeat of the last pair) never overrides the pair's own; the statuses of the
      // whole batch from the penetration lanes (the special lanes' overwritten below); the count of
      // active lanes.
      const unsigned real = left >= kLanes ? (1u << kLanes) - 1u : (1u << left) - 1u;
      const unsigned special = res.special[static_cast<std::size_t>(batch)] & real;
      const unsigned active_lanes = L::bits(act) & real & ~special;
      // ESF_min per lane by slot (within one call the list is in increasing pair index, and so are
      // the slots, so the first of equal values is the smallest index); padding lanes do not count.
      const V slot = L::splat(Scalar(batch * kLanes)) + iota;
      const M take = L::lt(iota, L::splat(Scalar(left))) & L::lt(esf, best);
      best = L::sel(take, esf, best);
      best_slot = L::sel(take, slot, best_slot);
      for (int l = kLanes - 1; l >= 0; --l) positions[list[k + (l < left ? l : left - 1)]] = batch * kLanes + l;
      const std::uint64_t status_bytes =
          simd::kByteForm.bytes[res.penetration[static_cast<std::size_t>(batch)] & 0xFFu];
      std::memcpy(statuses + static_cast<std::size_t>(batch) * kLanes, &status_bytes, static_cast<std::size_t>(kLanes));
      out.active += simd::popcount(active_lanes);
      // Δp_S of the active lanes into their frames' sums and the special lanes by the scalar kernel,
      // in lane order (the sums' rounding then depends only on the list's order); none of either in
      // most batches of a clear or sparse scene.
      if ((active_lanes | special) == 0u) continue;
      const unsigned pending = active_lanes | special;                            // the lanes with work left
      const simd::LaneRows<Scalar, kLanes, 6> sums({dpx, dpy, dpz, mx, my, mz});  // (force, moment) by lane
      L::each([&](int l) RLFD_SIMD_LAMBDA_INLINE {  // (unrolled: in a busy scene most lanes are active)
        if (((pending >> l) & 1u) == 0u) return;
        const int idx = list[k + l];
        const int c = static_cast<int>(static_cast<unsigned>(idx) % static_cast<unsigned>(kCapsules));
        if (((special >> l) & 1u) != 0u) {  // the scalar kernel, its result stored in the block
          LinkEsf<Scalar> e;
          link_esf_into(w.axis(c), obstacles[idx / kCapsules], alpha, e);
          store_result(w, batch * kLanes + l, e);
          out.invalid = out.invalid || e.status == EsfStatus::kInvalidInput;
          accumulate_pair(set, w, c, e, out.active);
          closest.offer(e.esf, idx, batch * kLanes + l);
          return;
        }
        sums.add_to(l, frame_row(w, c));
      });
    }
    L::each([&](int l) RLFD_SIMD_LAMBDA_INLINE {
      const Scalar p = L::get(best_slot, l);
      if (p >= Scalar(0)) {
        const int s = static_cast<int>(p);
        const int b = s / kLanes;
        closest.offer(L::get(best, l), list[begin + (b - first_batch) * kLanes + s % kLanes], s);
      }
    });
  }

  /// The sums of the DH frame that carries capsule c.
  static RLFD_SIMD_INLINE Scalar* frame_row(Workspace& w, int c) noexcept {
    return w.frame_sums[static_cast<std::size_t>(w.model.frame[static_cast<std::size_t>(c)])].data();
  }

  /// A scalar-kernel result stored in `slot`.
  static void store_result(Workspace& w, int slot, const LinkEsf<Scalar>& e) noexcept {
    using F = typename Workspace::PairResults::Field;
    auto& res = w.results;
    res.at(slot, F::kEsf) = e.esf;
    res.at(slot, F::kS) = e.s;
    res.at(slot, F::kDistance) = e.distance;
    for (int i = 0; i < 3; ++i) {
      res.at(slot, F::kPoint + i) = e.point(i);
      res.at(slot, F::kPointVelocity + i) = e.point_velocity(i);
      res.at(slot, F::kGradient + i) = e.gradient(i);
    }
    res.status[static_cast<std::size_t>(slot)] = static_cast<unsigned char>(e.status);
  }

  /// Δp_S of one pair (Eq. (12)) added to the force of its capsule's DH frame, and S × Δp_S to that
  /// frame's moment.
  static void accumulate_pair(const Settings& set, Workspace& w, int capsule, const LinkEsf<Scalar>& e,
                              int& active) noexcept {
    if (!(e.esf <= set.rho0)) return;
    ++active;
    const Scalar gap = set.rho0 - e.esf;
    const Eigen::Matrix<Scalar, 3, 1> dp = (set.eta * gap * gap) * e.gradient;
    Scalar* const acc = frame_row(w, capsule);
    acc[0] += dp.x(), acc[1] += dp.y(), acc[2] += dp.z();
    acc[3] += e.point.y() * dp.z() - e.point.z() * dp.y();
    acc[4] += e.point.z() * dp.x() - e.point.x() * dp.z();
    acc[5] += e.point.x() * dp.y() - e.point.y() * dp.x();
  }
};

}  // namespace RLFD_SIMD_ISA
}  // namespace detail
}  // namespace rlfd
