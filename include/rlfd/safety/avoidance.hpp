#pragma once
/// \file
/// Whole-arm collision avoidance, Eqs. (12)–(14): the ESF of every link capsule against every
/// obstacle (safety/esf.hpp), the repulsive displacement of each minimising point S,
///
///     Δp_S = η (ρ0 − ESF_S)² ∂ESF_S/∂x   when ESF_S <= ρ0, else 0,            Eq. (12)
///     q̇0   = Σ_S k_v J_{S,v}(q)ᵀ Δp_S  over every link and every obstacle,     Eqs. (13)–(14)
///
/// and ESF_min with the link and obstacle it belongs to: what the k-adapted CLIK of Eqs. (15)–(17)
/// needs. Setup (the constructor) fixes the obstacle capacity and allocates; evaluate() is
/// `noexcept`, allocation-free and never throws; bad input gives q̇0 = 0, ESF_min = 0 and a status.
///
///     rlfd::SerialChain<rlfd::YumiLeftArm> chain;
///     rlfd::WholeArmAvoidance<rlfd::YumiLeftArm> avoidance(params, /*obstacle_capacity=*/16);
///     avoidance.evaluate(chain, q, qdot, obstacles.data(), n);   // every cycle
///     const auto& r = avoidance.result();   // r.qdot0, r.esf_min, r.closest_capsule, ...

#include "rlfd/core/assert.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/safety/esf.hpp"
#include "rlfd/safety/esf_batch.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace rlfd {

/// Gains of the avoidance (seconds, metres). The defaults are a starting point, not the paper's.
template <typename Scalar>
struct AvoidanceParams {
  Scalar alpha = Scalar(0.03);  ///< ESF velocity gain [s], Eq. (7): one 30 ms control cycle
  Scalar rho0 = Scalar(0.1);    ///< activation threshold ρ0 [m], Eq. (12): pairs with ESF <= ρ0 push
  Scalar eta = Scalar(50);      ///< η of Eq. (12)
  Scalar k_v = Scalar(1);       ///< k_v of Eqs. (13)–(14)
  /// Diagnostics: evaluate every pair exactly (pair() is then exact for all). By default a pair
  /// whose certified lower bound exceeds both ρ0 and the running minimum is skipped; ESF_min and
  /// q̇0 are exact either way.
  bool exact_all_pairs = false;
  /// ESF_min is exact whenever it is at most this value [m] (default +inf: always exact). When no
  /// pair is within ρ0 and every pair not evaluated has a certified lower bound above the horizon,
  /// the branch and bound for the exact ESF_min is skipped: esf_min is then that lower bound
  /// (the true ESF_min is >= it), esf_min_exact = false and no closest pair is reported; q̇0 = 0
  /// either way. The k-adapted CLIK needs ESF_min only up to ρ0 (ESF_min > ρ0 → pure task), so
  /// esf_min_horizon = rho0 is the controller's setting. The horizon applied is max(horizon, ρ0): a
  /// reported bound is always above ρ0. Not NaN.
  Scalar esf_min_horizon = Eigen::NumTraits<Scalar>::infinity();
};

/// What one evaluate() found.
enum class AvoidanceStatus : std::uint8_t {
  kClear = 0,              ///< every ESF > ρ0: q̇0 = 0
  kActive = 1,             ///< some ESF in (0, ρ0]: q̇0 pushes those links away
  kContact = 2,            ///< ESF_min <= 0 (an obstacle touches or enters a capsule); q̇0 still computed
  kInvalidInput = 3,       ///< NaN/inf in q, q̇ or an obstacle, a negative radius: q̇0 = 0, ESF_min = 0
  kCapacityExceeded = 4,   ///< more obstacles than the capacity (or a null/negative list): q̇0 = 0, ESF_min = 0
};

/// The outcome of one evaluate(): everything the reactive controller needs.
template <typename Scalar, int DoF>
struct AvoidanceResult {
  Eigen::Matrix<Scalar, DoF, 1> qdot0 = Eigen::Matrix<Scalar, DoF, 1>::Zero();  ///< Eq. (14)
  /// Smallest ESF over all capsules and obstacles (exact); NumTraits::highest() with no obstacle.
  Scalar esf_min = Eigen::NumTraits<Scalar>::highest();
  /// esf_min of the previous evaluate() (equal to esf_min after the first one or after reset()).
  Scalar esf_min_previous = Eigen::NumTraits<Scalar>::highest();
  int closest_capsule = -1;   ///< capsule index of ESF_min (-1: none)
  int closest_frame = -1;     ///< DH frame carrying that capsule
  int closest_obstacle = -1;  ///< obstacle index of ESF_min (-1: none)
  LinkEsf<Scalar> closest;    ///< the closest pair: S, its velocity, ∂ESF/∂x, distance, status
  int active_pairs = 0;       ///< pairs with ESF <= ρ0 (they contribute to q̇0)
  int evaluated_pairs = 0;    ///< pairs whose ESF was computed exactly
  /// false when esf_min is only a certified lower bound beyond AvoidanceParams::esf_min_horizon
  /// (closest_* are then -1); true otherwise.
  bool esf_min_exact = true;
  AvoidanceStatus status = AvoidanceStatus::kClear;
};

/// Repulsive displacement of a point S, Eq. (12): η (ρ0 − ESF)² ∂ESF/∂x when ESF <= ρ0, else 0.
template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> repulsive_displacement(const Scalar& esf, const Eigen::Matrix<Scalar, 3, 1>& gradient,
                                                   const Scalar& rho0, const Scalar& eta) noexcept {
  if (!(esf <= rho0)) return Eigen::Matrix<Scalar, 3, 1>::Zero();
  const Scalar gap = rho0 - esf;
  return (eta * gap * gap) * gradient;
}

namespace detail {

#if defined(__GNUC__) || defined(__clang__)
/// N floats in one vector (the float image of an N-lane Scalar vector, for the culling bound).
template <int N>
struct FloatLanesOf;
template <>
struct FloatLanesOf<2> {
  typedef float T __attribute__((vector_size(8)));
};
template <>
struct FloatLanesOf<4> {
  typedef float T __attribute__((vector_size(16)));
};
template <>
struct FloatLanesOf<8> {
  typedef float T __attribute__((vector_size(32)));
};

/// Lane-wise single-precision square root of the float image of a lane vector (for the bound).
template <typename F>
RLFD_ESF_INLINE F cull_sqrt(F x) noexcept {
#if defined(__AVX__)
  if constexpr (sizeof(F) == 32) return reinterpret_cast<F>(_mm256_sqrt_ps(reinterpret_cast<__m256>(x)));
#endif
#if defined(__SSE__)
  if constexpr (sizeof(F) == 16) return reinterpret_cast<F>(_mm_sqrt_ps(reinterpret_cast<__m128>(x)));
#endif
  F r = x;
  for (int l = 0; l < static_cast<int>(sizeof(F) / sizeof(float)); ++l) r[l] = std::sqrt(x[l]);
  return r;
}

/// The vector with every lane x (one broadcast: `VF{} + x` also adds the zero vector, which the
/// compiler may not fold away, since -0 + 0 = +0).
template <typename F>
RLFD_ESF_INLINE F cull_splat(float x) noexcept {
#if defined(__AVX__)
  if constexpr (sizeof(F) == 32) return reinterpret_cast<F>(_mm256_set1_ps(x));
#endif
#if defined(__SSE__)
  if constexpr (sizeof(F) == 16) return reinterpret_cast<F>(_mm_set1_ps(x));
#endif
  F r{};
  for (int l = 0; l < static_cast<int>(sizeof(F) / sizeof(float)); ++l) r[l] = x;
  return r;
}

/// Lane-wise |x| of a float vector (the sign bits cleared).
template <typename F>
RLFD_ESF_INLINE F cull_abs(F x) noexcept {
  using I = decltype(x < x);  // the lane mask: ints of the same width
  return reinterpret_cast<F>(reinterpret_cast<I>(x) & ~reinterpret_cast<I>(cull_splat<F>(-0.0f)));
}
#endif

/// Index of the lowest set bit (bits != 0).
RLFD_ESF_INLINE int cull_lowest_bit(unsigned bits) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctz(bits);
#else
  int l = 0;
  while (((bits >> l) & 1u) == 0u) ++l;
  return l;
#endif
}

/// The bits of every 8-bit mask as 8 bytes (0 or 1), lane 0 first in memory.
constexpr std::array<std::uint64_t, 256> cull_byte_table() noexcept {
  std::array<std::uint64_t, 256> table{};
  for (unsigned bits = 0; bits < 256; ++bits)
    for (unsigned l = 0; l < 8; ++l) {
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
      const unsigned shift = 8 * (7 - l);
#else
      const unsigned shift = 8 * l;
#endif
      table[bits] |= static_cast<std::uint64_t>((bits >> l) & 1u) << shift;
    }
  return table;
}
inline constexpr std::array<std::uint64_t, 256> kCullByteTable = cull_byte_table();

/// The lane numbers of the set bits of every 8-bit mask, increasing, one per byte from the lowest
/// byte (the rest 0): the branch-free compaction of the culling pass's list.
constexpr std::array<std::uint64_t, 256> cull_lane_table() noexcept {
  std::array<std::uint64_t, 256> table{};
  for (unsigned bits = 0; bits < 256; ++bits) {
    unsigned n = 0;
    for (unsigned l = 0; l < 8; ++l)
      if ((bits >> l) & 1u) table[bits] |= static_cast<std::uint64_t>(l) << (8 * n++);
  }
  return table;
}
inline constexpr std::array<std::uint64_t, 256> kCullLaneTable = cull_lane_table();

/// The inverse of kCullByteTable: bit l set when byte l of `bytes` (lane 0 first in memory) is not 0.
RLFD_ESF_INLINE unsigned cull_byte_bits(std::uint64_t bytes) noexcept {
#if defined(__SSE2__) && defined(__x86_64__)
  const __m128i b = _mm_cvtsi64_si128(static_cast<long long>(bytes));
  return static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(b, _mm_setzero_si128()))) ^ 0xFFFFu;
#else
  unsigned bits = 0u;
  unsigned char b[8];
  std::memcpy(b, &bytes, 8);
  for (unsigned l = 0; l < 8; ++l) bits |= (b[l] != 0 ? 1u : 0u) << l;
  return bits;
#endif
}

/// Appends idx0 + l for every set bit l of the 8-bit mask `bits` to list[listed...]; returns the new
/// count. With AVX2 branch-free: the lane numbers from kCullLaneTable widened to 8 ints, idx0 added,
/// one 8-int store (the list needs 8 ints of room beyond its last entry), the count by popcount.
RLFD_ESF_INLINE int cull_append(int* list, int listed, int idx0, unsigned bits) noexcept {
#if defined(__AVX2__)
  const __m256i lanes = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kCullLaneTable[bits & 0xFFu])));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(list + listed), _mm256_add_epi32(lanes, _mm256_set1_epi32(idx0)));
  return listed + __builtin_popcount(bits);
#else
  while (bits != 0u) {  // the listed lanes (few; none in most rows of a sparse scene)
    list[listed++] = idx0 + cull_lowest_bit(bits);
    bits &= bits - 1u;
  }
  return listed;
#endif
}

/// 2^-16: the relative and absolute slack of the single-precision culling bound (it covers the
/// float rounding of positions, axes, reaches and the comparison itself with a wide margin).
constexpr float kCullSlack = 1.0f / 65536.0f;

}  // namespace detail

/// Whole-arm avoidance for the chain SerialChain<Model, Scalar> against up to a fixed number of
/// spherical obstacles. Holds the per-cycle workspace; the chain (model) is passed to evaluate().
///
/// One evaluate(): (1) every capsule in the base frame with its rigid-body motion (Eq. (5));
/// (2) a certified lower bound of every pair's ESF, d_seg − (reach_c + reach_o), and the pairs whose
/// bound does not exceed ρ0 listed for exact evaluation; (3) the exact link ESF of the listed pairs
/// (Eqs. (8)–(11)), their Δp_S (Eq. (12)) accumulated per capsule as a force and a moment, and the
/// running ESF_min; (4) only when no pair is within ρ0, a branch and bound for the exact ESF_min
/// among the skipped pairs; (5) q̇0 = Σ k_v J_{S,v}ᵀ Δp_S (Eqs. (13)–(14)) in one backward pass.
/// For float and double, (1)–(4) run in SIMD lanes (safety/esf_batch.hpp); the bound of (2) is
/// computed in single precision with a slack that keeps it certified. Other scalars (e.g. long
/// double, autodiff types) take the scalar passes; the results agree to rounding.
template <typename Model, typename Scalar = double>
class WholeArmAvoidance {
 public:
  using Chain = SerialChain<Model, Scalar>;
  static constexpr int dof = Chain::dof;
  static constexpr int num_capsules = Chain::num_capsules;
  using JointVector = typename Chain::JointVector;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Data = typename Chain::Data;
  using Result = AvoidanceResult<Scalar, dof>;

  /// Setup: validates the gains and allocates room for `obstacle_capacity` obstacles.
  /// Throws std::invalid_argument naming the bad parameter.
  WholeArmAvoidance(const AvoidanceParams<Scalar>& params, int obstacle_capacity) : params_(params) {
    using std::sqrt;
    check_argument(detail::esf_is_finite(params.alpha) && params.alpha >= Scalar(0),
                   "WholeArmAvoidance: alpha must be finite and >= 0 (got ", params.alpha, ")");
    check_argument(detail::esf_is_finite(params.rho0) && params.rho0 > Scalar(0),
                   "WholeArmAvoidance: rho0 must be finite and > 0 (got ", params.rho0, ")");
    check_argument(detail::esf_is_finite(params.eta) && params.eta >= Scalar(0),
                   "WholeArmAvoidance: eta must be finite and >= 0 (got ", params.eta, ")");
    check_argument(detail::esf_is_finite(params.k_v) && params.k_v >= Scalar(0),
                   "WholeArmAvoidance: k_v must be finite and >= 0 (got ", params.k_v, ")");
    check_argument(!(params.esf_min_horizon != params.esf_min_horizon),
                   "WholeArmAvoidance: esf_min_horizon must not be NaN");
    check_argument(obstacle_capacity >= 0, "WholeArmAvoidance: obstacle_capacity must be >= 0 (got ",
                   obstacle_capacity, ")");
    capacity_ = obstacle_capacity;
    for (std::size_t c = 0; c < static_cast<std::size_t>(num_capsules); ++c) {
      const CapsuleSpec& spec = Model::capsules[c];
      cap_frame_[c] = spec.frame;
      cap_radius_[c] = Scalar(spec.radius);
      cap_p0_[c] = Vector3(Scalar(spec.p0[0]), Scalar(spec.p0[1]), Scalar(spec.p0[2]));
      cap_p1_[c] = Vector3(Scalar(spec.p1[0]), Scalar(spec.p1[1]), Scalar(spec.p1[2]));
      cp0x_[c] = cap_p0_[c].x(), cp0y_[c] = cap_p0_[c].y(), cp0z_[c] = cap_p0_[c].z();
      cp1x_[c] = cap_p1_[c].x(), cp1y_[c] = cap_p1_[c].y(), cp1z_[c] = cap_p1_[c].z();
      // The axis in the link's own frame is constant (a rigid link): its length and direction are
      // computed once here, so that a cycle needs no square root or division per capsule for them.
      // A degenerate axis (relative to the link's scale, as prepare_capsule() decides it in the
      // world) makes the capsule a sphere: u = 0, L = 0.
      const Vector3 axis = cap_p1_[c] - cap_p0_[c];
      const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
      const Scalar scale2 = Scalar(1) + cap_p0_[c].squaredNorm() + cap_p1_[c].squaredNorm();
      const bool axis_ok = axis.squaredNorm() > Scalar(256) * eps * eps * scale2;
      const Scalar length = axis_ok ? Scalar(sqrt(axis.squaredNorm())) : Scalar(0);
      const Vector3 u = axis_ok ? Vector3(axis / length) : Vector3::Zero();
      cul_x_[c] = u.x(), cul_y_[c] = u.y(), cul_z_[c] = u.z();
      clength_[c] = length;  // the scalar passes recompute it every cycle from the world axis
      flength_[c] = static_cast<float>(length);
      frad_c_[c] = static_cast<float>(cap_radius_[c]);
      cvalid_[c] = Scalar(1);  // an invalid frame fails the whole evaluation before any pair
    }
    const auto n = static_cast<std::size_t>(obstacle_capacity);
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      // Batches per evaluate(): pass (3) at most every pair, pass (4) at most every pair again.
      constexpr std::size_t kLanes = static_cast<std::size_t>(detail::EsfLanes<Scalar>::N);
      const std::size_t batches = 2 * ((n * static_cast<std::size_t>(num_capsules) + kLanes - 1) / kLanes) + 2;
      batches_.resize(batches);
      slot_status_.assign(batches * kLanes, 0);
      pair_slot_.assign(n * static_cast<std::size_t>(num_capsules), 0);
      pair_d2f_.assign(n * kCapsPadded, 0.0f);  // rows padded to whole SIMD vectors
      pair_reachf_.assign(n * kCapsPadded, 0.0f);
      const std::size_t n_padded = (n + 7) / 8 * 8;  // whole float vectors (prepare_obstacles_lanes)
      fox_.assign(n_padded, 0.0f);
      foy_.assign(n_padded, 0.0f);
      foz_.assign(n_padded, 0.0f);
      freach_o_.assign(n_padded, 0.0f);
      frad_o_.assign(n_padded, 0.0f);
    } else {
      pairs_.resize(n * static_cast<std::size_t>(num_capsules));
      pair_d2_.assign(n * kCapsPadded, Scalar(0));
      pair_bound_.assign(n * kCapsPadded, Scalar(0));
      ox_.assign(n, Scalar(0));
      oy_.assign(n, Scalar(0));
      oz_.assign(n, Scalar(0));
      obstacle_reach_.assign(n, Scalar(0));
    }
    pair_evaluated_.assign(n * static_cast<std::size_t>(num_capsules), 0);
    eval_list_.assign(n * static_cast<std::size_t>(num_capsules) + 8, 0);  // + 8: whole-vector stores
    reset();
  }

  /// Full evaluation for joint positions q and joint rates qdot (the arm's current motion, which
  /// enters the ESF through the link velocities): forward kinematics, frame velocities, every
  /// capsule–obstacle ESF, ESF_min and q̇0 (Eqs. (7)–(14)). noexcept, allocation-free.
  AvoidanceStatus evaluate(const Chain& chain, const JointVector& q, const JointVector& qdot,
                           const Obstacle<Scalar>* obstacles, int num_obstacles) noexcept {
    if (!detail::esf_is_finite(Scalar(q.sum() + qdot.sum()))) return fail(AvoidanceStatus::kInvalidInput);
    chain.forward_kinematics(q, data_);
    chain.frame_velocities(qdot, data_);
    return evaluate(chain, data_, obstacles, num_obstacles);
  }

  /// The same for a container with data() and size() (std::vector, std::array of Obstacle).
  template <typename Container>
  AvoidanceStatus evaluate(const Chain& chain, const JointVector& q, const JointVector& qdot,
                           const Container& obstacles) noexcept {
    return evaluate(chain, q, qdot, obstacles.data(), static_cast<int>(obstacles.size()));
  }

  /// Evaluation on kinematics the caller already computed in `data` (forward_kinematics and
  /// frame_velocities for this cycle), so that a controller runs FK once per cycle.
  AvoidanceStatus evaluate(const Chain& chain, const Data& data, const Obstacle<Scalar>* obstacles,
                           int num_obstacles) noexcept {
    result_.esf_min_previous = have_previous_ ? result_.esf_min : Eigen::NumTraits<Scalar>::highest();
    if (num_obstacles < 0 || num_obstacles > capacity_ || (num_obstacles > 0 && obstacles == nullptr))
      return fail(AvoidanceStatus::kCapacityExceeded);
    num_obstacles_ = num_obstacles;
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      return evaluate_lanes(chain, data, obstacles, num_obstacles);
    } else {
      return evaluate_scalar(chain, data, obstacles, num_obstacles);
    }
  }

  /// The outcome of the last evaluate().
  const Result& result() const noexcept { return result_; }
  /// q̇0 of the last evaluate(), Eq. (14).
  const JointVector& qdot0() const noexcept { return result_.qdot0; }
  /// ESF_min of the last evaluate().
  Scalar esf_min() const noexcept { return result_.esf_min; }

  /// True when the pair (capsule, obstacle) was evaluated exactly in the last evaluate(); pairs
  /// left out were certified to have ESF > ρ0 and > ESF_min (all are exact with exact_all_pairs).
  bool pair_evaluated(int capsule, int obstacle) const noexcept {
    if (!valid_pair(capsule, obstacle)) return false;
    return pair_evaluated_[pair_index(capsule, obstacle)] != 0;
  }
  /// The ESF of the pair (capsule, obstacle) from the last evaluate() (meaningful when
  /// pair_evaluated()); an out-of-range pair returns a default result with kInvalidInput.
  // (Returned by value: the SIMD passes keep the results in their lanes, not as LinkEsf.)
  LinkEsf<Scalar> pair(int capsule, int obstacle) const noexcept {
    if (!valid_pair(capsule, obstacle)) return invalid_pair_;
    return pair_result(static_cast<int>(pair_index(capsule, obstacle)));
  }
  /// The capsule with its motion as used in the last evaluate() (base frame; b = a + L u).
  // (Returned by value, assembled from the structure of arrays.)
  MovingCapsule<Scalar> capsule(int c) const noexcept {
    const auto i = static_cast<std::size_t>(c < 0 ? 0 : (c >= num_capsules ? num_capsules - 1 : c));
    MovingCapsule<Scalar> cap;
    cap.a = Vector3(cax_[i], cay_[i], caz_[i]);
    cap.b = Vector3(cax_[i] + clength_[i] * cux_[i], cay_[i] + clength_[i] * cuy_[i], caz_[i] + clength_[i] * cuz_[i]);
    cap.radius = cap_radius_[i];
    cap.velocity_a = Vector3(cvx_[i], cvy_[i], cvz_[i]);
    cap.omega = Vector3(cwx_[i], cwy_[i], cwz_[i]);
    return cap;
  }
  /// The kinematics computed by the last evaluate(chain, q, qdot, ...).
  const Data& data() const noexcept { return data_; }

  /// Forgets the previous ESF_min (the next evaluate() reports esf_min_previous = esf_min).
  void reset() noexcept {
    have_previous_ = false;
    result_ = Result();
    invalid_pair_ = LinkEsf<Scalar>();
    invalid_pair_.status = EsfStatus::kInvalidInput;
  }

  const AvoidanceParams<Scalar>& params() const noexcept { return params_; }
  int obstacle_capacity() const noexcept { return capacity_; }
  int num_obstacles() const noexcept { return num_obstacles_; }

 private:
  /// The running ESF_min of an evaluation: the smallest ESF, ties to the smallest pair index (so
  /// that the answer does not depend on which pairs the culling skipped).
  struct Closest {
    Scalar esf = Eigen::NumTraits<Scalar>::highest();
    int index = -1;
    void offer(const Scalar& e, int i) noexcept {
      if (index < 0 || e < esf || (e == esf && i < index)) {
        esf = e;
        index = i;
      }
    }
  };

  /// The horizon as applied: at least ρ0 (ESF_min within ρ0 is always exact, and a reported lower
  /// bound is then always above ρ0).
  Scalar horizon() const noexcept { return params_.esf_min_horizon > params_.rho0 ? params_.esf_min_horizon : params_.rho0; }

  bool valid_pair(int capsule, int obstacle) const noexcept {
    return capsule >= 0 && capsule < num_capsules && obstacle >= 0 && obstacle < num_obstacles_;
  }
  std::size_t pair_index(int capsule, int obstacle) const noexcept {
    return static_cast<std::size_t>(obstacle) * static_cast<std::size_t>(num_capsules) +
           static_cast<std::size_t>(capsule);
  }
  /// Index of the pair (c, j) in the bound arrays (rows padded to whole SIMD vectors).
  std::size_t bound_index(int capsule, int obstacle) const noexcept {
    return static_cast<std::size_t>(obstacle) * kCapsPadded + static_cast<std::size_t>(capsule);
  }
  /// Capsule c prepared as a CapsuleAxis (what the scalar kernel takes), from the structure of arrays.
  CapsuleAxis<Scalar> axis(int c) const noexcept {
    const auto i = static_cast<std::size_t>(c);
    CapsuleAxis<Scalar> out;
    out.a = Vector3(cax_[i], cay_[i], caz_[i]);
    out.u = Vector3(cux_[i], cuy_[i], cuz_[i]);
    out.c = Vector3(ccx_[i], ccy_[i], ccz_[i]);
    out.velocity_a = Vector3(cvx_[i], cvy_[i], cvz_[i]);
    out.length = clength_[i];
    out.radius = cap_radius_[i];
    out.valid = cvalid_[i] != Scalar(0);
    return out;
  }
  /// The exact ESF of the evaluated pair `index` (pair_index order) as a LinkEsf.
  LinkEsf<Scalar> pair_result(int index) const noexcept {
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      constexpr int kLanes = detail::EsfLanes<Scalar>::N;
      const int slot = pair_slot_[static_cast<std::size_t>(index)];
      const detail::EsfBatchResult<Scalar>& r = batches_[static_cast<std::size_t>(slot / kLanes)];
      LinkEsf<Scalar> out;
      detail::esf_batch_store<Scalar>(r, slot % kLanes, out);
      out.status = static_cast<EsfStatus>(slot_status_[static_cast<std::size_t>(slot)]);  // special lanes too
      return out;
    } else {
      return pairs_[static_cast<std::size_t>(index)];
    }
  }
  /// Δp_S of one pair (Eq. (12)) added to the force of its capsule's DH frame, and S × Δp_S to
  /// that frame's moment.
  void accumulate_pair(int capsule, const LinkEsf<Scalar>& e, int& active) noexcept {
    if (!(e.esf <= params_.rho0)) return;
    ++active;
    const Vector3 dp = repulsive_displacement(e.esf, e.gradient, params_.rho0, params_.eta);
    Scalar* const acc = frame_acc_[static_cast<std::size_t>(cap_frame_[static_cast<std::size_t>(capsule)])].data();
    acc[0] += dp.x(), acc[1] += dp.y(), acc[2] += dp.z();
    acc[3] += e.point.y() * dp.z() - e.point.z() * dp.y();
    acc[4] += e.point.z() * dp.x() - e.point.x() * dp.z();
    acc[5] += e.point.x() * dp.y() - e.point.y() * dp.x();
  }

  // ---------------------------------------------------------------------------------------------
  // SIMD lanes (float, double)

  /// One float vector (detail::EsfLanes<float>) from memory, unaligned.
  static RLFD_ESF_INLINE typename detail::EsfLanes<float>::V load_floats(const float* p) noexcept {
    typename detail::EsfLanes<float>::V v;
    std::memcpy(&v, p, sizeof(v));
    return v;
  }

  /// evaluate() for float and double: the passes (1)–(5) of the class comment in SIMD lanes.
  AvoidanceStatus evaluate_lanes(const Chain& chain, const Data& data, const Obstacle<Scalar>* obstacles,
                                 int num_obstacles) noexcept {
    using std::sqrt;
    Scalar check = prepare_capsules_lanes(data) + prepare_obstacles_lanes(obstacles, num_obstacles);
    if (!detail::esf_is_finite(check)) return fail(AvoidanceStatus::kInvalidInput);
    batches_used_ = 0;  // (frame_acc_ is zero between evaluations: finish() and fail() clear it)

    // (2) the bound and the list, (3) the listed pairs.
    int evaluated = bound_and_select_lanes(num_obstacles);
    Closest closest;
    int active = 0;
    bool invalid = false;
    if (evaluated > 0) evaluate_pairs_lanes(obstacles, 0, evaluated, closest, active, invalid);
    // (4) Only when nothing is within ρ0: the exact ESF_min among the skipped pairs (a skipped pair
    // can only beat the running minimum when its lower bound does) — unless every skipped pair's
    // lower bound is beyond the horizon, where an exact ESF_min is not asked for.
    bool beyond_horizon = false;
    Scalar lower = Scalar(0);  // with beyond_horizon: the certified lower bound reported as ESF_min
    if (num_obstacles > 0 && !(closest.index >= 0 && closest.esf <= params_.rho0)) {
      if (params_.esf_min_horizon < Eigen::NumTraits<Scalar>::infinity())
        lower = smallest_lower_bound_lanes(num_obstacles, evaluated > 0);
      // (a pair evaluated at or below every skipped pair's lower bound is the exact ESF_min: the
      // branch and bound then lists nothing)
      beyond_horizon = lower > horizon() && !(closest.index >= 0 && closest.esf <= lower);
      bool min_certified = beyond_horizon;
      if (!beyond_horizon && evaluated == 0) {
        // A clear scene (every lower bound > ρ0, so q̇0 = 0): one batch pass below U, the smallest
        // certified upper bound of a pair's ESF. The minimum m found is <= U (the pair that gives U
        // is listed), and then exact: every other pair's ESF is >= its lower bound >= U. (Checked
        // all the same: should rounding ever break it, the general branch and bound runs after it.)
        const Scalar upper = smallest_upper_bound_lanes(num_obstacles);
        evaluated = select_below_lanes(num_obstacles, upper, 0);
        evaluate_pairs_lanes(obstacles, 0, evaluated, closest, active, invalid);
        min_certified = closest.index >= 0 && closest.esf <= upper;
      }
      if (!min_certified) {
        // The branch and bound below the running minimum (or, with nothing evaluated, below U).
        const int begin = evaluated;
        const Scalar best = closest.index >= 0 ? closest.esf : smallest_upper_bound_lanes(num_obstacles);
        evaluated = select_below_lanes(num_obstacles, best, evaluated);
        evaluate_pairs_lanes(obstacles, begin, evaluated, closest, active, invalid);
      }
    }
    if (invalid) return fail(AvoidanceStatus::kInvalidInput);
    if (beyond_horizon) return finish(chain, data, active, evaluated, -1, &lower);
    return finish(chain, data, active, evaluated, closest.index);
  }

  /// Pass (1) in SIMD lanes, N capsules at a time, all in registers: from the frames (gathered),
  /// a = o_k + R_k p0, u = R_k u_local (the link frame's constant axis), c = omega x u and
  /// v_a = v_k + w_k x (a − o_k) (Eq. (5)); the velocity reach of the culling bound; and the
  /// single-precision image of the axis for the bound. The length, the radius and the validity
  /// of the axis are constants of the model (constructor). Returns a finiteness check of the
  /// capsules (NaN or inf when a frame is not finite).
  Scalar prepare_capsules_lanes(const Data& data) noexcept {
    using L = detail::EsfLanes<Scalar>;
    using V = typename L::V;
    constexpr int kLanes = L::N;
    using F = typename detail::FloatLanesOf<kLanes>::T;
    const V one = L::splat(Scalar(1));
    const F fslack = F{} + detail::kCullSlack, fone_slack = F{} + (1.0f + detail::kCullSlack);
    const F falpha = F{} + static_cast<float>(params_.alpha);
    const auto load = [](const auto& array, int base) {
      V v;
      std::memcpy(&v, array.data() + base, sizeof(V));
      return v;
    };
    const auto store = [](auto& array, int base, const V& v) { std::memcpy(array.data() + base, &v, sizeof(V)); };
    const auto store_float = [](auto& array, int base, const V& v) {
      const F f = __builtin_convertvector(v, F);
      std::memcpy(array.data() + base, &f, sizeof(F));
    };
    V check = L::splat(Scalar(0));
    F speed2f[(num_capsules + kLanes - 1) / kLanes], scalef[(num_capsules + kLanes - 1) / kLanes];
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC unroll 4  // (Clang's loop pragmas warn when they cannot unroll: left to Clang)
#endif
    for (int base = 0; base < num_capsules; base += kLanes) {
      // Frame of each lane (padding lanes repeat the last capsule's frame), from the model: a
      // constant once the loop is unrolled, so that every load below has a constant offset.
      const auto frame = [&](int l) {
        const int c = base + l < num_capsules ? base + l : num_capsules - 1;
        return static_cast<std::size_t>(Model::capsules[static_cast<std::size_t>(c)].frame);
      };
      // The frames element by element, at the constant offsets (16-byte pieces measured no faster
      // for double; for float they saved ≈ 3 ns but had to read 4 bytes before each 3-vector).
      // Each is loaded where it is first used and every result stored as soon as it is final,
      // which keeps the live vectors within the 16 registers (spills cost memory operations,
      // which with the latency of one block's chain bound this pass on Zen 1).
      const auto vec = [&](const auto& array, V& x, V& y, V& z) RLFD_ESF_LAMBDA_INLINE {
        x = L::gather([&](int l) { return array[frame(l)](0); });
        y = L::gather([&](int l) { return array[frame(l)](1); });
        z = L::gather([&](int l) { return array[frame(l)](2); });
      };
      const auto rot = [&](int i, int j) { return L::gather([&](int l) { return data.R[frame(l)](i, j); }); };
      const V r00 = rot(0, 0), r01 = rot(0, 1), r02 = rot(0, 2), r10 = rot(1, 0), r11 = rot(1, 1), r12 = rot(1, 2);
      const V r20 = rot(2, 0), r21 = rot(2, 1), r22 = rot(2, 2);
      const V p0x = load(cp0x_, base), p0y = load(cp0y_, base), p0z = load(cp0z_, base);
      const V ulx = load(cul_x_, base), uly = load(cul_y_, base), ulz = load(cul_z_, base);
      const V rx = r00 * p0x + r01 * p0y + r02 * p0z;  // a - o_k = R_k p0
      const V ry = r10 * p0x + r11 * p0y + r12 * p0z;
      const V rz = r20 * p0x + r21 * p0y + r22 * p0z;
      const V ux = r00 * ulx + r01 * uly + r02 * ulz;  // u = R_k u_local (0 for a degenerate axis)
      const V uy = r10 * ulx + r11 * uly + r12 * ulz;
      const V uz = r20 * ulx + r21 * uly + r22 * ulz;
      store(cux_, base, ux);
      store(cuy_, base, uy);
      store(cuz_, base, uz);
      // The single-precision image for the bound: a, u, and reach_c = radius + alpha max|v_P|
      // (a float square root: the bound needs no more), rounded up with a slack that also covers
      // the float rounding of a, u and of the pair's distance, kCullSlack (1 + |a|_1 + L).
      store_float(fux_, base, ux);
      store_float(fuy_, base, uy);
      store_float(fuz_, base, uz);
      V px, py, pz;
      vec(data.p, px, py, pz);
      const V a0 = px + rx, a1 = py + ry, a2 = pz + rz;
      store(cax_, base, a0);
      store(cay_, base, a1);
      store(caz_, base, a2);
      store_float(fax_, base, a0);
      store_float(fay_, base, a1);
      store_float(faz_, base, a2);
      const V abs_a = L::vabs(a0) + L::vabs(a1) + L::vabs(a2), sum_a = (a0 + a1) + a2;
      V ox, oy, oz;
      vec(data.w, ox, oy, oz);
      store(cwx_, base, ox);
      store(cwy_, base, oy);
      store(cwz_, base, oz);
      const V cx = oy * uz - oz * uy, cy = oz * ux - ox * uz, cz = ox * uy - oy * ux;  // omega x u
      store(ccx_, base, cx);
      store(ccy_, base, cy);
      store(ccz_, base, cz);
      V lx, ly, lz;
      vec(data.v, lx, ly, lz);
      const V v0 = lx + (oy * rz - oz * ry), v1 = ly + (oz * rx - ox * rz), v2 = lz + (ox * ry - oy * rx);
      store(cvx_, base, v0);
      store(cvy_, base, v1);
      store(cvz_, base, v2);
      // The velocity reach: |v_P| <= max(|v_a|, |v_b|) on the axis (v_P is affine in s, its norm
      // convex), v_b = v_a + L (omega x u).
      const V length = load(clength_, base);
      const V bx = v0 + length * cx, by = v1 + length * cy, bz = v2 + length * cz;
      const V va2 = v0 * v0 + v1 * v1 + v2 * v2;
      const V vb2 = bx * bx + by * by + bz * bz;
      const V speed2 = L::vmax(va2, vb2);
      const V scale = one + abs_a + length;
      speed2f[base / kLanes] = __builtin_convertvector(speed2, F);
      scalef[base / kLanes] = __builtin_convertvector(scale, F);
      // NaN or inf anywhere in the frames reaches a or the speeds (v_a, omega, u through v_b).
      check = check + (speed2 + sum_a);
    }
    // reach_c after the loop: the square root's latency then ends no block's dependency chain.
    for (int base = 0; base < num_capsules; base += kLanes) {
      const F reach = __builtin_convertvector(load(cap_radius_, base), F) + falpha * detail::cull_sqrt(speed2f[base / kLanes]);
      const F freach = reach * fone_slack + fslack * scalef[base / kLanes];
      std::memcpy(freach_c_.data() + base, &freach, sizeof(F));
    }
    Scalar sum = Scalar(0);
    for (int l = 0; l < kLanes; ++l) sum += check[l];
    return sum;
  }

  /// The obstacles' single-precision image for the bound of pass (2): centre, radius, and reach_o =
  /// radius + alpha |v_O| rounded up (the float roundings of the radius, |v_O|^2, the square root
  /// and the products, a few 2^-24 relative, are covered by the factor 1 + kCullSlack), plus
  /// kCullSlack |o|_1 for the float rounding of the centre. The obstacles are read N at a time
  /// into Scalar lanes (esf_batch's transposes) and their images computed in N float lanes.
  /// Returns a finiteness check (NaN or inf for a non-finite obstacle or a negative radius).
  Scalar prepare_obstacles_lanes(const Obstacle<Scalar>* obstacles, int num_obstacles) noexcept {
    using L = detail::EsfLanes<Scalar>;
    using V = typename L::V;
    constexpr int kLanes = L::N;
    using F = typename detail::FloatLanesOf<kLanes>::T;
    // N obstacles at a time into lanes (esf_batch's transposes; the last batch repeats the last
    // obstacle, whose lanes land in the padding of the float arrays), their float image computed
    // in N float lanes and stored (nothing read back: no store-to-load forwarding across pieces).
    V check = L::splat(Scalar(0));
    const V zero = L::splat(Scalar(0)), nan = L::splat(Eigen::NumTraits<Scalar>::quiet_NaN());
    const F alpha = detail::cull_splat<F>(static_cast<float>(params_.alpha));
    const F one_slack = detail::cull_splat<F>(1.0f + detail::kCullSlack), slack = detail::cull_splat<F>(detail::kCullSlack);
    for (int j = 0; j < num_obstacles; j += kLanes) {
      const Obstacle<Scalar>* ob[kLanes];
      for (int l = 0; l < kLanes; ++l) ob[l] = obstacles + (j + l < num_obstacles ? j + l : num_obstacles - 1);
      const detail::EsfBatchObstacles<Scalar> o = detail::esf_batch_gather_obstacles<Scalar>(ob);
      const V v2 = o.vx * o.vx + o.vy * o.vy + o.vz * o.vz;
      check = check + L::sel(L::ge(o.radius, zero), (v2 + ((o.cx + o.cy) + o.cz)) + o.radius, nan);
      const F fx = __builtin_convertvector(o.cx, F), fy = __builtin_convertvector(o.cy, F), fz = __builtin_convertvector(o.cz, F);
      const F radius = __builtin_convertvector(o.radius, F);
      const F reach = radius + alpha * detail::cull_sqrt(__builtin_convertvector(v2, F));
      const F scale = detail::cull_abs(fx) + detail::cull_abs(fy) + detail::cull_abs(fz);
      const F rounded_up = reach * one_slack + slack * scale;
      const auto b = static_cast<std::size_t>(j);
      std::memcpy(fox_.data() + b, &fx, sizeof(F));
      std::memcpy(foy_.data() + b, &fy, sizeof(F));
      std::memcpy(foz_.data() + b, &fz, sizeof(F));
      std::memcpy(frad_o_.data() + b, &radius, sizeof(F));
      std::memcpy(freach_o_.data() + b, &rounded_up, sizeof(F));
    }
    Scalar sum = Scalar(0);
    for (int l = 0; l < kLanes; ++l) sum += check[l];
    return sum;
  }

  /// Pass (2) in single-precision SIMD lanes (all capsules of one obstacle at a time): for each pair
  /// the squared distance d2 of the obstacle centre to the axis segment and reach = reach_c + reach_o
  /// (each rounded up, with the slack kCullSlack (1 + |a|_1 + L + |o|_1) for the float rounding), so
  /// that the ESF of the pair is certainly >= sqrt(d2) − reach (ESF >= d_seg − radii − alpha
  /// max|v_O − v_P|); the pairs with d2 <= (ρ0 + reach)^2 (all with exact_all_pairs) are listed in
  /// eval_list_ (obstacle-major, increasing pair index), compacted branch-free. Returns the count.
  int bound_and_select_lanes(int num_obstacles) noexcept {
    using LF = detail::EsfLanes<float>;
    using VF = typename LF::V;
    using MF = typename LF::M;
    constexpr int kLanes = LF::N;
    const VF zero = detail::cull_splat<VF>(0.0f);
    const VF rho0 = detail::cull_splat<VF>(static_cast<float>(params_.rho0) * (1.0f + detail::kCullSlack));
    const unsigned all = params_.exact_all_pairs ? ~0u : 0u;
    // Local pointers: the byte stores below would otherwise make the compiler reload every member.
    unsigned char* const flags = pair_evaluated_.data();
    int* const list = eval_list_.data();
    float* const d2_out = pair_d2f_.data();
    float* const reach_out = pair_reachf_.data();
    int listed = 0;
    for (int j = 0; j < num_obstacles; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const VF ox = detail::cull_splat<VF>(fox_[jj]), oy = detail::cull_splat<VF>(foy_[jj]), oz = detail::cull_splat<VF>(foz_[jj]);
      const VF reach_o = detail::cull_splat<VF>(freach_o_[jj]);
      for (int base = 0; base < num_capsules; base += kLanes) {
        const auto b = static_cast<std::size_t>(base);
        const VF rx = ox - load_floats(&fax_[b]), ry = oy - load_floats(&fay_[b]), rz = oz - load_floats(&faz_[b]);
        const VF ux = load_floats(&fux_[b]), uy = load_floats(&fuy_[b]), uz = load_floats(&fuz_[b]), length = load_floats(&flength_[b]);
        const VF sigma = rx * ux + ry * uy + rz * uz;
        const VF t = LF::vmin(LF::vmax(sigma, zero), length);
        const VF px = rx - t * ux, py = ry - t * uy, pz = rz - t * uz;
        const VF d2 = px * px + py * py + pz * pz;
        const VF reach = load_floats(&freach_c_[b]) + reach_o;
        std::memcpy(d2_out + bound_index(base, j), &d2, sizeof(VF));
        std::memcpy(reach_out + bound_index(base, j), &reach, sizeof(VF));
        const VF limit = rho0 + reach;
        const MF beyond = LF::gt(d2, limit * limit);
        const int lanes = num_capsules - base < kLanes ? num_capsules - base : kLanes;
        const unsigned needed = (~static_cast<unsigned>(LF::bits(beyond)) | all) & ((1u << lanes) - 1u);
        const int idx0 = j * num_capsules + base;
        const std::uint64_t bytes = detail::kCullByteTable[needed & 0xFFu];  // these lanes' flags
        std::memcpy(flags + idx0, &bytes, static_cast<std::size_t>(lanes));
        listed = detail::cull_append(list, listed, idx0, needed);
      }
    }
    return listed;
  }

  /// The smallest of bound(d, reach, radii) over the pairs (or, with kSkipEvaluated, over the pairs
  /// not evaluated) in single-precision lanes, d = sqrt(d2) and reach from pass (2), radii = both
  /// radii; NumTraits<float>::highest() when there is none. Padding lanes (capsules beyond the
  /// last) never count.
  template <bool kSkipEvaluated, typename Bound>
  RLFD_ESF_INLINE Scalar smallest_over_pairs_lanes(int num_obstacles, const Bound& bound) const noexcept {
    using LF = detail::EsfLanes<float>;
    using VF = typename LF::V;
    using MF = typename LF::M;
    constexpr int kLanes = LF::N;
    const VF highest = detail::cull_splat<VF>(Eigen::NumTraits<float>::highest());
    const VF lane = LF::gather([&](int l) { return static_cast<float>(l); });
    VF best = highest;
    for (int j = 0; j < num_obstacles; ++j) {
      const VF radius_o = detail::cull_splat<VF>(frad_o_[static_cast<std::size_t>(j)]);
      for (int base = 0; base < num_capsules; base += kLanes) {
        const std::size_t bi = bound_index(base, j);
        const VF d = detail::cull_sqrt(load_floats(&pair_d2f_[bi]));
        const VF reach = load_floats(&pair_reachf_[bi]);
        const VF radii = load_floats(&frad_c_[static_cast<std::size_t>(base)]) + radius_o;
        MF counts = LF::lt(lane, detail::cull_splat<VF>(static_cast<float>(num_capsules - base)));
        if constexpr (kSkipEvaluated) {
          std::uint64_t flag_bytes = 0;
          const int lanes = num_capsules - base < kLanes ? num_capsules - base : kLanes;
          std::memcpy(&flag_bytes, pair_evaluated_.data() + j * num_capsules + base, static_cast<std::size_t>(lanes));
          const unsigned flagged = detail::cull_byte_bits(flag_bytes);
          counts = counts & LF::gather_mask([&](int l) { return ((flagged >> l) & 1u) == 0u; });
        }
        best = LF::vmin(best, LF::sel(counts, bound(d, reach, radii), highest));
      }
    }
    float m = best[0];
    for (int l = 1; l < kLanes; ++l) m = best[l] < m ? best[l] : m;
    return static_cast<Scalar>(m);
  }

  /// Pass (4) when nothing is within ρ0 and nothing was evaluated: the smallest certified upper
  /// bound of a pair's ESF,
  /// ESF <= ESF(s_near) <= d_seg − radii + alpha max|v_O − v_P| <= sqrt(d2) + reach − 2 radii (1 − 2^-16)
  /// (reach = radii + alpha (max|v_P| + |v_O|) inflated by kCullSlack, which also covers
  /// d_seg − sqrt(d2)), rounded up by kCullSlack times the magnitudes involved.
  Scalar smallest_upper_bound_lanes(int num_obstacles) const noexcept {
    using VF = typename detail::EsfLanes<float>::V;
    using detail::kCullSlack;
    const VF two_down = detail::cull_splat<VF>(2.0f * (1.0f - kCullSlack)), two = detail::cull_splat<VF>(2.0f),
             slack = detail::cull_splat<VF>(kCullSlack);
    return smallest_over_pairs_lanes<false>(num_obstacles, [&](const VF& d, const VF& reach, const VF& radii) RLFD_ESF_LAMBDA_INLINE {
      return (d + reach - two_down * radii) + slack * (d + reach + two * radii);
    });
  }

  /// Before pass (4), with a finite esf_min_horizon: the smallest certified lower bound
  /// sqrt(d2) − reach of a pair's ESF (rounded down by kCullSlack times the magnitudes) over every
  /// pair, or with `skip_evaluated` over the pairs not evaluated; NumTraits<float>::highest() when
  /// there is none.
  Scalar smallest_lower_bound_lanes(int num_obstacles, bool skip_evaluated) const noexcept {
    using VF = typename detail::EsfLanes<float>::V;
    const VF slack = detail::cull_splat<VF>(detail::kCullSlack);
    const auto lower = [&](const VF& d, const VF& reach, const VF&) RLFD_ESF_LAMBDA_INLINE {
      return (d - reach) - slack * (d + reach);
    };
    return skip_evaluated ? smallest_over_pairs_lanes<true>(num_obstacles, lower)
                          : smallest_over_pairs_lanes<false>(num_obstacles, lower);
  }

  /// Pass (4): appends to eval_list_ (from `listed` on) every pair not yet evaluated whose lower
  /// bound sqrt(d2) − reach is below `best` (rounded up); returns the new count.
  int select_below_lanes(int num_obstacles, const Scalar& best, int listed) noexcept {
    using LF = detail::EsfLanes<float>;
    using VF = typename LF::V;
    using MF = typename LF::M;
    constexpr int kLanes = LF::N;
    float best_up = static_cast<float>(best);
    best_up += (best_up < 0.0f ? -best_up : best_up) * detail::kCullSlack + 1e-30f;
    const VF vbest = detail::cull_splat<VF>(best_up), zero = detail::cull_splat<VF>(0.0f);
    unsigned char* const flags = pair_evaluated_.data();
    int* const list = eval_list_.data();
    const bool fresh = listed == 0;
    for (int j = 0; j < num_obstacles; ++j) {
      for (int base = 0; base < num_capsules; base += kLanes) {
        const std::size_t bi = bound_index(base, j);
        const VF d2 = load_floats(&pair_d2f_[bi]);
        const VF reach = vbest + load_floats(&pair_reachf_[bi]);
        const MF below = LF::gt(reach, zero) & LF::lt(d2, reach * reach);
        const unsigned bits = static_cast<unsigned>(LF::bits(below));
        const int lanes = num_capsules - base < kLanes ? num_capsules - base : kLanes;
        const int idx0 = j * num_capsules + base;
        // The lanes not yet flagged, flagged and listed branch-free as in bound_and_select_lanes
        // (a branch on "any lane below" mispredicts: which rows have one is random). With nothing
        // listed before (the clear-scene pass) no lane is flagged.
        std::uint64_t flag_bytes = 0;
        std::memcpy(&flag_bytes, flags + idx0, static_cast<std::size_t>(lanes));
        const unsigned take = bits & ~(fresh ? 0u : detail::cull_byte_bits(flag_bytes)) & ((1u << lanes) - 1u);
        flag_bytes |= detail::kCullByteTable[take];
        std::memcpy(flags + idx0, &flag_bytes, static_cast<std::size_t>(lanes));
        listed = detail::cull_append(list, listed, idx0, take);
      }
    }
    return listed;
  }

  /// Pass (3): the exact link ESF (safety/esf_batch.hpp) of the listed pairs eval_list_[begin, end),
  /// N pairs per batch (the last batch padded by repeating its last pair), the results kept in the
  /// lanes of batches_; Δp_S of each pair within ρ0 accumulated per capsule from them (Eq. (12)), in list
  /// order; ESF_min offered to `closest`. Lanes the fast kernel does not certify run the scalar
  /// kernel (link_esf_into) on the same capsule data.
  void evaluate_pairs_lanes(const Obstacle<Scalar>* obstacles, int begin, int end, Closest& closest, int& active,
                            bool& invalid) noexcept {
    using L = detail::EsfLanes<Scalar>;
    using V = typename L::V;
    using M = typename L::M;
    constexpr int kLanes = L::N;
    const V zero = L::splat(Scalar(0)), rho0 = L::splat(params_.rho0), eta = L::splat(params_.eta);
    const Scalar alpha = params_.alpha;
    V best = L::splat(Eigen::NumTraits<Scalar>::highest());
    V best_position = L::splat(Scalar(-1));
    const V iota = L::gather([](int l) { return Scalar(l); });
    int* const slots = pair_slot_.data();
    unsigned char* const statuses = slot_status_.data();
    const int first_batch = batches_used_;
    // Loop 1: the kernel, batch by batch (a tight loop: the results go straight to batches_).
    const auto gather = [&](int k, detail::EsfBatchCapsules<Scalar>& caps,
                             detail::EsfBatchObstacles<Scalar>& obs) RLFD_ESF_LAMBDA_INLINE {
      const int left = end - k;
      int cap[kLanes];
      const Obstacle<Scalar>* ob[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        const int idx = eval_list_[static_cast<std::size_t>(l < left ? k + l : end - 1)];  // pad: repeat the last
        cap[l] = idx % num_capsules;
        ob[l] = obstacles + idx / num_capsules;
      }
      const auto lane = [&](const auto& array) {
        return L::gather([&](int l) { return array[static_cast<std::size_t>(cap[l])]; });
      };
      caps.ax = lane(cax_), caps.ay = lane(cay_), caps.az = lane(caz_);
      caps.ux = lane(cux_), caps.uy = lane(cuy_), caps.uz = lane(cuz_);
      caps.cx = lane(ccx_), caps.cy = lane(ccy_), caps.cz = lane(ccz_);
      caps.vax = lane(cvx_), caps.vay = lane(cvy_), caps.vaz = lane(cvz_);
      caps.length = lane(clength_);
      caps.radius = lane(cap_radius_);
      caps.valid = L::mask(true);  // an invalid capsule fails the evaluation before any pair
      obs = detail::esf_batch_gather_obstacles<Scalar>(ob);  // 16-byte pieces with AVX
    };
    for (int k = begin; k < end; k += kLanes) {
      // The results stay in their lanes: the next batch of batches_, slot batch * N + l.
      // (link_esf_batch_lanes2, two batches interleaved, measured slower here: more spills.)
      detail::EsfBatchCapsules<Scalar> caps;
      detail::EsfBatchObstacles<Scalar> obs;
      gather(k, caps, obs);
      detail::link_esf_batch_lanes<Scalar>(caps, obs, alpha, batches_[static_cast<std::size_t>(batches_used_++)]);
    }
    // Loop 2: per batch, the uncertified lanes by the scalar kernel, Δp_S, the statuses, ESF_min.
    for (int k = begin, batch = first_batch; k < end; k += kLanes, ++batch) {
      const int left = end - k;
      detail::EsfBatchResult<Scalar>& r = batches_[static_cast<std::size_t>(batch)];
      // Δp_S = η (ρ0 − ESF)² ∂ESF/∂x where ESF <= ρ0 (Eq. (12)), and S × Δp_S, in the lanes.
      const M act = L::ge(rho0, r.esf);  // ESF <= ρ0
      const V gap = rho0 - r.esf;
      const V w = eta * gap * gap;
      const V dpx = L::sel(act, w * r.gx, zero), dpy = L::sel(act, w * r.gy, zero), dpz = L::sel(act, w * r.gz, zero);
      const V mx = r.py * dpz - r.pz * dpy, my = r.pz * dpx - r.px * dpz, mz = r.px * dpy - r.py * dpx;
      // ESF_min per lane by list position (within one call the list is in increasing pair index,
      // so the first of equal values is the smallest index); padding lanes do not count.
      const V position = L::splat(Scalar(k)) + iota;
      const M lane_ok = L::lt(iota, L::splat(Scalar(left)));
      const M take = lane_ok & ~r.special & L::lt(r.esf, best);
      best = L::sel(take, r.esf, best);
      best_position = L::sel(take, position, best_position);
      // The lanes by masks (branch-free for the common batch): the slots, in decreasing lane order
      // so that a padding lane (a repeat of the last pair) never overrides the pair's own slot; the
      // statuses of the whole batch from the penetration mask (kPenetration = 1, kOk = 0), the special
      // lanes' overwritten below; the count of active lanes.
      static_assert(static_cast<int>(EsfStatus::kOk) == 0 && static_cast<int>(EsfStatus::kPenetration) == 1,
                    "the batch's statuses are stored as the bytes of its penetration mask");
      const unsigned real = left >= kLanes ? (1u << kLanes) - 1u : (1u << left) - 1u;
      const unsigned special = static_cast<unsigned>(L::bits(r.special)) & real;
      const unsigned active_lanes = static_cast<unsigned>(L::bits(act)) & real & ~special;
      for (int l = kLanes - 1; l >= 0; --l)
        slots[eval_list_[static_cast<std::size_t>(k + (l < left ? l : left - 1))]] = batch * kLanes + l;
      const std::uint64_t status_bytes = detail::kCullByteTable[static_cast<unsigned>(L::bits(r.penetration)) & 0xFFu];
      std::memcpy(statuses + static_cast<std::size_t>(batch) * kLanes, &status_bytes, static_cast<std::size_t>(kLanes));
      active += __builtin_popcount(active_lanes);
      // Δp_S of the active lanes into their frames' sums and the special lanes by the scalar kernel,
      // in lane order (the sums' rounding then depends only on the list's order); none of either in
      // most batches of a clear or sparse scene.
      if ((active_lanes | special) == 0u) continue;
      const FrameSums sums(dpx, dpy, dpz, mx, my, mz);
      const unsigned pending = active_lanes | special;  // the lanes with work left
      L::each([&](int l) RLFD_ESF_LAMBDA_INLINE {  // (unrolled: in a busy scene most lanes are active)
        if (((pending >> l) & 1u) == 0u) return;
        const int idx = eval_list_[static_cast<std::size_t>(k + l)];
        const int c = static_cast<int>(static_cast<unsigned>(idx) % static_cast<unsigned>(num_capsules));
        if (((special >> l) & 1u) != 0u) {  // rare: the scalar kernel, its result put in the lane
          const int slot = batch * kLanes + l;
          LinkEsf<Scalar> out;
          detail::link_esf_into(axis(c), obstacles[idx / num_capsules], alpha, out);
          store_lane(r, l, out);
          statuses[slot] = static_cast<unsigned char>(out.status);
          invalid = invalid || out.status == EsfStatus::kInvalidInput;
          accumulate_pair(c, out, active);
          closest.offer(out.esf, idx);
          return;
        }
        sums.add_lane(l, frame_acc_[static_cast<std::size_t>(cap_frame_[static_cast<std::size_t>(c)])].data());
      });
    }
    L::each([&](int l) RLFD_ESF_LAMBDA_INLINE {
      if (L::get(best_position, l) >= Scalar(0))
        closest.offer(L::get(best, l), eval_list_[static_cast<std::size_t>(L::get(best_position, l))]);
    });
  }

  /// One batch's Δp_S and S × Δp_S by lane, for adding to the frames' sums (frame_acc_ rows: force,
  /// moment). With AVX and double lanes, the six vectors are transposed once (unpack, no lane
  /// crossing) into three pairs per lane, so that a lane adds with three 2-wide additions instead
  /// of six extracts and scalar additions; the sums are the same, lane by lane in the same order.
  struct FrameSums {
    using V = typename detail::EsfLanes<Scalar>::V;
#if defined(__AVX__)
    static constexpr bool kPairs = std::is_same<Scalar, double>::value && detail::EsfLanes<Scalar>::N == 4;
#else
    static constexpr bool kPairs = false;
#endif
    RLFD_ESF_INLINE FrameSums(const V& fx, const V& fy, const V& fz, const V& mx, const V& my, const V& mz) noexcept
        : fx_(fx), fy_(fy), fz_(fz), mx_(mx), my_(my), mz_(mz) {
#if defined(__AVX__)
      if constexpr (kPairs) {
        // unpacklo: lanes 0 (low half) and 2 (high half); unpackhi: lanes 1 and 3.
        const __m256d xy0 = _mm256_unpacklo_pd((__m256d)fx, (__m256d)fy), xy1 = _mm256_unpackhi_pd((__m256d)fx, (__m256d)fy);
        const __m256d zm0 = _mm256_unpacklo_pd((__m256d)fz, (__m256d)mx), zm1 = _mm256_unpackhi_pd((__m256d)fz, (__m256d)mx);
        const __m256d mm0 = _mm256_unpacklo_pd((__m256d)my, (__m256d)mz), mm1 = _mm256_unpackhi_pd((__m256d)my, (__m256d)mz);
        pair_[0][0] = _mm256_castpd256_pd128(xy0), pair_[0][1] = _mm256_castpd256_pd128(zm0), pair_[0][2] = _mm256_castpd256_pd128(mm0);
        pair_[1][0] = _mm256_castpd256_pd128(xy1), pair_[1][1] = _mm256_castpd256_pd128(zm1), pair_[1][2] = _mm256_castpd256_pd128(mm1);
        pair_[2][0] = _mm256_extractf128_pd(xy0, 1), pair_[2][1] = _mm256_extractf128_pd(zm0, 1), pair_[2][2] = _mm256_extractf128_pd(mm0, 1);
        pair_[3][0] = _mm256_extractf128_pd(xy1, 1), pair_[3][1] = _mm256_extractf128_pd(zm1, 1), pair_[3][2] = _mm256_extractf128_pd(mm1, 1);
      }
#endif
    }
    /// acc[0..5] += (force, moment) of lane l.
    RLFD_ESF_INLINE void add_lane(int l, Scalar* acc) const noexcept {
#if defined(__AVX__)
      if constexpr (kPairs) {
        for (int i = 0; i < 3; ++i)
          _mm_storeu_pd(reinterpret_cast<double*>(acc) + 2 * i,
                        _mm_add_pd(_mm_loadu_pd(reinterpret_cast<const double*>(acc) + 2 * i), pair_[l][i]));
        return;
      }
#endif
      acc[0] += fx_[l], acc[1] += fy_[l], acc[2] += fz_[l];
      acc[3] += mx_[l], acc[4] += my_[l], acc[5] += mz_[l];
    }

   private:
    V fx_, fy_, fz_, mx_, my_, mz_;
#if defined(__AVX__)
    __m128d pair_[4][3];
#endif
  };

  /// A scalar-kernel result written into lane l of a batch result.
  static void store_lane(detail::EsfBatchResult<Scalar>& r, int l, const LinkEsf<Scalar>& e) noexcept {
    r.esf[l] = e.esf;
    r.s[l] = e.s;
    r.px[l] = e.point.x(), r.py[l] = e.point.y(), r.pz[l] = e.point.z();
    r.pvx[l] = e.point_velocity.x(), r.pvy[l] = e.point_velocity.y(), r.pvz[l] = e.point_velocity.z();
    r.gx[l] = e.gradient.x(), r.gy[l] = e.gradient.y(), r.gz[l] = e.gradient.z();
    r.distance[l] = e.distance;
  }

  // ---------------------------------------------------------------------------------------------
  // Scalar passes (scalars without SIMD lanes)

  /// evaluate() for other scalars: the same passes, pair by pair, in Scalar precision.
  AvoidanceStatus evaluate_scalar(const Chain& chain, const Data& data, const Obstacle<Scalar>* obstacles,
                                  int num_obstacles) noexcept {
    using std::sqrt;
    constexpr std::size_t kCaps = static_cast<std::size_t>(num_capsules);
    Scalar check = Scalar(0);
    for (std::size_t ci = 0; ci < kCaps; ++ci) {
      // a = o_k + R_k p0, b = o_k + R_k p1 (what chain.capsule_segment computes, from the same
      // Model::capsules), and v_a = v_k + w_k x (a - o_k), Eq. (5).
      const auto k = static_cast<std::size_t>(cap_frame_[ci]);
      const Matrix3& R = data.R[k];
      const Vector3& o = data.p[k];
      const Vector3 a = o + R * cap_p0_[ci];
      const Vector3 b = o + R * cap_p1_[ci];
      const Vector3& w = data.w[k];
      const Vector3 va = data.v[k] + w.cross(a - o);
      cax_[ci] = a.x(), cay_[ci] = a.y(), caz_[ci] = a.z();
      cwx_[ci] = w.x(), cwy_[ci] = w.y(), cwz_[ci] = w.z();
      cvx_[ci] = va.x(), cvy_[ci] = va.y(), cvz_[ci] = va.z();
      // The prepared axis (prepare_capsule) and the capsule's reach for the culling bound: for
      // the axis point P(s), |v_O - v_P| <= |v_O| + max(|v_a|, |v_b|) (v_P is affine in s).
      MovingCapsule<Scalar> cap;
      cap.a = a;
      cap.b = b;
      cap.radius = cap_radius_[ci];
      cap.velocity_a = va;
      cap.omega = w;
      const CapsuleAxis<Scalar> ax = prepare_capsule(cap);
      cux_[ci] = ax.u.x(), cuy_[ci] = ax.u.y(), cuz_[ci] = ax.u.z();
      ccx_[ci] = ax.c.x(), ccy_[ci] = ax.c.y(), ccz_[ci] = ax.c.z();
      clength_[ci] = ax.length;
      cvalid_[ci] = ax.valid ? Scalar(1) : Scalar(0);
      const Vector3 vb = va + w.cross(b - a);
      const Scalar va2 = va.squaredNorm(), vb2 = vb.squaredNorm();
      capsule_reach_[ci] = cap_radius_[ci] + params_.alpha * sqrt(va2 < vb2 ? vb2 : va2);
      if (!ax.valid) check = Eigen::NumTraits<Scalar>::quiet_NaN();
      check += capsule_reach_[ci] + a.sum() + b.sum();
    }
    for (int j = 0; j < num_obstacles; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const Obstacle<Scalar>& o = obstacles[j];
      ox_[jj] = o.center.x();
      oy_[jj] = o.center.y();
      oz_[jj] = o.center.z();
      obstacle_reach_[jj] = o.radius + params_.alpha * sqrt(o.velocity.squaredNorm());
      check += obstacle_reach_[jj] + o.center.sum() + o.radius;
      if (!(o.radius >= Scalar(0))) check = Eigen::NumTraits<Scalar>::quiet_NaN();
    }
    if (!detail::esf_is_finite(check)) return fail(AvoidanceStatus::kInvalidInput);
    // (frame_acc_ is zero between evaluations: finish() and fail() clear it)

    // Pass (2): the certified lower bound d_seg − (reach_c + reach_o) of every pair, and the list.
    const Scalar rho0 = params_.rho0;
    const Scalar slack = Scalar(64) * Eigen::NumTraits<Scalar>::epsilon();
    const Scalar one_slack = Scalar(1) + slack;
    int evaluated = 0;
    for (int j = 0; j < num_obstacles; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      for (std::size_t c = 0; c < kCaps; ++c) {
        const Scalar rx = ox_[jj] - cax_[c], ry = oy_[jj] - cay_[c], rz = oz_[jj] - caz_[c];
        const Scalar ux = cux_[c], uy = cuy_[c], uz = cuz_[c], length = clength_[c];
        const Scalar sigma = rx * ux + ry * uy + rz * uz;
        const Scalar t = detail::esf_min(detail::esf_max(sigma, Scalar(0)), length);
        const Scalar px = rx - t * ux, py = ry - t * uy, pz = rz - t * uz;
        const Scalar r2 = rx * rx + ry * ry + rz * rz;
        // d2: a certified lower bound of d_seg^2, the computed value less its rounding error (a
        // few eps of |r|^2 + L^2), so that rounding can never cull a pair wrongly.
        const std::size_t bi = bound_index(static_cast<int>(c), j);
        pair_d2_[bi] = (px * px + py * py + pz * pz) - slack * (Scalar(1) + r2 + length * length);
        pair_bound_[bi] = (capsule_reach_[c] + obstacle_reach_[jj]) * one_slack;
        const Scalar limit = (rho0 + pair_bound_[bi]) * one_slack;
        const bool needed = params_.exact_all_pairs || !(pair_d2_[bi] > limit * limit);
        const int idx = j * num_capsules + static_cast<int>(c);
        pair_evaluated_[static_cast<std::size_t>(idx)] = static_cast<unsigned char>(needed);
        if (needed) eval_list_[static_cast<std::size_t>(evaluated++)] = idx;
      }
    }
    // Pass (3): the listed pairs.
    Closest closest;
    int active = 0;
    bool invalid = false;
    const auto evaluate_pair = [&](int idx) {
      const int c = idx % num_capsules;
      LinkEsf<Scalar>& e = pairs_[static_cast<std::size_t>(idx)];
      detail::link_esf_into(axis(c), obstacles[idx / num_capsules], params_.alpha, e);
      invalid = invalid || e.status == EsfStatus::kInvalidInput;
      accumulate_pair(c, e, active);
      closest.offer(e.esf, idx);
    };
    for (int k = 0; k < evaluated; ++k) evaluate_pair(eval_list_[static_cast<std::size_t>(k)]);
    // Pass (4), only when nothing is within ρ0: branch and bound among the skipped pairs (a pair
    // can only beat the running minimum when d_seg − bound does) — not when every skipped pair's
    // certified lower bound (rounded down) is beyond the horizon.
    if (num_obstacles > 0 && !(closest.index >= 0 && closest.esf <= rho0)) {
      if (params_.esf_min_horizon < Eigen::NumTraits<Scalar>::infinity()) {
        Scalar lower = Eigen::NumTraits<Scalar>::highest();
        for (int j = 0; j < num_obstacles; ++j)
          for (int c = 0; c < num_capsules; ++c) {
            if (pair_evaluated_[pair_index(c, j)]) continue;
            const std::size_t bi = bound_index(c, j);
            const Scalar d = sqrt(detail::esf_max(pair_d2_[bi], Scalar(0)));
            const Scalar l = (d - pair_bound_[bi]) - slack * (d + pair_bound_[bi]);
            lower = detail::esf_min(l, lower);
          }
        if (lower > horizon() && !(closest.index >= 0 && closest.esf <= lower)) {
          if (invalid) return fail(AvoidanceStatus::kInvalidInput);
          return finish(chain, data, active, evaluated, -1, &lower);
        }
      }
      if (closest.index < 0) {  // seed with the pair of smallest bounded margin
        int seed = 0;
        Scalar margin_best = Scalar(0);
        for (int j = 0; j < num_obstacles; ++j)
          for (int c = 0; c < num_capsules; ++c) {
            const std::size_t bi = bound_index(c, j);
            const Scalar margin = pair_d2_[bi] - pair_bound_[bi] * pair_bound_[bi];
            if ((j == 0 && c == 0) || margin < margin_best) margin_best = margin, seed = j * num_capsules + c;
          }
        pair_evaluated_[static_cast<std::size_t>(seed)] = 1;
        eval_list_[static_cast<std::size_t>(evaluated++)] = seed;
        evaluate_pair(seed);
      }
      for (int j = 0; j < num_obstacles; ++j)
        for (int c = 0; c < num_capsules; ++c) {
          const std::size_t idx = pair_index(c, j);
          if (pair_evaluated_[idx]) continue;
          // lower bound < best  <=>  d_seg < best + bound (pair_d2_ is a lower bound of d_seg^2)
          const std::size_t bi = bound_index(c, j);
          const Scalar reach = (closest.esf + pair_bound_[bi]) * one_slack;
          if (!(reach > Scalar(0)) || !(pair_d2_[bi] < reach * reach)) continue;
          pair_evaluated_[idx] = 1;
          eval_list_[static_cast<std::size_t>(evaluated++)] = static_cast<int>(idx);
          evaluate_pair(static_cast<int>(idx));
        }
    }
    if (invalid) return fail(AvoidanceStatus::kInvalidInput);
    return finish(chain, data, active, evaluated, closest.index);
  }

  // ---------------------------------------------------------------------------------------------

  /// Pass (5) and the result: Σ Δp_S and Σ S × Δp_S (about the base origin) per DH frame, F_k and
  /// M_k (accumulated by the passes (3)–(4)); column i of J_{S,v} is z_{i−1} × (S − o_{i−1}) (joint i
  /// moves frames >= i), so Σ_S J_{S,v}ᵀ Δp_S = z_{i−1} · (M_{>=i} − o_{i−1} × F_{>=i}), Eqs. (13)–(14),
  /// in one backward pass over the frames.
  /// `beyond_horizon`: not null when ESF_min was not sought (every skipped pair's certified lower
  /// bound beyond AvoidanceParams::esf_min_horizon): *beyond_horizon is reported as esf_min.
  AvoidanceStatus finish(const Chain& chain, const Data& data, int active, int evaluated, int closest_index,
                         const Scalar* beyond_horizon = nullptr) noexcept {
    if (active == 0) {
      result_.qdot0.setZero();  // no pair within rho0: exactly zero (Eq. (12))
    } else {
      // F_{>=i} and M_{>=i} in scalars, frame by frame from the tip (a fixed trip count: the
      // compiler unrolls it); a capsule on the base frame 0 moves with no joint.
      Scalar fx = Scalar(0), fy = Scalar(0), fz = Scalar(0), mx = Scalar(0), my = Scalar(0), mz = Scalar(0);
      for (int i = dof; i >= 1; --i) {
        const auto k = static_cast<std::size_t>(i);
        const Scalar* const acc = frame_acc_[k].data();
        fx += acc[0], fy += acc[1], fz += acc[2];
        mx += acc[3], my += acc[4], mz += acc[5];
        const Matrix3& R = data.R[k - 1];
        const Vector3& o = data.p[k - 1];
        // z_{i-1} . (M - o_{i-1} x F)
        const Scalar ex = mx - (o.y() * fz - o.z() * fy), ey = my - (o.z() * fx - o.x() * fz),
                     ez = mz - (o.x() * fy - o.y() * fx);
        result_.qdot0(i - 1) = params_.k_v * (R(0, 2) * ex + R(1, 2) * ey + R(2, 2) * ez);
      }
      clear_frame_sums();
    }
    result_.active_pairs = active;
    result_.evaluated_pairs = evaluated;
    if (closest_index >= 0) {
      const int c = closest_index % num_capsules, j = closest_index / num_capsules;
      result_.closest = pair_result(closest_index);
      result_.esf_min = result_.closest.esf;
      result_.closest_capsule = c;
      result_.closest_frame = chain.capsule_frame(c);
      result_.closest_obstacle = j;
    } else {
      result_.esf_min = beyond_horizon != nullptr ? *beyond_horizon : Eigen::NumTraits<Scalar>::highest();
      result_.closest_capsule = result_.closest_frame = result_.closest_obstacle = -1;
      result_.closest = LinkEsf<Scalar>();
    }
    result_.esf_min_exact = beyond_horizon == nullptr;
    if (!have_previous_) result_.esf_min_previous = result_.esf_min;
    have_previous_ = true;
    if (!detail::esf_is_finite(Scalar(result_.qdot0.sum()))) return fail(AvoidanceStatus::kInvalidInput);
    result_.status = !(result_.esf_min > Scalar(0)) ? AvoidanceStatus::kContact
                     : active > 0                   ? AvoidanceStatus::kActive
                                                    : AvoidanceStatus::kClear;
    return result_.status;
  }

  /// The per-frame sums back to zero, as every evaluation expects them (only a pair within ρ0 adds
  /// to them, and such a pair makes `active` > 0, so a clear evaluation leaves them zero).
  void clear_frame_sums() noexcept {
    for (auto& acc : frame_acc_) acc.fill(Scalar(0));
  }

  /// Safe output: no avoidance motion and ESF_min = 0, which a controller treats as a stop.
  AvoidanceStatus fail(AvoidanceStatus status) noexcept {
    clear_frame_sums();  // (an evaluation may fail after some pairs were accumulated)
    result_.qdot0.setZero();
    result_.esf_min = Scalar(0);
    result_.esf_min_exact = true;  // (the safe value 0, not a bound)
    if (!have_previous_) result_.esf_min_previous = Scalar(0);
    have_previous_ = true;
    result_.closest_capsule = result_.closest_frame = result_.closest_obstacle = -1;
    result_.closest = LinkEsf<Scalar>();
    result_.closest.status = EsfStatus::kInvalidInput;
    result_.active_pairs = 0;
    result_.evaluated_pairs = 0;
    result_.status = status;
    num_obstacles_ = 0;
    return status;
  }

  AvoidanceParams<Scalar> params_;
  int capacity_ = 0;
  int num_obstacles_ = 0;
  bool have_previous_ = false;
  Result result_;
  LinkEsf<Scalar> invalid_pair_;
  Data data_;
  std::array<int, static_cast<std::size_t>(num_capsules)> cap_frame_;
  /// Room for the per-capsule structure of arrays, rounded up to whole SIMD vectors (8 lanes).
  static constexpr std::size_t kCapsPadded = (static_cast<std::size_t>(num_capsules) + 7) / 8 * 8;
  // Constant per capsule (link frame): radius, end points, axis direction and length.
  std::array<Scalar, kCapsPadded> cap_radius_{};
  std::array<Vector3, static_cast<std::size_t>(num_capsules)> cap_p0_, cap_p1_;
  std::array<Scalar, kCapsPadded> cp0x_{}, cp0y_{}, cp0z_{}, cp1x_{}, cp1y_{}, cp1z_{};
  std::array<Scalar, kCapsPadded> cul_x_{}, cul_y_{}, cul_z_{};
  // Per cycle, structure of arrays (base frame): a, u, omega x u, L, validity, omega, v_a (the
  // SIMD passes keep L and the validity constant; b = a + L u).
  std::array<Scalar, kCapsPadded> cax_{}, cay_{}, caz_{}, cux_{}, cuy_{}, cuz_{};
  std::array<Scalar, kCapsPadded> ccx_{}, ccy_{}, ccz_{}, clength_{}, cvalid_{};
  std::array<Scalar, kCapsPadded> cwx_{}, cwy_{}, cwz_{}, cvx_{}, cvy_{}, cvz_{};
  /// Per cycle, per DH frame k (0..dof): Σ Δp_S (force, [0..2]) and Σ S × Δp_S (moment, [3..5]) of
  /// the points S on the capsules of frame k, Eq. (12); [6..7] pad a row to 8 scalars.
  std::array<std::array<Scalar, 8>, static_cast<std::size_t>(dof) + 1> frame_acc_{};
  std::vector<LinkEsf<Scalar>> pairs_;  ///< the scalar passes' pair results (pair_index order)
  // The SIMD passes' pair results, in their lanes (batches_used_ batches this cycle);
  // pair_slot_[pair index] = batch * N + lane, slot_status_[that slot] its EsfStatus.
  using BatchResult = std::conditional_t<detail::EsfSimd<Scalar>::kEnabled, detail::EsfBatchResult<Scalar>, char>;
  std::vector<BatchResult> batches_;
  std::vector<unsigned char> slot_status_;
  std::vector<int> pair_slot_;
  int batches_used_ = 0;
  std::vector<unsigned char> pair_evaluated_;
  std::vector<int> eval_list_;  ///< indices of the exactly evaluated pairs, in evaluation order
  // The single-precision culling bound of the SIMD passes: capsules (a, u, L, reach_c rounded up),
  // obstacles (centre, reach_o rounded up) and per pair (d2, reach).
  std::array<float, kCapsPadded> fax_{}, fay_{}, faz_{}, fux_{}, fuy_{}, fuz_{}, flength_{}, freach_c_{}, frad_c_{};
  std::vector<float> fox_, foy_, foz_, freach_o_, frad_o_;
  std::vector<float> pair_d2f_, pair_reachf_;
  // The culling bound of the scalar passes, in Scalar precision.
  std::array<Scalar, kCapsPadded> capsule_reach_{};
  std::vector<Scalar> pair_d2_, pair_bound_;
  std::vector<Scalar> ox_, oy_, oz_, obstacle_reach_;
};

}  // namespace rlfd
