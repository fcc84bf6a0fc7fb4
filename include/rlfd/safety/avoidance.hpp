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

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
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
    }
    const auto n = static_cast<std::size_t>(obstacle_capacity);
    pairs_.resize(n * static_cast<std::size_t>(num_capsules));
    pair_evaluated_.assign(n * static_cast<std::size_t>(num_capsules), 0);
    pair_d2_.assign(n * static_cast<std::size_t>(num_capsules), Scalar(0));
    pair_bound_.assign(n * static_cast<std::size_t>(num_capsules), Scalar(0));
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

    // Capsules in the base frame with their rigid-body motion (Eq. (5): v = v_k + w_k × (x − o_k)).
    Scalar check = Scalar(0);
    for (int c = 0; c < num_capsules; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      // The capsule in the base frame, a = o_k + R_k p0, b = o_k + R_k p1 (what
      // chain.capsule_segment computes, from the same Model::capsules), and v_a = v_k + w_k x (a - o_k),
      // Eq. (5), in scalars: reading capsule_segment's outputs back from memory as vectors stalls
      // store-to-load forwarding.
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
      MovingCapsule<Scalar> cap;
      cap.a = Vector3(a0, a1, a2);
      cap.b = Vector3(b0, b1, b2);
      cap.radius = cap_radius_[ci];
      cap.omega = w;
      cap.velocity_a = Vector3(data.v[k].x() + (w.y() * rz - w.z() * ry), data.v[k].y() + (w.z() * rx - w.x() * rz),
                               data.v[k].z() + (w.x() * ry - w.y() * rx));
      capsules_[ci] = cap;
      // Per-capsule part of the certified lower bound of every pair's ESF: for a point P of the
      // axis, |P - o| >= |m - o| - L/2 (m the midpoint) and |v_O - v_P| <= |v_O| + max(|v_a|, |v_b|)
      // (v_P is affine in s, its norm convex), so ESF >= |m - o| - (reach_c + reach_o) with
      // reach_c = L/2 + radius + alpha max|v_P| and reach_o = radius_o + alpha |v_O|.
      const CapsuleAxis<Scalar> axis = prepare_capsule(cap);
      axes_[ci] = axis;
      const Scalar half = Scalar(0.5) * axis.length;
      const Scalar mx = cap.a.x() + half * axis.u.x(), my = cap.a.y() + half * axis.u.y(),
                   mz = cap.a.z() + half * axis.u.z();
      const Scalar bx = cap.velocity_a.x() + axis.length * axis.c.x(),
                   by = cap.velocity_a.y() + axis.length * axis.c.y(),
                   bz = cap.velocity_a.z() + axis.length * axis.c.z();
      const Scalar va2 = cap.velocity_a.x() * cap.velocity_a.x() + cap.velocity_a.y() * cap.velocity_a.y() +
                         cap.velocity_a.z() * cap.velocity_a.z();
      const Scalar vb2 = bx * bx + by * by + bz * bz;
      mid_[ci] = Vector3(mx, my, mz);
      capsule_reach_[ci] = half + cap.radius + params_.alpha * sqrt(va2 < vb2 ? vb2 : va2);
      if (!axes_[ci].valid) check = Eigen::NumTraits<Scalar>::quiet_NaN();
      check += capsule_reach_[ci] + (mx + my + mz);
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
    // have ESF > ρ0 for certain (no Δp) and keep their squared centre distance for phase 2.
    const Scalar rho0 = params_.rho0;
    const Scalar slack = Scalar(64) * Eigen::NumTraits<Scalar>::epsilon();
    bool have_best = false;
    Scalar best = Eigen::NumTraits<Scalar>::highest();
    int best_c = -1, best_j = -1;
    int evaluated = 0;
    for (int c = 0; c < num_capsules; ++c) {
      const auto ci = static_cast<std::size_t>(c);
      const Scalar mx = mid_[ci].x(), my = mid_[ci].y(), mz = mid_[ci].z();
      const Scalar reach_c = capsule_reach_[ci];
      const std::size_t row = ci * static_cast<std::size_t>(capacity_);
      for (int j = 0; j < num_obstacles; ++j) {
        const auto jj = static_cast<std::size_t>(j);
        const Scalar dx = ox_[jj] - mx, dy = oy_[jj] - my, dz = oz_[jj] - mz;
        const Scalar d2 = dx * dx + dy * dy + dz * dz;
        // Inflate the bound a little so that rounding can never cull a pair wrongly.
        const Scalar bound = (reach_c + obstacle_reach_[jj]) * (Scalar(1) + slack) + slack * (Scalar(1) + d2);
        pair_d2_[row + jj] = d2;
        pair_bound_[row + jj] = bound;
        const Scalar limit = rho0 + bound;
        pair_evaluated_[row + jj] = (params_.exact_all_pairs || !(d2 > limit * limit)) ? 1 : 0;
      }
    }
    for (int c = 0; c < num_capsules; ++c) {
      const std::size_t row = static_cast<std::size_t>(c) * static_cast<std::size_t>(capacity_);
      for (int j = 0; j < num_obstacles; ++j) {
        const std::size_t idx = row + static_cast<std::size_t>(j);
        if (!pair_evaluated_[idx]) continue;
        pairs_[idx] = link_esf(axes_[static_cast<std::size_t>(c)], obstacles[j], params_.alpha);
        ++evaluated;
        if (!have_best || pairs_[idx].esf < best) {
          have_best = true;
          best = pairs_[idx].esf;
          best_c = c;
          best_j = j;
        }
      }
    }
    // Phase 2 (only when nothing is within ρ0): the exact minimum among the skipped pairs, by
    // branch and bound: a pair can only beat `best` when |o − m| − bound < best.
    if (num_obstacles > 0 && !(have_best && best <= rho0)) {
      if (!have_best) {  // seed with the pair of smallest bounded margin
        Scalar margin_best = Scalar(0);
        for (int c = 0; c < num_capsules; ++c) {
          const std::size_t row = static_cast<std::size_t>(c) * static_cast<std::size_t>(capacity_);
          for (int j = 0; j < num_obstacles; ++j) {
            const std::size_t idx = row + static_cast<std::size_t>(j);
            const Scalar margin = pair_d2_[idx] - pair_bound_[idx] * pair_bound_[idx];
            if (best_c < 0 || margin < margin_best) {
              margin_best = margin;
              best_c = c;
              best_j = j;
            }
          }
        }
        const std::size_t idx =
            static_cast<std::size_t>(best_c) * static_cast<std::size_t>(capacity_) + static_cast<std::size_t>(best_j);
        pairs_[idx] = link_esf(axes_[static_cast<std::size_t>(best_c)], obstacles[best_j], params_.alpha);
        pair_evaluated_[idx] = 1;
        ++evaluated;
        best = pairs_[idx].esf;
        have_best = true;
      }
      for (int c = 0; c < num_capsules; ++c) {
        const std::size_t row = static_cast<std::size_t>(c) * static_cast<std::size_t>(capacity_);
        for (int j = 0; j < num_obstacles; ++j) {
          const std::size_t idx = row + static_cast<std::size_t>(j);
          if (pair_evaluated_[idx]) continue;
          const Scalar reach = best + pair_bound_[idx];  // lower bound < best  <=>  d < best + bound
          if (!(reach > Scalar(0)) || !(pair_d2_[idx] < reach * reach)) continue;
          pairs_[idx] = link_esf(axes_[static_cast<std::size_t>(c)], obstacles[j], params_.alpha);
          pair_evaluated_[idx] = 1;
          ++evaluated;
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
    for (int c = 0; c < num_capsules; ++c) {
      const std::size_t row = static_cast<std::size_t>(c) * static_cast<std::size_t>(capacity_);
      const auto k = static_cast<std::size_t>(chain.capsule_frame(c));
      for (int j = 0; j < num_obstacles; ++j) {
        const std::size_t idx = row + static_cast<std::size_t>(j);
        if (!pair_evaluated_[idx]) continue;
        const LinkEsf<Scalar>& e = pairs_[idx];
        if (e.status == EsfStatus::kInvalidInput) invalid = true;
        if (!(e.esf <= rho0)) continue;
        ++active;
        const Vector3 dp = repulsive_displacement(e.esf, e.gradient, rho0, params_.eta);
        force_[k] += dp;
        moment_[k] += e.point.cross(dp);
      }
    }
    if (invalid) return fail(AvoidanceStatus::kInvalidInput);
    Vector3 f_sum = Vector3::Zero();
    Vector3 m_sum = Vector3::Zero();
    for (int i = dof; i >= 1; --i) {
      const auto k = static_cast<std::size_t>(i);
      f_sum += force_[k];
      m_sum += moment_[k];
      const Vector3 z = data.R[k - 1].col(2);
      result_.qdot0(i - 1) = params_.k_v * z.dot(m_sum - data.p[k - 1].cross(f_sum));
    }

    result_.active_pairs = active;
    result_.evaluated_pairs = evaluated;
    if (have_best) {
      const std::size_t idx =
          static_cast<std::size_t>(best_c) * static_cast<std::size_t>(capacity_) + static_cast<std::size_t>(best_j);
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
  const MovingCapsule<Scalar>& capsule(int c) const noexcept {
    return capsules_[static_cast<std::size_t>(c < 0 ? 0 : (c >= num_capsules ? num_capsules - 1 : c))];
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
  std::size_t pair_index(int capsule, int obstacle) const noexcept {
    return static_cast<std::size_t>(capsule) * static_cast<std::size_t>(capacity_) +
           static_cast<std::size_t>(obstacle);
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
  std::array<MovingCapsule<Scalar>, static_cast<std::size_t>(num_capsules)> capsules_;
  std::array<int, static_cast<std::size_t>(num_capsules)> cap_frame_;
  std::array<Scalar, static_cast<std::size_t>(num_capsules)> cap_radius_;
  std::array<Vector3, static_cast<std::size_t>(num_capsules)> cap_p0_, cap_p1_;
  std::array<CapsuleAxis<Scalar>, static_cast<std::size_t>(num_capsules)> axes_;
  std::array<Vector3, static_cast<std::size_t>(num_capsules)> mid_;
  std::array<Scalar, static_cast<std::size_t>(num_capsules)> capsule_reach_;
  std::array<Vector3, static_cast<std::size_t>(dof + 1)> force_;
  std::array<Vector3, static_cast<std::size_t>(dof + 1)> moment_;
  std::vector<LinkEsf<Scalar>> pairs_;
  std::vector<unsigned char> pair_evaluated_;
  std::vector<Scalar> pair_d2_, pair_bound_;
  std::vector<Scalar> ox_, oy_, oz_, obstacle_reach_;
};

}  // namespace rlfd
