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

/// Whole-arm avoidance for the chain SerialChain<Model, Scalar> against up to a fixed number of
/// spherical obstacles. Holds the per-cycle workspace; the chain (model) is passed to evaluate().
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
    check_argument(detail::esf_is_finite(params.alpha) && params.alpha >= Scalar(0),
                   "WholeArmAvoidance: alpha must be finite and >= 0 (got ", params.alpha, ")");
    check_argument(detail::esf_is_finite(params.rho0) && params.rho0 > Scalar(0),
                   "WholeArmAvoidance: rho0 must be finite and > 0 (got ", params.rho0, ")");
    check_argument(detail::esf_is_finite(params.eta) && params.eta >= Scalar(0),
                   "WholeArmAvoidance: eta must be finite and >= 0 (got ", params.eta, ")");
    check_argument(detail::esf_is_finite(params.k_v) && params.k_v >= Scalar(0),
                   "WholeArmAvoidance: k_v must be finite and >= 0 (got ", params.k_v, ")");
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
    }
    const auto n = static_cast<std::size_t>(obstacle_capacity);
    pairs_.resize(n * static_cast<std::size_t>(num_capsules));
    pair_evaluated_.assign(n * static_cast<std::size_t>(num_capsules), 0);
    eval_list_.assign(n * static_cast<std::size_t>(num_capsules), 0);
    pair_d2_.assign(n * kCapsPadded, Scalar(0));  // rows padded to whole SIMD vectors
    pair_bound_.assign(n * kCapsPadded, Scalar(0));
    ox_.assign(n, Scalar(0));
    oy_.assign(n, Scalar(0));
    oz_.assign(n, Scalar(0));
    obstacle_reach_.assign(n, Scalar(0));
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
    using std::sqrt;
    result_.esf_min_previous = have_previous_ ? result_.esf_min : Eigen::NumTraits<Scalar>::highest();
    if (num_obstacles < 0 || num_obstacles > capacity_ || (num_obstacles > 0 && obstacles == nullptr))
      return fail(AvoidanceStatus::kCapacityExceeded);
    num_obstacles_ = num_obstacles;

    // Capsules in the base frame with their rigid-body motion (Eq. (5): v = v_k + w_k × (x − o_k)),
    // for float and double in SIMD lanes, N capsules at a time (prepare_capsules_simd), otherwise
    // in three scalar passes: (1) the end points and velocities (per frame), (2) the axis, its
    // length and the velocity reach, (3) the prepared axes.
    constexpr std::size_t kCaps = static_cast<std::size_t>(num_capsules);
    Scalar check = Scalar(0);
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      check = prepare_capsules_simd(data);
    } else {
      for (std::size_t ci = 0; ci < kCaps; ++ci) {
        // a = o_k + R_k p0, b = o_k + R_k p1 (what chain.capsule_segment computes, from the same
        // Model::capsules), and v_a = v_k + w_k x (a - o_k), Eq. (5), in scalars.
        const auto k = static_cast<std::size_t>(cap_frame_[ci]);
        const Matrix3& R = data.R[k];
        const Vector3& o = data.p[k];
        const Vector3& p0 = cap_p0_[ci];
        const Vector3& p1 = cap_p1_[ci];
        const Scalar a0 = o.x() + (R(0, 0) * p0.x() + R(0, 1) * p0.y() + R(0, 2) * p0.z());
        const Scalar a1 = o.y() + (R(1, 0) * p0.x() + R(1, 1) * p0.y() + R(1, 2) * p0.z());
        const Scalar a2 = o.z() + (R(2, 0) * p0.x() + R(2, 1) * p0.y() + R(2, 2) * p0.z());
        const Scalar b0 = o.x() + (R(0, 0) * p1.x() + R(0, 1) * p1.y() + R(0, 2) * p1.z());
        const Scalar b1 = o.y() + (R(1, 0) * p1.x() + R(1, 1) * p1.y() + R(1, 2) * p1.z());
        const Scalar b2 = o.z() + (R(2, 0) * p1.x() + R(2, 1) * p1.y() + R(2, 2) * p1.z());
        const Vector3& w = data.w[k];
        const Scalar rx = a0 - o.x(), ry = a1 - o.y(), rz = a2 - o.z();
        const Scalar wx = w.x(), wy = w.y(), wz = w.z();
        const Scalar vax = data.v[k].x() + (wy * rz - wz * ry), vay = data.v[k].y() + (wz * rx - wx * rz),
                     vaz = data.v[k].z() + (wx * ry - wy * rx);
        cax_[ci] = a0, cay_[ci] = a1, caz_[ci] = a2;
        cbx_[ci] = b0, cby_[ci] = b1, cbz_[ci] = b2;
        cwx_[ci] = wx, cwy_[ci] = wy, cwz_[ci] = wz;
        cvx_[ci] = vax, cvy_[ci] = vay, cvz_[ci] = vaz;
      }
      {
        // detail::prepare_capsule_into's arithmetic with selects for its branches (the same
        // operations in the same order, so axis(c) is exactly prepare_capsule(capsule(c))), and the
        // per-capsule part of the certified lower bound of every pair's ESF: for the axis point
        // P(s) = a + s u, s in [0, L], |P - o| >= d_seg (the distance of o to the axis segment) and
        // |v_O - v_P| <= |v_O| + max(|v_a|, |v_b|) (v_P is affine in s, its norm convex), so
        // ESF >= d_seg - (reach_c + reach_o) with reach_c = radius + alpha max|v_P| and
        // reach_o = radius_o + alpha |v_O| (the geometric distance obeys the same bound).
        const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
        const Scalar alpha = params_.alpha;
        for (std::size_t ci = 0; ci < kCaps; ++ci) {
          const Scalar a0 = cax_[ci], a1 = cay_[ci], a2 = caz_[ci], b0 = cbx_[ci], b1 = cby_[ci], b2 = cbz_[ci];
          const Scalar v0 = cvx_[ci], v1 = cvy_[ci], v2 = cvz_[ci], ox = cwx_[ci], oy = cwy_[ci], oz = cwz_[ci];
          const Scalar radius = cap_radius_[ci];
          const Scalar chk = ((a0 + a1) + (a2 + b0)) + ((b1 + b2) + (v0 + v1)) + ((v2 + ox) + (oy + oz)) + radius;
          const bool valid = ((chk - chk) == Scalar(0)) & (radius >= Scalar(0));  // & not &&: no branch, vectorised
          const Scalar ax = b0 - a0, ay = b1 - a1, az = b2 - a2;
          const Scalar length2 = ax * ax + ay * ay + az * az;
          const Scalar scale2 = Scalar(1) + (a0 * a0 + a1 * a1 + a2 * a2) + (b0 * b0 + b1 * b1 + b2 * b2);
          const bool axis_ok = valid & (length2 > Scalar(256) * eps * eps * scale2);
          const Scalar length = sqrt(length2);
          const Scalar inv_length = length * (Scalar(1) / length2);
          const Scalar ux = ax * inv_length, uy = ay * inv_length, uz = az * inv_length;
          const Scalar zero = Scalar(0);
          cux_[ci] = axis_ok ? ux : zero;
          cuy_[ci] = axis_ok ? uy : zero;
          cuz_[ci] = axis_ok ? uz : zero;
          ccx_[ci] = axis_ok ? Scalar(oy * uz - oz * uy) : zero;  // omega x u
          ccy_[ci] = axis_ok ? Scalar(oz * ux - ox * uz) : zero;
          ccz_[ci] = axis_ok ? Scalar(ox * uy - oy * ux) : zero;
          clength_[ci] = axis_ok ? length : zero;
          cvalid_[ci] = valid ? Scalar(1) : zero;
          // v_b = v_a + omega x (b - a), from b - a directly (not via u). The bound's rounding is
          // covered by the slack of phase 1.
          const Scalar bx = v0 + (oy * az - oz * ay), by = v1 + (oz * ax - ox * az), bz = v2 + (ox * ay - oy * ax);
          const Scalar va2 = v0 * v0 + v1 * v1 + v2 * v2;
          const Scalar vb2 = bx * bx + by * by + bz * bz;
          capsule_reach_[ci] = radius + alpha * sqrt(va2 < vb2 ? vb2 : va2);
        }
    }
      for (std::size_t ci = 0; ci < kCaps; ++ci) {
        if (cvalid_[ci] == Scalar(0)) check = Eigen::NumTraits<Scalar>::quiet_NaN();
        check += capsule_reach_[ci] + (cax_[ci] + cay_[ci] + caz_[ci]) + (cbx_[ci] + cby_[ci] + cbz_[ci]);
      }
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

    // Phase 1: every pair whose lower bound does not exceed ρ0 is evaluated exactly; the others
    // have ESF > ρ0 for certain (no Δp) and keep their bound for phase 2. Pairs are stored
    // obstacle-major (index j * num_capsules + c), so that the bound of one obstacle against every
    // capsule is one fixed-length, branch-free loop over the capsules' structure of arrays, which
    // the compiler vectorises.
    const Scalar rho0 = params_.rho0;
    const Scalar slack = Scalar(64) * Eigen::NumTraits<Scalar>::epsilon();
    const Scalar one_slack = Scalar(1) + slack;
    const bool exact_all = params_.exact_all_pairs;
    int evaluated = 0;
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      evaluated = bound_and_select_simd(num_obstacles, slack, exact_all);
    } else {
      for (int j = 0; j < num_obstacles; ++j) {
        const auto jj = static_cast<std::size_t>(j);
        const Scalar ox = ox_[jj], oy = oy_[jj], oz = oz_[jj], reach_o = obstacle_reach_[jj];
        Scalar* const d2_row = pair_d2_.data() + jj * kCapsPadded;
        Scalar* const bound_row = pair_bound_.data() + jj * kCapsPadded;
        for (std::size_t c = 0; c < static_cast<std::size_t>(num_capsules); ++c) {
          const Scalar rx = ox - cax_[c], ry = oy - cay_[c], rz = oz - caz_[c];
          const Scalar ux = cux_[c], uy = cuy_[c], uz = cuz_[c], length = clength_[c];
          const Scalar sigma = rx * ux + ry * uy + rz * uz;
          const Scalar t = detail::esf_min(detail::esf_max(sigma, Scalar(0)), length);
          const Scalar px = rx - t * ux, py = ry - t * uy, pz = rz - t * uz;
          const Scalar r2 = rx * rx + ry * ry + rz * rz;
          // d2: a certified lower bound of d_seg^2, the computed value less its rounding error (a
          // few eps of |r|^2 + L^2), so that rounding can never cull a pair wrongly.
          d2_row[c] = (px * px + py * py + pz * pz) - slack * (Scalar(1) + r2 + length * length);
          bound_row[c] = (capsule_reach_[c] + reach_o) * one_slack;
        }
      }
      // The pairs to evaluate, compacted branch-free into a list (j-major order), so that selecting
      // them costs no mispredicted branch; the q̇0 pass below walks the same list.
      const int num_pairs = num_obstacles * num_capsules;
      for (int idx = 0; idx < num_pairs; ++idx) {
        const auto i = static_cast<std::size_t>(idx);
        const std::size_t bi = bound_index(idx % num_capsules, idx / num_capsules);
        const Scalar limit = (rho0 + pair_bound_[bi]) * one_slack;
        const bool needed = exact_all || !(pair_d2_[bi] > limit * limit);
        pair_evaluated_[i] = static_cast<unsigned char>(needed);
        eval_list_[static_cast<std::size_t>(evaluated)] = idx;
        evaluated += needed ? 1 : 0;
      }
    }
    bool have_best = evaluated > 0;
    evaluate_listed_pairs(obstacles, 0, evaluated);
    Scalar best = Eigen::NumTraits<Scalar>::highest();
    int best_idx = -1;
    for (int k = 0; k < evaluated; ++k) {
      const int idx = eval_list_[static_cast<std::size_t>(k)];
      const LinkEsf<Scalar>& e = pairs_[static_cast<std::size_t>(idx)];
      const bool better = best_idx < 0 || e.esf < best;
      best = better ? e.esf : best;
      best_idx = better ? idx : best_idx;
    }
    int best_c = best_idx < 0 ? -1 : best_idx % num_capsules;
    int best_j = best_idx < 0 ? -1 : best_idx / num_capsules;
    // Phase 2 (only when nothing is within ρ0): the exact minimum among the skipped pairs, by
    // branch and bound: a pair can only beat `best` when d_seg − bound < best.
    if (num_obstacles > 0 && !(have_best && best <= rho0)) {
      if (!have_best) {  // seed with the pair of smallest bounded margin
        Scalar margin_best = Scalar(0);
        for (int j = 0; j < num_obstacles; ++j) {
          for (int c = 0; c < num_capsules; ++c) {
            const std::size_t bi = bound_index(c, j);
            const Scalar margin = pair_d2_[bi] - pair_bound_[bi] * pair_bound_[bi];
            if (best_c < 0 || margin < margin_best) {
              margin_best = margin;
              best_c = c;
              best_j = j;
            }
          }
        }
        const std::size_t idx = pair_index(best_c, best_j);
        detail::link_esf_into(axis(best_c), obstacles[best_j], params_.alpha, pairs_[idx]);
        pair_evaluated_[idx] = 1;
        eval_list_[static_cast<std::size_t>(evaluated++)] = static_cast<int>(idx);
        best = pairs_[idx].esf;
        have_best = true;
      }
      for (int j = 0; j < num_obstacles; ++j) {
        for (int c = 0; c < num_capsules; ++c) {
          const std::size_t idx = pair_index(c, j);
          if (pair_evaluated_[idx]) continue;
          // lower bound < best  <=>  d_seg < best + bound (pair_d2_ is a lower bound of d_seg^2)
          const std::size_t bi = bound_index(c, j);
          const Scalar reach = (best + pair_bound_[bi]) * one_slack;
          if (!(reach > Scalar(0)) || !(pair_d2_[bi] < reach * reach)) continue;
          detail::link_esf_into(axis(c), obstacles[j], params_.alpha, pairs_[idx]);
          pair_evaluated_[idx] = 1;
          eval_list_[static_cast<std::size_t>(evaluated++)] = static_cast<int>(idx);
          if (pairs_[idx].esf < best) {
            best = pairs_[idx].esf;
            best_c = c;
            best_j = j;
          }
        }
      }
    }

    // Eqs. (12)–(14): accumulate Δp_S per DH frame as a force F and a moment M about the base
    // origin; then column i of J_{S,v} (z_{i−1} × (S − o_{i−1}), joint i moves frames >= i) gives
    // Σ_S J_{S,v}ᵀ Δp_S = z_{i−1} · (M_{>=i} − o_{i−1} × F_{>=i}) in one backward pass.
    for (auto& f : force_) f.setZero();
    for (auto& m : moment_) m.setZero();
    int active = 0;
    bool invalid = false;
    // Phase 2 appended only pairs certified > ρ0, so the active pairs are met in (j, c) order.
    for (int n = 0; n < evaluated; ++n) {
      const int idx = eval_list_[static_cast<std::size_t>(n)];
      const auto k = static_cast<std::size_t>(cap_frame_[static_cast<std::size_t>(idx % num_capsules)]);
      const LinkEsf<Scalar>& e = pairs_[static_cast<std::size_t>(idx)];
      if (e.status == EsfStatus::kInvalidInput) invalid = true;
      if (!(e.esf <= rho0)) continue;
      ++active;
      const Vector3 dp = repulsive_displacement(e.esf, e.gradient, rho0, params_.eta);
      force_[k] += dp;
      moment_[k] += e.point.cross(dp);
    }
    if (invalid) return fail(AvoidanceStatus::kInvalidInput);
    Vector3 f_sum = Vector3::Zero();
    Vector3 m_sum = Vector3::Zero();
    if (active == 0) result_.qdot0.setZero();  // no pair within rho0: exactly zero (Eq. (12))
    for (int i = active == 0 ? 0 : dof; i >= 1; --i) {
      const auto k = static_cast<std::size_t>(i);
      f_sum += force_[k];
      m_sum += moment_[k];
      const Vector3 z = data.R[k - 1].col(2);
      result_.qdot0(i - 1) = params_.k_v * z.dot(m_sum - data.p[k - 1].cross(f_sum));
    }

    result_.active_pairs = active;
    result_.evaluated_pairs = evaluated;
    if (have_best) {
      const std::size_t idx = pair_index(best_c, best_j);
      result_.esf_min = best;
      result_.closest_capsule = best_c;
      result_.closest_frame = chain.capsule_frame(best_c);
      result_.closest_obstacle = best_j;
      result_.closest = pairs_[idx];
    } else {
      result_.esf_min = Eigen::NumTraits<Scalar>::highest();
      result_.closest_capsule = result_.closest_frame = result_.closest_obstacle = -1;
      result_.closest = LinkEsf<Scalar>();
    }
    if (!have_previous_) result_.esf_min_previous = result_.esf_min;
    have_previous_ = true;
    if (!detail::esf_is_finite(Scalar(result_.qdot0.sum()))) return fail(AvoidanceStatus::kInvalidInput);
    result_.status = !(result_.esf_min > Scalar(0)) ? AvoidanceStatus::kContact
                     : active > 0                   ? AvoidanceStatus::kActive
                                                    : AvoidanceStatus::kClear;
    return result_.status;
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
  const LinkEsf<Scalar>& pair(int capsule, int obstacle) const noexcept {
    if (!valid_pair(capsule, obstacle)) return invalid_pair_;
    return pairs_[pair_index(capsule, obstacle)];
  }
  /// The capsule with its motion as used in the last evaluate() (base frame).
  // (Returned by value, assembled from the structure of arrays: evaluate() no longer stores every
  // capsule a second time, field by field, for this accessor.)
  MovingCapsule<Scalar> capsule(int c) const noexcept {
    const auto i = static_cast<std::size_t>(c < 0 ? 0 : (c >= num_capsules ? num_capsules - 1 : c));
    MovingCapsule<Scalar> cap;
    cap.a = Vector3(cax_[i], cay_[i], caz_[i]);
    cap.b = Vector3(cbx_[i], cby_[i], cbz_[i]);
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
  bool valid_pair(int capsule, int obstacle) const noexcept {
    return capsule >= 0 && capsule < num_capsules && obstacle >= 0 && obstacle < num_obstacles_;
  }
  /// The capsule passes of evaluate() in SIMD lanes (detail::EsfLanes), N capsules at a time, all
  /// in registers: the end points and velocities from the frames (gathered), then the same
  /// operations as the scalar axis pass there (and as detail::prepare_capsule_into), with selects
  /// for its branches, then the prepared axes and the capsules written out.
  /// Returns a finiteness check of the capsules (NaN or inf when one is invalid).
  Scalar prepare_capsules_simd(const Data& data) noexcept {
    using L = detail::EsfLanes<Scalar>;
    using V = typename L::V;
    using M = typename L::M;
    constexpr int kLanes = L::N;
    const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
    const V zero = L::splat(Scalar(0)), one = L::splat(Scalar(1));
    const V tiny = L::splat(Scalar(256) * eps * eps), alpha = L::splat(params_.alpha);
    const auto load = [](const auto& array, int base) {
      V v;
      std::memcpy(&v, array.data() + base, sizeof(V));
      return v;
    };
    const auto store = [](auto& array, int base, const V& v) { std::memcpy(array.data() + base, &v, sizeof(V)); };
    V check = zero;
    const V nan = L::splat(Eigen::NumTraits<Scalar>::quiet_NaN());
    for (int base = 0; base < num_capsules; base += kLanes) {
      // Frame of each lane (padding lanes repeat the last capsule's frame).
      const auto frame = [&](int l) {
        const int c = base + l < num_capsules ? base + l : num_capsules - 1;
        return static_cast<std::size_t>(cap_frame_[static_cast<std::size_t>(c)]);
      };
      const auto rot = [&](int i, int j) { return L::gather([&](int l) { return data.R[frame(l)](i, j); }); };
      const auto pos = [&](int i) { return L::gather([&](int l) { return data.p[frame(l)](i); }); };
      const auto ang = [&](int i) { return L::gather([&](int l) { return data.w[frame(l)](i); }); };
      const auto lin = [&](int i) { return L::gather([&](int l) { return data.v[frame(l)](i); }); };
      const V r00 = rot(0, 0), r01 = rot(0, 1), r02 = rot(0, 2), r10 = rot(1, 0), r11 = rot(1, 1), r12 = rot(1, 2);
      const V r20 = rot(2, 0), r21 = rot(2, 1), r22 = rot(2, 2);
      const V o0 = pos(0), o1 = pos(1), o2 = pos(2);
      const V p0x = load(cp0x_, base), p0y = load(cp0y_, base), p0z = load(cp0z_, base);
      const V p1x = load(cp1x_, base), p1y = load(cp1y_, base), p1z = load(cp1z_, base);
      // a = o_k + R_k p0, b = o_k + R_k p1, v_a = v_k + w_k x (a - o_k) (Eq. (5)), as in the scalar pass.
      const V a0 = o0 + (r00 * p0x + r01 * p0y + r02 * p0z);
      const V a1 = o1 + (r10 * p0x + r11 * p0y + r12 * p0z);
      const V a2 = o2 + (r20 * p0x + r21 * p0y + r22 * p0z);
      const V b0 = o0 + (r00 * p1x + r01 * p1y + r02 * p1z);
      const V b1 = o1 + (r10 * p1x + r11 * p1y + r12 * p1z);
      const V b2 = o2 + (r20 * p1x + r21 * p1y + r22 * p1z);
      const V ox = ang(0), oy = ang(1), oz = ang(2);
      const V rx = a0 - o0, ry = a1 - o1, rz = a2 - o2;
      const V v0 = lin(0) + (oy * rz - oz * ry), v1 = lin(1) + (oz * rx - ox * rz), v2 = lin(2) + (ox * ry - oy * rx);
      const V radius = load(cap_radius_, base);
      // The axis (prepare_capsule_into) and the velocity reach of the culling bound.
      const V chk = ((a0 + a1) + (a2 + b0)) + ((b1 + b2) + (v0 + v1)) + ((v2 + ox) + (oy + oz)) + radius;
      const M valid = L::eq(chk - chk, zero) & L::ge(radius, zero);
      const V ax = b0 - a0, ay = b1 - a1, az = b2 - a2;
      const V length2 = ax * ax + ay * ay + az * az;
      const V scale2 = one + (a0 * a0 + a1 * a1 + a2 * a2) + (b0 * b0 + b1 * b1 + b2 * b2);
      const M axis_ok = valid & L::gt(length2, tiny * scale2);
      const V len = L::vsqrt(length2);
      const V inv_length = len * (one / length2);
      const V ux = L::sel(axis_ok, ax * inv_length, zero), uy = L::sel(axis_ok, ay * inv_length, zero),
              uz = L::sel(axis_ok, az * inv_length, zero);
      const V cx = L::sel(axis_ok, oy * uz - oz * uy, zero), cy = L::sel(axis_ok, oz * ux - ox * uz, zero),
              cz = L::sel(axis_ok, ox * uy - oy * ux, zero);  // omega x u
      const V length = L::sel(axis_ok, len, zero);
      const V bx = v0 + (oy * az - oz * ay), by = v1 + (oz * ax - ox * az), bz = v2 + (ox * ay - oy * ax);
      const V va2 = v0 * v0 + v1 * v1 + v2 * v2;
      const V vb2 = bx * bx + by * by + bz * bz;
      const V reach = radius + alpha * L::vsqrt(L::sel(L::lt(va2, vb2), vb2, va2));
      store(cax_, base, a0);
      store(cay_, base, a1);
      store(caz_, base, a2);
      store(cbx_, base, b0);
      store(cby_, base, b1);
      store(cbz_, base, b2);
      store(cux_, base, ux);
      store(cuy_, base, uy);
      store(cuz_, base, uz);
      store(ccx_, base, cx);
      store(ccy_, base, cy);
      store(ccz_, base, cz);
      store(clength_, base, length);
      store(capsule_reach_, base, reach);
      store(cvalid_, base, L::sel(valid, one, zero));
      store(cwx_, base, ox);
      store(cwy_, base, oy);
      store(cwz_, base, oz);
      store(cvx_, base, v0);
      store(cvy_, base, v1);
      store(cvz_, base, v2);
      check = check + L::sel(valid, reach + ((a0 + a1) + a2) + ((b0 + b1) + b2), nan);
    }
    Scalar sum = Scalar(0);
    for (int l = 0; l < kLanes; ++l) sum += check[l];
    return sum;
  }
  /// Index of the pair (c, j) in pair_d2_ / pair_bound_ (rows padded to whole SIMD vectors).
  std::size_t bound_index(int capsule, int obstacle) const noexcept {
    return static_cast<std::size_t>(obstacle) * kCapsPadded + static_cast<std::size_t>(capsule);
  }
  /// Phase 1 of evaluate() in SIMD lanes: the certified lower bound of every pair (the scalar
  /// loop's formulas, lane by lane), stored for phase 2, and the pairs that need the exact ESF
  /// compacted into eval_list_ straight from the vector registers (a scalar reload of values just
  /// stored as vectors would stall store-to-load forwarding). Returns the number of listed pairs.
  int bound_and_select_simd(int num_obstacles, Scalar slack, bool exact_all) noexcept {
    using L = detail::EsfLanes<Scalar>;
    using V = typename L::V;
    using M = typename L::M;
    constexpr int kLanes = L::N;
    const auto load = [](const auto& array, int base) {
      V v;
      std::memcpy(&v, array.data() + base, sizeof(V));
      return v;
    };
    const V zero = L::splat(Scalar(0)), one = L::splat(Scalar(1)), vslack = L::splat(slack);
    const V one_slack = L::splat(Scalar(1) + slack), rho0 = L::splat(params_.rho0);
    const M all = L::mask(exact_all);
    int evaluated = 0;
    for (int j = 0; j < num_obstacles; ++j) {
      const auto jj = static_cast<std::size_t>(j);
      const V ox = L::splat(ox_[jj]), oy = L::splat(oy_[jj]), oz = L::splat(oz_[jj]);
      const V reach_o = L::splat(obstacle_reach_[jj]);
      for (int base = 0; base < num_capsules; base += kLanes) {
        const V rx = ox - load(cax_, base), ry = oy - load(cay_, base), rz = oz - load(caz_, base);
        const V ux = load(cux_, base), uy = load(cuy_, base), uz = load(cuz_, base), length = load(clength_, base);
        const V sigma = rx * ux + ry * uy + rz * uz;
        const V t = L::vmin(L::vmax(sigma, zero), length);
        const V px = rx - t * ux, py = ry - t * uy, pz = rz - t * uz;
        const V r2 = rx * rx + ry * ry + rz * rz;
        const V d2 = (px * px + py * py + pz * pz) - vslack * (one + r2 + length * length);
        const V bound = (load(capsule_reach_, base) + reach_o) * one_slack;
        std::memcpy(pair_d2_.data() + bound_index(base, j), &d2, sizeof(V));
        std::memcpy(pair_bound_.data() + bound_index(base, j), &bound, sizeof(V));
        const V limit = (rho0 + bound) * one_slack;
        const M needed = all | ~L::gt(d2, limit * limit);
        L::each([&](int l) RLFD_ESF_LAMBDA_INLINE {
          if (base + l >= num_capsules) return;
          const int idx = j * num_capsules + base + l;
          const bool take = needed[l] != 0;
          pair_evaluated_[static_cast<std::size_t>(idx)] = static_cast<unsigned char>(take);
          eval_list_[static_cast<std::size_t>(evaluated)] = idx;
          evaluated += take ? 1 : 0;
        });
      }
    }
    return evaluated;
  }
  /// Capsule c prepared (exactly prepare_capsule(capsule(c))), assembled from the structure of arrays.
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
  /// The exact link ESF of the listed pairs eval_list_[begin, end) into pairs_: whole batches in
  /// SIMD lanes (esf_batch.hpp, the same results as link_esf), a short tail pair by pair when
  /// padding a batch would cost more than the scalar kernel.
  void evaluate_listed_pairs(const Obstacle<Scalar>* obstacles, int begin, int end) noexcept {
    int k = begin;
    if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
      constexpr int kLanes = detail::EsfLanes<Scalar>::N;
      for (; k < end; k += kLanes) {
        const int left = end - k;
        if (left < kLanes && left * 5 < kLanes * 4) break;  // a short tail: scalar kernel
        using L = detail::EsfLanes<Scalar>;
        int cap[kLanes];
        const Obstacle<Scalar>* ob[kLanes];
        LinkEsf<Scalar>* res[kLanes];
        for (int l = 0; l < kLanes; ++l) {
          const int idx = eval_list_[static_cast<std::size_t>(l < left ? k + l : end - 1)];  // pad: repeat the last
          cap[l] = idx % num_capsules;
          ob[l] = obstacles + idx / num_capsules;
          res[l] = &pairs_[static_cast<std::size_t>(idx)];
        }
        // The capsules straight from the structure of arrays (no CapsuleAxis is stored).
        const auto lane = [&](const auto& array) {
          return L::gather([&](int l) { return array[static_cast<std::size_t>(cap[l])]; });
        };
        detail::EsfBatchCapsules<Scalar> caps;
        caps.ax = lane(cax_), caps.ay = lane(cay_), caps.az = lane(caz_);
        caps.ux = lane(cux_), caps.uy = lane(cuy_), caps.uz = lane(cuz_);
        caps.cx = lane(ccx_), caps.cy = lane(ccy_), caps.cz = lane(ccz_);
        caps.vax = lane(cvx_), caps.vay = lane(cvy_), caps.vaz = lane(cvz_);
        caps.length = lane(clength_);
        caps.radius = lane(cap_radius_);
        caps.valid = L::gt(lane(cvalid_), L::splat(Scalar(0)));
        detail::link_esf_batch_core<Scalar>(caps, ob, params_.alpha, res, [&](int l) {
          detail::link_esf_into(axis(cap[l]), *ob[l], params_.alpha, *res[l]);
        });
      }
    }
    for (; k < end; ++k) {
      const int idx = eval_list_[static_cast<std::size_t>(k)];
      detail::link_esf_into(axis(idx % num_capsules), obstacles[idx / num_capsules], params_.alpha,
                            pairs_[static_cast<std::size_t>(idx)]);
    }
  }
  std::size_t pair_index(int capsule, int obstacle) const noexcept {
    return static_cast<std::size_t>(obstacle) * static_cast<std::size_t>(num_capsules) +
           static_cast<std::size_t>(capsule);
  }
  /// Safe output: no avoidance motion and ESF_min = 0, which a controller treats as a stop.
  AvoidanceStatus fail(AvoidanceStatus status) noexcept {
    result_.qdot0.setZero();
    result_.esf_min = Scalar(0);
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
  std::array<Scalar, kCapsPadded> cap_radius_{};
  std::array<Vector3, static_cast<std::size_t>(num_capsules)> cap_p0_, cap_p1_;
  // Per-capsule terms of the culling bound, structure of arrays (axis start, direction, length).
  std::array<Scalar, kCapsPadded> capsule_reach_{};
  std::array<Scalar, kCapsPadded> cax_{}, cay_{}, caz_{}, cux_{}, cuy_{}, cuz_{}, clength_{};
  // The capsules' end b, angular velocity, v_a, omega x u and validity (structure of arrays).
  std::array<Scalar, kCapsPadded> cbx_{}, cby_{}, cbz_{}, cwx_{}, cwy_{}, cwz_{}, cvx_{}, cvy_{}, cvz_{};
  std::array<Scalar, kCapsPadded> ccx_{}, ccy_{}, ccz_{}, cvalid_{};
  std::array<Scalar, kCapsPadded> cp0x_{}, cp0y_{}, cp0z_{}, cp1x_{}, cp1y_{}, cp1z_{};  // capsule ends, frame coordinates
  std::array<Vector3, static_cast<std::size_t>(dof + 1)> force_;
  std::array<Vector3, static_cast<std::size_t>(dof + 1)> moment_;
  std::vector<LinkEsf<Scalar>> pairs_;
  std::vector<unsigned char> pair_evaluated_;
  std::vector<int> eval_list_;  ///< indices of the exactly evaluated pairs, in evaluation order
  std::vector<Scalar> pair_d2_, pair_bound_;
  std::vector<Scalar> ox_, oy_, oz_, obstacle_reach_;
};

}  // namespace rlfd
