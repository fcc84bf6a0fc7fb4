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
#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/detail/simd.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/safety/detail/avoidance_passes.hpp"
#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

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
  kClear = 0,             ///< every ESF > ρ0: q̇0 = 0
  kActive = 1,            ///< some ESF in (0, ρ0]: q̇0 pushes those links away
  kContact = 2,           ///< ESF_min <= 0 (an obstacle touches or enters a capsule); q̇0 still computed
  kInvalidInput = 3,      ///< NaN/inf in q, q̇ or an obstacle, a negative radius: q̇0 = 0, ESF_min = 0
  kCapacityExceeded = 4,  ///< more obstacles than the capacity (or a null/negative list): q̇0 = 0, ESF_min = 0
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

/// Whole-arm avoidance for the chain SerialChain<Model, Scalar> against up to a fixed number of
/// spherical obstacles. Holds the per-cycle workspace; the chain (model) is passed to evaluate().
///
/// One evaluate(): (1) every capsule in the base frame with its rigid-body motion (Eq. (5));
/// (2) a certified lower bound of every pair's ESF, d_seg − (reach_c + reach_o), and the pairs whose
/// bound does not exceed ρ0 listed for exact evaluation; (3) the exact link ESF of the listed pairs
/// (Eqs. (8)–(11)), their Δp_S (Eq. (12)) accumulated per capsule as a force and a moment, and the
/// running ESF_min; (4) only when no pair is within ρ0, a branch and bound for the exact ESF_min
/// among the skipped pairs; (5) q̇0 = Σ k_v J_{S,v}ᵀ Δp_S (Eqs. (13)–(14)) in one backward pass.
/// (1)–(4) run in SIMD lanes (safety/detail/avoidance_passes.hpp: native width for float and double,
/// one lane for other scalars such as long double, and with RLFD_DISABLE_SIMD); the bound of (2) is
/// computed in single precision with a slack that keeps it certified. The evaluate() overloads take
/// a defaulted instruction-set tag (leave it) so that translation units built with different -m
/// flags never share their instantiation; the object's layout is the same in all of them.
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
    check_argument(detail::is_finite_value(params.alpha) && params.alpha >= Scalar(0),
                   "WholeArmAvoidance: alpha must be finite and >= 0 (got ", params.alpha, ")");
    check_argument(detail::is_finite_value(params.rho0) && params.rho0 > Scalar(0),
                   "WholeArmAvoidance: rho0 must be finite and > 0 (got ", params.rho0, ")");
    check_argument(detail::is_finite_value(params.eta) && params.eta >= Scalar(0),
                   "WholeArmAvoidance: eta must be finite and >= 0 (got ", params.eta, ")");
    check_argument(detail::is_finite_value(params.k_v) && params.k_v >= Scalar(0),
                   "WholeArmAvoidance: k_v must be finite and >= 0 (got ", params.k_v, ")");
    const Scalar horizon = params.esf_min_horizon;
    check_argument(detail::is_finite_value(horizon) || horizon > Scalar(0) || horizon < Scalar(0),
                   "WholeArmAvoidance: esf_min_horizon must not be NaN");
    check_argument(obstacle_capacity >= 0, "WholeArmAvoidance: obstacle_capacity must be >= 0 (got ", obstacle_capacity,
                   ")");
    capacity_ = obstacle_capacity;
    settings_.alpha = params.alpha;
    settings_.rho0 = params.rho0;
    settings_.eta = params.eta;
    settings_.exact_all_pairs = params.exact_all_pairs;
    settings_.finite_horizon = detail::is_finite_value(horizon) || horizon < Scalar(0);  // not +inf
    settings_.horizon = horizon > params.rho0 ? horizon : params.rho0;
    auto& model = workspace_.model;
    for (std::size_t c = 0; c < static_cast<std::size_t>(num_capsules); ++c) {
      const CapsuleSpec& spec = Model::capsules[c];
      const Vector3 p0(Scalar(spec.p0[0]), Scalar(spec.p0[1]), Scalar(spec.p0[2]));
      const Vector3 p1(Scalar(spec.p1[0]), Scalar(spec.p1[1]), Scalar(spec.p1[2]));
      // The axis in the link's own frame is constant (a rigid link): its length and direction are
      // computed once here, so that a cycle needs no square root or division per capsule for them.
      // A degenerate axis (relative to the link's scale, as prepare_capsule() decides it in the
      // world) makes the capsule a sphere: u = 0, L = 0.
      const Vector3 axis = p1 - p0;
      const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
      const Scalar scale2 = Scalar(1) + p0.squaredNorm() + p1.squaredNorm();
      const bool axis_ok = axis.squaredNorm() > Scalar(256) * eps * eps * scale2;
      const Scalar length = axis_ok ? Scalar(sqrt(axis.squaredNorm())) : Scalar(0);
      model.frame[c] = spec.frame;
      model.radius[c] = Scalar(spec.radius);
      model.length[c] = length;
      model.p0.set(c, p0);
      model.axis.set(c, axis_ok ? Vector3(axis / length) : Vector3::Zero());
      model.radius_f[c] = static_cast<float>(model.radius[c]);
      model.length_f[c] = static_cast<float>(length);
    }
    workspace_.allocate(obstacle_capacity);
    reset();
  }

  /// Full evaluation for joint positions q and joint rates qdot (the arm's current motion, which
  /// enters the ESF through the link velocities): forward kinematics, frame velocities, every
  /// capsule–obstacle ESF, ESF_min and q̇0 (Eqs. (7)–(14)). noexcept, allocation-free.
  template <typename Isa = detail::simd::Isa>
  AvoidanceStatus evaluate(const Chain& chain, const JointVector& q, const JointVector& qdot,
                           const Obstacle<Scalar>* obstacles, int num_obstacles) noexcept {
    if (!detail::is_finite_value(Scalar(q.sum() + qdot.sum()))) return fail(AvoidanceStatus::kInvalidInput);
    chain.forward_kinematics(q, data_);
    chain.frame_velocities(qdot, data_);
    return evaluate<Isa>(chain, data_, obstacles, num_obstacles);
  }

  /// The same for a container with data() and size() (std::vector, std::array of Obstacle).
  template <typename Container, typename Isa = detail::simd::Isa>
  AvoidanceStatus evaluate(const Chain& chain, const JointVector& q, const JointVector& qdot,
                           const Container& obstacles) noexcept {
    return evaluate<Isa>(chain, q, qdot, obstacles.data(), static_cast<int>(obstacles.size()));
  }

  /// Evaluation on kinematics the caller already computed in `data` (forward_kinematics and
  /// frame_velocities for this cycle), so that a controller runs FK once per cycle.
  template <typename Isa = detail::simd::Isa>
  AvoidanceStatus evaluate(const Chain& chain, const Data& data, const Obstacle<Scalar>* obstacles,
                           int num_obstacles) noexcept {
    static_assert(std::is_same<Isa, detail::simd::Isa>::value, "the instruction-set tag is the translation unit's own");
    result_.esf_min_previous = have_previous_ ? result_.esf_min : Eigen::NumTraits<Scalar>::highest();
    if (num_obstacles < 0 || num_obstacles > capacity_ || (num_obstacles > 0 && obstacles == nullptr))
      return fail(AvoidanceStatus::kCapacityExceeded);
    num_obstacles_ = num_obstacles;
    const detail::ArmPassOutcome<Scalar> outcome =
        detail::WholeArmPasses<Model, Scalar>::run(settings_, workspace_, data, obstacles, num_obstacles);
    if (outcome.invalid) return fail(AvoidanceStatus::kInvalidInput);
    return finish(chain, data, outcome);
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
    return workspace_.pair_evaluated[pair_index(capsule, obstacle)] != 0;
  }
  /// The ESF of the pair (capsule, obstacle) from the last evaluate() (meaningful when
  /// pair_evaluated()); an out-of-range pair returns a default result with kInvalidInput.
  // (Returned by value: the passes keep the results as a structure of arrays, not as LinkEsf.)
  LinkEsf<Scalar> pair(int capsule, int obstacle) const noexcept {
    if (!valid_pair(capsule, obstacle)) return invalid_pair_;
    return workspace_.pair_result(workspace_.pair_position[pair_index(capsule, obstacle)]);
  }
  /// The capsule with its motion as used in the last evaluate() (base frame; b = a + L u).
  // (Returned by value, assembled from the structure of arrays.)
  MovingCapsule<Scalar> capsule(int c) const noexcept {
    const auto i = static_cast<std::size_t>(c < 0 ? 0 : (c >= num_capsules ? num_capsules - 1 : c));
    const auto& motion = workspace_.motion;
    MovingCapsule<Scalar> cap;
    cap.a = motion.a.template at<Scalar>(i);
    cap.b = cap.a + workspace_.model.length[i] * motion.u.template at<Scalar>(i);
    cap.radius = workspace_.model.radius[i];
    cap.velocity_a = motion.velocity_a.template at<Scalar>(i);
    cap.omega = motion.omega.template at<Scalar>(i);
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
  static std::size_t pair_index(int capsule, int obstacle) noexcept {
    return static_cast<std::size_t>(obstacle) * static_cast<std::size_t>(num_capsules) +
           static_cast<std::size_t>(capsule);
  }

  /// Pass (5) and the result: Σ Δp_S and Σ S × Δp_S (about the base origin) per DH frame, F_k and
  /// M_k (accumulated by the passes (3)–(4)); column i of J_{S,v} is z_{i−1} × (S − o_{i−1}) (joint i
  /// moves frames >= i), so Σ_S J_{S,v}ᵀ Δp_S = z_{i−1} · (M_{>=i} − o_{i−1} × F_{>=i}), Eqs. (13)–(14),
  /// in one backward pass over the frames. With outcome.beyond_horizon (ESF_min not sought: every
  /// skipped pair's certified lower bound beyond AvoidanceParams::esf_min_horizon) that bound is
  /// reported as esf_min. Not inlined, as the passes: equal inputs give equal bits in every caller.
  RLFD_SIMD_NOINLINE AvoidanceStatus finish(const Chain& chain, const Data& data,
                                            const detail::ArmPassOutcome<Scalar>& outcome) noexcept {
    if (outcome.active == 0) {
      result_.qdot0.setZero();  // no pair within rho0: exactly zero (Eq. (12))
    } else {
      // F_{>=i} and M_{>=i} in scalars, frame by frame from the tip (a fixed trip count: the
      // compiler unrolls it); a capsule on the base frame 0 moves with no joint.
      Scalar fx = Scalar(0), fy = Scalar(0), fz = Scalar(0), mx = Scalar(0), my = Scalar(0), mz = Scalar(0);
      for (int i = dof; i >= 1; --i) {
        const auto k = static_cast<std::size_t>(i);
        const Scalar* const acc = workspace_.frame_sums[k].data();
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
    result_.active_pairs = outcome.active;
    result_.evaluated_pairs = outcome.evaluated;
    if (outcome.closest_pair >= 0) {
      const int c = outcome.closest_pair % num_capsules, j = outcome.closest_pair / num_capsules;
      result_.closest = workspace_.pair_result(outcome.closest_slot);
      result_.esf_min = result_.closest.esf;
      result_.closest_capsule = c;
      result_.closest_frame = chain.capsule_frame(c);
      result_.closest_obstacle = j;
    } else {
      result_.esf_min = outcome.beyond_horizon ? outcome.lower : Eigen::NumTraits<Scalar>::highest();
      result_.closest_capsule = result_.closest_frame = result_.closest_obstacle = -1;
      result_.closest = LinkEsf<Scalar>();
    }
    result_.esf_min_exact = !outcome.beyond_horizon;
    if (!have_previous_) result_.esf_min_previous = result_.esf_min;
    have_previous_ = true;
    if (!detail::is_finite_value(Scalar(result_.qdot0.sum()))) return fail(AvoidanceStatus::kInvalidInput);
    result_.status = !(result_.esf_min > Scalar(0)) ? AvoidanceStatus::kContact
                     : outcome.active > 0           ? AvoidanceStatus::kActive
                                                    : AvoidanceStatus::kClear;
    return result_.status;
  }

  /// The per-frame sums back to zero, as every evaluation expects them (only a pair within ρ0 adds
  /// to them, and such a pair makes `active` > 0, so a clear evaluation leaves them zero).
  void clear_frame_sums() noexcept {
    for (auto& acc : workspace_.frame_sums) acc.fill(Scalar(0));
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
  detail::ArmPassSettings<Scalar> settings_{};
  int capacity_ = 0;
  int num_obstacles_ = 0;
  bool have_previous_ = false;
  Result result_;
  LinkEsf<Scalar> invalid_pair_;
  Data data_;
  detail::WholeArmWorkspace<Scalar, num_capsules, dof> workspace_;
};

}  // namespace rlfd
