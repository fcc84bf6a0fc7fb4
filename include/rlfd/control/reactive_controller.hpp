#pragma once
/// \file
/// The reactive controller: the paper's online loop in one allocation-free, noexcept step().
///
///     task frames ──► product of Gaussians, Eq. (4)  (update_frames)
///     t ──► GMR: x_n, Σ_n, ∂μ/∂t ──► tube x_n ± λσ_n, Eq. (16)
///     q ──► FK, tool Jacobian, ESF of every capsule (arm and attached) against every obstacle,
///           Eqs. (5)–(11); q̇0, Eqs. (12)–(14)
///     ──► k table, Eqs. (15)–(17) (control/k_adaptation.hpp) ──► DLS CLIK (control/clik.hpp)
///     ──► joint acceleration bound ──► joint position and velocity limits ──► q̇
///
/// Model/Data split: the constructor takes the learned TP-GMM (8-D [t, x, y, z, qw, qx, qy, qz], time
/// the GMR input), the chain type and the settings, validates them (throws std::invalid_argument naming
/// the setting) and allocates every buffer; attach_capsule(), update_frames() and step() are noexcept
/// and never allocate. Bad input on the online path gives q̇ = 0 and a status naming the input.
///
///     rlfd::ReactiveController<rlfd::YumiLeftArm> controller(tpgmm, settings);
///     controller.update_frames(frames.data(), 3);                       // when the frames move
///     const auto& cmd = controller.step(t, q, obstacles.data(), n, dt);  // every cycle
///     q += cmd.qdot * dt;
///
/// Beyond the paper: damped least squares near singularities, joint position limits (no motion
/// further past a limit, and none that would cross it within dt), joint speed limits (q̇ scaled
/// uniformly, so its direction is kept), optional bounds on the joint acceleration and on the speed of
/// the CLIK's correction K_e e, capsules attached to the tool at run time (a grasped
/// object), and two baseline policies for comparisons (standard CLIK only; no avoidance).

#include "rlfd/control/clik.hpp"
#include "rlfd/control/k_adaptation.hpp"
#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/safety/avoidance.hpp"
#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

namespace rlfd {

/// Which command law the controller uses.
enum class ControlPolicy : std::uint8_t {
  kPaper = 0,        ///< the k table of Eqs. (15)–(17) (control/k_adaptation.hpp)
  kClikOnly = 1,     ///< baseline: standard CLIK with null-space avoidance always (k = 1, no variant, no stop)
  kNoAvoidance = 2,  ///< baseline: the task alone; obstacles are measured (ESF_min) but ignored
};

/// Name of a ControlPolicy ("paper", "clik-only", "no-avoidance").
inline const char* to_string(ControlPolicy p) noexcept {
  switch (p) {
    case ControlPolicy::kPaper: return "paper";
    case ControlPolicy::kClikOnly: return "clik-only";
    case ControlPolicy::kNoAvoidance: return "no-avoidance";
  }
  return "unknown";
}

/// What one step() or update_frames() found. Statuses from kInvalidTime on give q̇ = 0.
enum class ControlStatus : std::uint8_t {
  kOk = 0,
  kDegenerateProduct = 1,  ///< a component's product of Gaussians was not positive definite (it is left out)
  kInvalidFrame =
      2,  ///< update_frames: a frame was not finite, singular, not rigid (rigid_frames) or the count is wrong (kept)
  kInvalidTime = 3,           ///< step: t is not finite
  kInvalidTimeStep = 4,       ///< step: dt is not finite or not > 0
  kInvalidJointPosition = 5,  ///< step: q has a NaN or an infinity
  kInvalidJointVelocity = 6,  ///< step: the measured q̇ has a NaN or an infinity
  kInvalidObstacle = 7,       ///< step: an obstacle is not finite or has a negative radius
  kTooManyObstacles = 8,      ///< step: more obstacles than the capacity, a negative count or a null list
  kGmrFailure = 9,            ///< step: GMR had no active component or a degenerate quaternion
  kNumericalFailure = 10,     ///< step: the kinematics or the solve gave a non-finite result
};

/// Name of a ControlStatus.
inline const char* to_string(ControlStatus s) noexcept {
  switch (s) {
    case ControlStatus::kOk: return "ok";
    case ControlStatus::kDegenerateProduct: return "degenerate_product";
    case ControlStatus::kInvalidFrame: return "invalid_frame";
    case ControlStatus::kInvalidTime: return "invalid_time";
    case ControlStatus::kInvalidTimeStep: return "invalid_time_step";
    case ControlStatus::kInvalidJointPosition: return "invalid_joint_position";
    case ControlStatus::kInvalidJointVelocity: return "invalid_joint_velocity";
    case ControlStatus::kInvalidObstacle: return "invalid_obstacle";
    case ControlStatus::kTooManyObstacles: return "too_many_obstacles";
    case ControlStatus::kGmrFailure: return "gmr_failure";
    case ControlStatus::kNumericalFailure: return "numerical_failure";
  }
  return "unknown";
}

/// True for the statuses after which q̇ = 0 was commanded because of bad input or a failure.
inline bool is_failure(ControlStatus s) noexcept {
  return static_cast<int>(s) >= static_cast<int>(ControlStatus::kInvalidTime);
}

/// Settings of the reactive controller (seconds, metres, radians).
template <typename Scalar>
struct ReactiveControllerSettings {
  ClikParams<Scalar> clik;               ///< K_e, feed-forward, damping (control/clik.hpp)
  KAdaptationParams<Scalar> adaptation;  ///< ρ0, ρ1, λ, recovery (control/k_adaptation.hpp)
  /// α, η, k_v of Eqs. (7), (12)–(14). Its rho0 is replaced by adaptation.rho0 (one ρ0 for both) and
  /// its esf_min_horizon by ρ0 (ESF_min is exact up to ρ0, a certified bound above).
  AvoidanceParams<Scalar> avoidance;
  ControlPolicy policy = ControlPolicy::kPaper;
  int obstacle_capacity = 16;               ///< most obstacles one step() accepts
  int attached_capsule_capacity = 4;        ///< most capsules attach_capsule() accepts
  Scalar velocity_limit_scale = Scalar(1);  ///< fraction (0, 1] of the chain's joint speed limits
  /// Beyond the paper: no joint's commanded velocity changes faster than this [rad/s²] from one step() to the
  /// next (the change q̇ − q̇_last is scaled uniformly, so its direction is kept; the position and speed limits
  /// still win). It bounds the arm's acceleration while k falls and the avoidance takes over, and on the return
  /// to the path; a protective stop brakes at it too. +inf: no bound (the paper's law).
  Scalar joint_acceleration_limit = Eigen::NumTraits<Scalar>::infinity();
  /// Model time units per second: the GMR input advances this much per second of control time
  /// (1 when the model's time is in seconds). Scales the feed-forward ∂μ/∂t to per second.
  Scalar model_time_rate = Scalar(1);
  /// Added to the diagonal of GMR's output covariance (the tube's σ_n² never falls below it).
  Scalar output_regularization = Scalar(1e-6);
  /// Form a component's product of Gaussians only when a certified bound of its time activation can matter
  /// at t (the output is the full product's up to rounding; learn/tpgmm.hpp, TpGmr). It pays when the frames
  /// agree well relative to the components' spread in time; otherwise it forms all of them one at a time,
  /// which is slower than the full product's vectorised kernel (docs/benchmarks.md): off by default.
  bool skip_negligible_components = false;
  /// Beyond the paper: the variant CLIK relaxes only the position rows of the task by k and keeps the
  /// orientation rows at 1 (Eq. (15) with K = diag(k, k, k, 1, 1, 1)), so that a carried object stays upright
  /// while the arm evades. Off: the paper's Eq. (15), every row relaxed by k.
  bool keep_orientation = false;
  /// Beyond the paper: when the joint position limits stop a joint (it would pass its limit within dt), the
  /// command is solved again with that joint held at what the limit allows and the task (and q̇0) given to the
  /// others (saturation in the null space), until no free joint passes a limit. Off: the stopped joint's share
  /// of the task is lost for that cycle.
  bool saturate_joint_limits = false;
  /// The frames are rigid (every A orthogonal, as TaskFrame::from_pose gives): A⁻ᵀ = A, no inversion per
  /// frame change. update_frames() then refuses a frame whose A is not orthogonal to √ε (kInvalidFrame).
  bool rigid_frames = true;
};

/// A capsule attached to the tool frame (a grasped object): the segment p0–p1 in tool coordinates swept by radius.
template <typename Scalar>
struct AttachedCapsule {
  Eigen::Matrix<Scalar, 3, 1> p0_tool = Eigen::Matrix<Scalar, 3, 1>::Zero();
  Eigen::Matrix<Scalar, 3, 1> p1_tool = Eigen::Matrix<Scalar, 3, 1>::Zero();
  Scalar radius = Scalar(0);
};

/// The reactive controller for the chain type `Model` (robot/dh_chain.hpp) in precision Scalar.
template <typename Model, typename Scalar = double>
class ReactiveController {
 public:
  using Chain = SerialChain<Model, Scalar>;
  static constexpr int dof = Chain::dof;
  static constexpr int num_arm_capsules = Chain::num_capsules;
  using JointVector = Eigen::Matrix<Scalar, dof, 1>;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using Vector6 = Eigen::Matrix<Scalar, 6, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Frame = TaskFrame<Scalar, 8>;
  using Gmr8 = TpGmr<Scalar, 8, 1, 7>;

  /// What one step() commands and what it saw.
  struct Command {
    JointVector qdot = JointVector::Zero();  ///< the joint velocity command (0 on a stop or a failure)
    ControlMode mode = ControlMode::kStop;   ///< the row of the k table (kStop on a failure)
    ControlStatus status = ControlStatus::kOk;
    Scalar k = Scalar(0);     ///< k of Eq. (15) this cycle
    bool tube_reset = false;  ///< outside the tube while ESF_min ≤ ρ1: k's target was 1
    /// Smallest ESF over every capsule (arm and attached) and obstacle: exact when esf_min_exact, else a
    /// certified lower bound above ρ0. NumTraits::highest() without obstacles.
    Scalar esf_min = Eigen::NumTraits<Scalar>::highest();
    bool esf_min_exact = true;
    int closest_capsule = -1;  ///< capsule of ESF_min: 0..num_arm_capsules-1 the arm's, then the attached ones; -1 none
    int closest_obstacle = -1;                                      ///< obstacle of ESF_min; -1 none
    Scalar closest_distance = Eigen::NumTraits<Scalar>::highest();  ///< geometric distance of that pair [m]
    Vector3 target_position = Vector3::Zero();                      ///< x_n (GMR mean), base frame
    Vector4 target_orientation = Vector4(Scalar(1), Scalar(0), Scalar(0), Scalar(0));         ///< q_n (w, x, y, z)
    Eigen::Matrix<Scalar, 7, 7> target_covariance = Eigen::Matrix<Scalar, 7, 7>::Identity();  ///< Σ_n
    /// |e_i| / (λ σ_i) for x, y, z and the orientation angle (Eq. 16); > 1 is outside the tube.
    Vector4 tube_violation = Vector4::Zero();
    bool outside_tube = false;
    Vector3 tool_position = Vector3::Zero();  ///< FK of q: the tool point
    Vector4 tool_orientation = Vector4(Scalar(1), Scalar(0), Scalar(0), Scalar(0));
    Vector6 pose_error = Vector6::Zero();  ///< [x_n − x; log(q_n ⊗ q*)]
    Scalar damping = Scalar(0);            ///< λ of the DLS pseudo-inverse
    Scalar sigma_min = Scalar(0);          ///< estimate of J's smallest singular value
    Scalar velocity_scale = Scalar(1);     ///< uniform scale applied for the speed limits (1: none)
    /// Uniform scale of the velocity change q̇ − q̇_last applied for joint_acceleration_limit (1: none).
    Scalar acceleration_scale = Scalar(1);
    int position_limited_joints = 0;  ///< joints whose velocity the position limits cut
  };

  /// Setup from a learned TP-GMM of dimension 8 (any scalar; converted). Throws std::invalid_argument
  /// naming the bad setting or the model's problem.
  template <typename ModelScalar>
  ReactiveController(const TaskParameterizedGmm<ModelScalar>& model,
                     const ReactiveControllerSettings<Scalar>& settings = {})
      : settings_(checked(settings)),
        tp_gmr_(converted(model), {0}, {1, 2, 3, 4, 5, 6, 7}, reproduction_options(settings)),
        adaptation_(settings.adaptation),
        avoidance_(avoidance_params(settings), settings.obstacle_capacity) {
    ws_ = tp_gmr_.make_workspace();
    frames_ = model.num_frames();
    attached_.assign(static_cast<std::size_t>(settings.attached_capsule_capacity), AttachedCapsule<Scalar>{});
    for (int i = 0; i < dof; ++i) velocity_limit_(i) = settings_.velocity_limit_scale * chain_.velocity_limit()(i);
    reset();
  }

  /// Forgets the state between trials: k_last, ESF_min_last, the last command, the DLS warm start.
  /// Attached capsules and frames are kept.
  void reset() noexcept {
    adaptation_.reset();
    dls_.reset();
    qdot_last_.setZero();
    cmd_ = Command{};
  }

  /// Attaches a capsule to the tool frame (e.g. a grasped can): it joins the collision model from the next
  /// step(). Returns its index among the attached capsules, or -1 when the capacity is full or the input is
  /// not finite / the radius negative. noexcept, allocation-free.
  int attach_capsule(const Vector3& p0_tool, const Vector3& p1_tool, const Scalar& radius) noexcept {
    if (num_attached_ >= static_cast<int>(attached_.size())) return -1;
    if (!detail::all_finite_values(p0_tool) || !detail::all_finite_values(p1_tool) ||
        !detail::is_finite_value(radius) || radius < Scalar(0))
      return -1;
    AttachedCapsule<Scalar>& c = attached_[static_cast<std::size_t>(num_attached_)];
    c.p0_tool = p0_tool;
    c.p1_tool = p1_tool;
    c.radius = radius;
    return num_attached_++;
  }
  /// Removes every attached capsule (e.g. after releasing the object).
  void detach_all() noexcept { num_attached_ = 0; }
  int num_attached() const noexcept { return num_attached_; }
  const AttachedCapsule<Scalar>& attached(int i) const noexcept { return attached_[static_cast<std::size_t>(i)]; }

  /// New task frames (count = the model's P, in the model's order): x_world = A x_local + b, e.g.
  /// TaskFrame<Scalar, 8>::from_pose(p, q). The product of Gaussians (Eq. 4) is recomputed for the next
  /// step (only when a frame changed). A bad frame is rejected (the previous one kept): kInvalidFrame.
  ControlStatus update_frames(const Frame* frames, int count) noexcept {
    if (frames == nullptr || count != frames_) return ControlStatus::kInvalidFrame;
    ControlStatus s = ControlStatus::kOk;
    for (int p = 0; p < count; ++p) {
      const auto& product = tp_gmr_.product();
      if (frames[p].A == product.frame_A(p) && frames[p].b == product.frame_b(p)) continue;  // unchanged
      if (settings_.rigid_frames) {
        using std::sqrt;
        if (!(orthogonality_error(frames[p].A) <= sqrt(Eigen::NumTraits<Scalar>::epsilon()))) {  // also NaN
          s = ControlStatus::kInvalidFrame;
          continue;
        }
      }
      if (!tp_gmr_.set_frame(p, frames[p].A, frames[p].b)) s = ControlStatus::kInvalidFrame;
    }
    const ProductStatus ps = tp_gmr_.update();
    if (s == ControlStatus::kOk && ps == ProductStatus::kDegenerate) s = ControlStatus::kDegenerateProduct;
    return s;
  }
  /// The same for a container with data() and size().
  template <typename Container>
  ControlStatus update_frames(const Container& frames) noexcept {
    return update_frames(frames.data(), static_cast<int>(frames.size()));
  }

  /// One control cycle at model time t, joint positions q, obstacles and cycle time dt. The arm's current
  /// joint velocity (which enters the ESF through the link velocities, Eq. 5) is taken as the previous
  /// command. noexcept, allocation-free.
  const Command& step(const Scalar& t, const JointVector& q, const Obstacle<Scalar>* obstacles, int num_obstacles,
                      const Scalar& dt) noexcept {
    return step_impl(t, q, qdot_last_, obstacles, num_obstacles, dt);
  }
  /// As step(), with the measured joint velocity.
  const Command& step(const Scalar& t, const JointVector& q, const JointVector& qdot_measured,
                      const Obstacle<Scalar>* obstacles, int num_obstacles, const Scalar& dt) noexcept {
    if (!detail::all_finite_values(qdot_measured)) return fail(ControlStatus::kInvalidJointVelocity);
    return step_impl(t, q, qdot_measured, obstacles, num_obstacles, dt);
  }
  /// As step(), for a container of obstacles with data() and size().
  template <typename Container>
  const Command& step(const Scalar& t, const JointVector& q, const Container& obstacles, const Scalar& dt) noexcept {
    return step(t, q, obstacles.data(), static_cast<int>(obstacles.size()), dt);
  }

  /// The rate at which the caller advances the model time from the next step() on, as a fraction of
  /// settings().model_time_rate (1 by default): a task clock that slows the task while the arm evades
  /// (control/task_clock.hpp) passes its rate r here, so the feed-forward of the task velocity is r ∂μ/∂t.
  /// Returns false (the rate kept) unless r is finite and >= 0. noexcept.
  bool set_time_rate(const Scalar& rate) noexcept {
    if (!detail::is_finite_value(rate) || !(rate >= Scalar(0))) return false;
    time_rate_ = rate;
    return true;
  }
  Scalar time_rate() const noexcept { return time_rate_; }

  /// The last command.
  const Command& command() const noexcept { return cmd_; }
  const Chain& chain() const noexcept { return chain_; }
  const ReactiveControllerSettings<Scalar>& settings() const noexcept { return settings_; }
  /// The kinematics of the last step() (frames, tool, velocities).
  const typename Chain::Data& kinematics() const noexcept { return data_; }
  /// The arm's avoidance of the last step() (per-pair results, closest pair).
  const WholeArmAvoidance<Model, Scalar>& avoidance() const noexcept { return avoidance_; }
  const Gmr8& tp_gmr() const noexcept { return tp_gmr_; }
  int num_frames() const noexcept { return frames_; }

 private:
  static ReactiveControllerSettings<Scalar> checked(const ReactiveControllerSettings<Scalar>& s) {
    const char* w = "ReactiveController";
    s.adaptation.validate("ReactiveController: adaptation");
    const ClikParams<Scalar>& c = s.clik;
    check_argument(detail::is_finite_value(c.gain_position) && c.gain_position > Scalar(0), w,
                   ": clik.gain_position must be finite and > 0 (got ", c.gain_position, ")");
    check_argument(detail::is_finite_value(c.gain_orientation) && c.gain_orientation > Scalar(0), w,
                   ": clik.gain_orientation must be finite and > 0 (got ", c.gain_orientation, ")");
    check_argument(detail::is_finite_value(c.damping_max) && c.damping_max > Scalar(0), w,
                   ": clik.damping_max must be finite and > 0 (got ", c.damping_max, ")");
    check_argument(detail::is_finite_value(c.singular_threshold) && c.singular_threshold > Scalar(0), w,
                   ": clik.singular_threshold must be finite and > 0 (got ", c.singular_threshold, ")");
    check_argument(s.obstacle_capacity >= 0, w, ": obstacle_capacity must be >= 0 (got ", s.obstacle_capacity, ")");
    check_argument(s.attached_capsule_capacity >= 0, w, ": attached_capsule_capacity must be >= 0 (got ",
                   s.attached_capsule_capacity, ")");
    check_argument(detail::is_finite_value(s.velocity_limit_scale) && s.velocity_limit_scale > Scalar(0) &&
                       s.velocity_limit_scale <= Scalar(1),
                   w, ": velocity_limit_scale must be in (0, 1] (got ", s.velocity_limit_scale, ")");
    check_argument(s.clik.max_correction_speed > Scalar(0), w,
                   ": clik.max_correction_speed must be > 0 (+inf: no bound; got ", s.clik.max_correction_speed, ")");
    check_argument(s.clik.max_correction_rate > Scalar(0), w,
                   ": clik.max_correction_rate must be > 0 (+inf: no bound; got ", s.clik.max_correction_rate, ")");
    check_argument(s.joint_acceleration_limit > Scalar(0), w,
                   ": joint_acceleration_limit must be > 0 (+inf: no bound; got ", s.joint_acceleration_limit, ")");
    check_argument(detail::is_finite_value(s.model_time_rate) && s.model_time_rate > Scalar(0), w,
                   ": model_time_rate must be finite and > 0 (got ", s.model_time_rate, ")");
    check_argument(detail::is_finite_value(s.output_regularization) && s.output_regularization >= Scalar(0), w,
                   ": output_regularization must be finite and >= 0 (got ", s.output_regularization, ")");
    check_argument(s.policy == ControlPolicy::kPaper || s.policy == ControlPolicy::kClikOnly ||
                       s.policy == ControlPolicy::kNoAvoidance,
                   w, ": unknown policy");
    return s;
  }
  /// max |AᵀA − I| (NaN if A has one). A frame with the paper's layout blockdiag(1, R, L(q)) (exact zeros
  /// outside the blocks {0}, {1..3}, {4..7}) has a block-diagonal AᵀA: its three blocks are checked alone.
  static Scalar orthogonality_error(const Eigen::Matrix<Scalar, 8, 8>& a) noexcept {
    using std::abs;
    const auto block_of = [](int i) { return i == 0 ? 0 : (i < 4 ? 1 : 2); };
    bool block_diagonal = true;
    for (int c = 0; c < 8; ++c)
      for (int r = 0; r < 8; ++r)
        if (block_of(r) != block_of(c) && !(a(r, c) == Scalar(0))) block_diagonal = false;
    if (!block_diagonal)
      return (a.transpose().lazyProduct(a) - Eigen::Matrix<Scalar, 8, 8>::Identity())
          .cwiseAbs()
          .template maxCoeff<Eigen::PropagateNaN>();
    Scalar err = abs(a(0, 0) * a(0, 0) - Scalar(1));
    const Matrix3 r = a.template block<3, 3>(1, 1);
    const Eigen::Matrix<Scalar, 4, 4> l = a.template block<4, 4>(4, 4);
    const Scalar er =
        (r.transpose().lazyProduct(r) - Matrix3::Identity()).cwiseAbs().template maxCoeff<Eigen::PropagateNaN>();
    const Scalar el = (l.transpose().lazyProduct(l) - Eigen::Matrix<Scalar, 4, 4>::Identity())
                          .cwiseAbs()
                          .template maxCoeff<Eigen::PropagateNaN>();
    if (!(er <= err)) err = er;  // NaN propagates
    if (!(el <= err)) err = el;
    return err;
  }
  static AvoidanceParams<Scalar> avoidance_params(const ReactiveControllerSettings<Scalar>& s) {
    AvoidanceParams<Scalar> a = s.avoidance;
    a.rho0 = s.adaptation.rho0;
    a.esf_min_horizon = s.adaptation.rho0;
    return a;
  }
  static TpReproductionOptions<Scalar> reproduction_options(const ReactiveControllerSettings<Scalar>& s) {
    TpReproductionOptions<Scalar> o;
    o.gmr.quaternion_output = 3;  // outputs [x, y, z, qw, qx, qy, qz]
    o.gmr.output_regularization = s.output_regularization;
    o.skip_negligible_components = s.skip_negligible_components;
    o.orthogonal_frames = s.rigid_frames;
    return o;
  }
  template <typename ModelScalar>
  static TaskParameterizedGmm<Scalar> converted(const TaskParameterizedGmm<ModelScalar>& m) {
    check_argument(m.dim() == 8,
                   "ReactiveController: the model must have dimension 8 [t, x, y, z, qw, qx, qy, qz] (got ", m.dim(),
                   ")");
    m.validate("ReactiveController: model");
    TaskParameterizedGmm<Scalar> out(m.num_components(), m.num_frames(), 8);
    out.priors = m.priors.template cast<Scalar>();
    for (int i = 0; i < m.num_components(); ++i)
      for (int p = 0; p < m.num_frames(); ++p) {
        const auto si = static_cast<std::size_t>(i), sp = static_cast<std::size_t>(p);
        out.means[si][sp] = m.means[si][sp].template cast<Scalar>();
        out.covariances[si][sp] = m.covariances[si][sp].template cast<Scalar>();
      }
    out.validate("ReactiveController: model (converted)");
    return out;
  }

  const Command& fail(ControlStatus s) noexcept {
    cmd_.qdot.setZero();
    cmd_.mode = ControlMode::kStop;
    cmd_.status = s;
    cmd_.k = Scalar(0);
    cmd_.velocity_scale = Scalar(1);
    cmd_.acceleration_scale = Scalar(1);
    cmd_.position_limited_joints = 0;
    qdot_last_.setZero();
    return cmd_;
  }

  const Command& step_impl(const Scalar& t, const JointVector& q, const JointVector& qdot_now,
                           const Obstacle<Scalar>* obstacles, int num_obstacles, const Scalar& dt) noexcept {
    using std::abs;
    using std::sqrt;
    // 1. Inputs.
    if (!detail::is_finite_value(t)) return fail(ControlStatus::kInvalidTime);
    if (!detail::is_finite_value(dt) || !(dt > Scalar(0))) return fail(ControlStatus::kInvalidTimeStep);
    if (!detail::all_finite_values(q)) return fail(ControlStatus::kInvalidJointPosition);
    if (num_obstacles < 0 || num_obstacles > settings_.obstacle_capacity || (num_obstacles > 0 && obstacles == nullptr))
      return fail(ControlStatus::kTooManyObstacles);
    for (int o = 0; o < num_obstacles; ++o) {
      const Obstacle<Scalar>& ob = obstacles[o];
      if (!detail::all_finite_values(ob.center) || !detail::all_finite_values(ob.velocity) ||
          !detail::is_finite_value(ob.radius) || ob.radius < Scalar(0))
        return fail(ControlStatus::kInvalidObstacle);
    }
    ControlStatus status = ControlStatus::kOk;

    // 2. GMR at t: target x_n, Σ_n and ∂μ/∂t (Eq. 4 product brought up to date first).
    Eigen::Matrix<Scalar, 1, 1> in;
    in(0) = t;
    const GmrStatus gs = tp_gmr_.predict(in, mean_, cov_, dmean_, ws_);
    if (gs != GmrStatus::kOk) return fail(ControlStatus::kGmrFailure);
    if (tp_gmr_.status() == ProductStatus::kDegenerate) status = ControlStatus::kDegenerateProduct;
    const Vector3 x_n = mean_.template head<3>();
    const Vector4 q_n = mean_.template tail<4>();

    // 3. Kinematics: FK of every frame, frame velocities (Eq. 5), the tool Jacobian.
    chain_.forward_kinematics(q, data_);
    chain_.frame_velocities(qdot_now, data_);
    chain_.tool_jacobian(data_, J_);
    Vector4 q_tool = rotation_to_quat(data_.R_tool);
    if (q_tool.dot(q_n) < Scalar(0)) q_tool = -q_tool;  // the hemisphere of the target (same rotation)
    if (!detail::all_finite_values(data_.p_tool) || !detail::all_finite_values(q_tool))
      return fail(ControlStatus::kNumericalFailure);

    // 4. Avoidance: the arm's capsules (Eqs. 7–14), then the attached ones.
    avoidance_.evaluate(chain_, data_, obstacles, num_obstacles);
    const AvoidanceResult<Scalar, dof>& ar = avoidance_.result();
    if (ar.status == AvoidanceStatus::kInvalidInput || ar.status == AvoidanceStatus::kCapacityExceeded)
      return fail(ControlStatus::kNumericalFailure);
    qdot0_ = ar.qdot0;
    Scalar esf_min = ar.esf_min;
    bool esf_exact = ar.esf_min_exact;
    int closest_capsule = ar.closest_capsule;
    int closest_obstacle = ar.closest_obstacle;
    Scalar closest_distance = ar.closest_capsule >= 0 ? ar.closest.distance : Eigen::NumTraits<Scalar>::highest();
    const Scalar rho0 = settings_.adaptation.rho0;
    for (int c = 0; c < num_attached_; ++c) {
      const AttachedCapsule<Scalar>& ac = attached_[static_cast<std::size_t>(c)];
      MovingCapsule<Scalar> cap;
      cap.a = data_.p_tool + data_.R_tool * ac.p0_tool;
      cap.b = data_.p_tool + data_.R_tool * ac.p1_tool;
      cap.radius = ac.radius;
      cap.velocity_a = chain_.point_velocity(data_, dof, cap.a);
      cap.omega = data_.w[static_cast<std::size_t>(dof)];
      const CapsuleAxis<Scalar> axis = prepare_capsule(cap);
      for (int o = 0; o < num_obstacles; ++o) {
        const LinkEsf<Scalar> e = link_esf(axis, obstacles[o], settings_.avoidance.alpha);
        if (e.status == EsfStatus::kInvalidInput) return fail(ControlStatus::kNumericalFailure);
        // An attached pair below the arm's minimum is the overall minimum, exactly: the arm's pairs are all
        // at or above its ESF_min, which is exact or a certified lower bound.
        if (e.esf < esf_min) {
          esf_min = e.esf;
          esf_exact = true;
          closest_capsule = num_arm_capsules + c;
          closest_obstacle = o;
          closest_distance = e.distance;
        }
        if (e.esf <= rho0) {  // Eq. (12), then Eqs. (13)–(14) with the Jacobian of the point S on the tool frame
          const Vector3 dp = repulsive_displacement(e.esf, e.gradient, rho0, settings_.avoidance.eta);
          chain_.point_jacobian(data_, dof, e.point, Jp_);
          qdot0_.noalias() += settings_.avoidance.k_v * (Jp_.transpose() * dp);
        }
      }
    }
    if (!detail::all_finite_values(qdot0_)) return fail(ControlStatus::kNumericalFailure);

    // 5. The tube of Eq. (16): x, y, z against λσ of their variances; the orientation angle against
    //    λσ_θ, σ_θ = 2 sqrt(tr(P Σ_q P)), P = I − q_n q_nᵀ (the spread of the rotation angle of a
    //    quaternion perturbed in the tangent space of q_n, to first order).
    const Scalar lambda = settings_.adaptation.lambda;
    const Scalar tiny = Eigen::NumTraits<Scalar>::epsilon();
    Vector6 e = pose_error(data_.p_tool, q_tool, x_n, q_n);
    Vector4 violation;
    for (int i = 0; i < 3; ++i) {
      const Scalar sigma = sqrt(cov_(i, i) > Scalar(0) ? cov_(i, i) : Scalar(0));
      violation(i) = abs(e(i)) / (lambda * sigma + tiny);
    }
    {
      const Eigen::Matrix<Scalar, 4, 4> sq = cov_.template bottomRightCorner<4, 4>();
      Scalar tangent = sq.trace() - q_n.dot(sq * q_n);
      if (!(tangent > Scalar(0))) tangent = Scalar(0);
      const Scalar sigma_theta = Scalar(2) * sqrt(tangent);
      violation(3) = quat_angle(q_tool, q_n) / (lambda * sigma_theta + tiny);
    }
    const bool outside = violation.maxCoeff() > Scalar(1);

    // 6. The k table (policy).
    KDecision<Scalar> kd;
    if (settings_.policy == ControlPolicy::kPaper) {
      kd = adaptation_.update(esf_min, outside, dt);
    } else if (settings_.policy == ControlPolicy::kClikOnly) {
      kd.k = Scalar(1);
      kd.use_avoidance = true;
      kd.mode = esf_min <= rho0 ? ControlMode::kNullSpace : ControlMode::kTask;
    } else {
      kd.k = Scalar(1);
      kd.use_avoidance = false;
      kd.mode = ControlMode::kTask;
    }

    // 7. CLIK: v = K_e e + ẋ_n, q̇ = q̇0 + k J† (v − J q̇0) (Eq. 15; q̇0 = 0 without avoidance).
    Vector6 ff = Vector6::Zero();
    if (settings_.clik.feed_forward) {
      const Scalar rate = settings_.model_time_rate * time_rate_;
      ff.template head<3>() = rate * dmean_.template head<3>();
      const Vector4 qdot_n = rate * dmean_.template tail<4>();
      ff.template tail<3>() = angular_velocity_from_quaternion_rate(q_n, qdot_n);
    }
    const Vector6 v = task_velocity(e, ff, settings_.clik);
    if (!dls_.factor(J_, settings_.clik)) return fail(ControlStatus::kNumericalFailure);
    JointVector qdot = JointVector::Zero();
    if (kd.mode != ControlMode::kStop) qdot = eq15(dls_, v, qdot0_, kd);

    // 8. Limits: with saturate_joint_limits, the task solved again without the joints a position limit
    //    holds; then the acceleration bound; then no motion past a position limit within dt, and one uniform
    //    scale for the speed limits (the limits win over the acceleration bound).
    int limited = 0;
    const JointVector& lo = chain_.position_lower();
    const JointVector& hi = chain_.position_upper();
    if (settings_.saturate_joint_limits && kd.mode != ControlMode::kStop) limited = saturate(q, dt, v, kd, qdot);
    // The acceleration bound: |q̇_i − q̇_last,i| ≤ joint_acceleration_limit · dt, one scale for every joint.
    Scalar accel_scale = Scalar(1);
    {
      const Scalar max_change = settings_.joint_acceleration_limit * dt;  // +inf: no bound
      for (int i = 0; i < dof; ++i) {
        const Scalar d = abs(qdot(i) - qdot_last_(i));
        if (d * accel_scale > max_change) accel_scale = max_change / d;
      }
      if (accel_scale < Scalar(1)) qdot = qdot_last_ + accel_scale * (qdot - qdot_last_);
    }
    for (int i = 0; i < dof; ++i) {
      const Scalar room_up = (hi(i) - q(i)) / dt, room_down = (lo(i) - q(i)) / dt;  // allowed rates
      Scalar allowed = qdot(i);
      if (qdot(i) > room_up) {
        allowed = room_up > Scalar(0) ? room_up : Scalar(0);
      } else if (qdot(i) < room_down) {
        allowed = room_down < Scalar(0) ? room_down : Scalar(0);
      }
      if (allowed != qdot(i)) {  // (a joint already held by the saturation is not counted twice)
        qdot(i) = allowed;
        ++limited;
      }
    }
    Scalar scale = Scalar(1);
    for (int i = 0; i < dof; ++i) {
      const Scalar a = abs(qdot(i));
      if (a * scale > velocity_limit_(i)) scale = velocity_limit_(i) / a;
    }
    if (scale < Scalar(1)) {
      qdot *= scale;
      for (int i = 0; i < dof; ++i) {  // the product may round one ulp past the limit
        if (qdot(i) > velocity_limit_(i)) qdot(i) = velocity_limit_(i);
        if (qdot(i) < -velocity_limit_(i)) qdot(i) = -velocity_limit_(i);
      }
    }
    if (!detail::all_finite_values(qdot)) return fail(ControlStatus::kNumericalFailure);

    cmd_.qdot = qdot;
    cmd_.mode = kd.mode;
    cmd_.status = status;
    cmd_.k = kd.k;
    cmd_.tube_reset = kd.tube_reset;
    cmd_.esf_min = esf_min;
    cmd_.esf_min_exact = esf_exact;
    cmd_.closest_capsule = closest_capsule;
    cmd_.closest_obstacle = closest_obstacle;
    cmd_.closest_distance = closest_distance;
    cmd_.target_position = x_n;
    cmd_.target_orientation = q_n;
    cmd_.target_covariance = cov_;
    cmd_.tube_violation = violation;
    cmd_.outside_tube = outside;
    cmd_.tool_position = data_.p_tool;
    cmd_.tool_orientation = q_tool;
    cmd_.pose_error = e;
    cmd_.damping = dls_.damping();
    cmd_.sigma_min = dls_.sigma_min();
    cmd_.velocity_scale = scale;
    cmd_.acceleration_scale = accel_scale;
    cmd_.position_limited_joints = limited;
    qdot_last_ = qdot;
    return cmd_;
  }

  /// Eq. (15) by the policy's k: q̇0 + k J† (v − J q̇0), the position rows only with keep_orientation, and
  /// k J† v without avoidance, on a factored solver.
  JointVector eq15(const DlsSolver<Scalar, dof>& solver, const Vector6& v, const JointVector& qdot0,
                   const KDecision<Scalar>& kd) const noexcept {
    if (!kd.use_avoidance) return kd.k * solver.solve(v);
    if (!settings_.keep_orientation) return solver.command(v, qdot0, kd.k);
    Vector6 k_rows;
    k_rows << kd.k, kd.k, kd.k, Scalar(1), Scalar(1), Scalar(1);
    return solver.command(v, qdot0, k_rows);
  }

  /// Saturation in the null space: joints that would pass a position limit within dt are held at what the
  /// limit allows (q̇_i = 0 or the rate that reaches the limit), their share of the task, J_H q̇_H, is taken
  /// off v, and Eq. (15) is solved again over the free joints (J with the held columns zeroed, q̇0 without the
  /// held joints); repeated while a free joint passes a limit (at most dof times). Returns the number held.
  int saturate(const JointVector& q, const Scalar& dt, const Vector6& v, const KDecision<Scalar>& kd,
               JointVector& qdot) noexcept {
    const JointVector& lo = chain_.position_lower();
    const JointVector& hi = chain_.position_upper();
    JointVector held = JointVector::Zero();  // 1 for a held joint
    JointVector held_rate = JointVector::Zero();
    int count = 0;
    for (int round = 0; round < dof; ++round) {
      bool more = false;
      for (int i = 0; i < dof; ++i) {
        if (held(i) != Scalar(0)) continue;
        const Scalar room_up = (hi(i) - q(i)) / dt, room_down = (lo(i) - q(i)) / dt;
        if (qdot(i) > room_up) {
          held_rate(i) = room_up > Scalar(0) ? room_up : Scalar(0);
        } else if (qdot(i) < room_down) {
          held_rate(i) = room_down < Scalar(0) ? room_down : Scalar(0);
        } else {
          continue;
        }
        held(i) = Scalar(1);
        ++count;
        more = true;
      }
      if (!more || count >= dof) break;
      Js_ = J_;
      JointVector q0_free = qdot0_;
      for (int i = 0; i < dof; ++i)
        if (held(i) != Scalar(0)) {
          Js_.col(i).setZero();
          q0_free(i) = Scalar(0);
        }
      if (!dls_saturated_.factor(Js_, settings_.clik)) break;        // the clamps of step 8 still hold
      qdot = eq15(dls_saturated_, v - J_ * held_rate, q0_free, kd);  // held joints: 0 (zero columns)
    }
    for (int i = 0; i < dof; ++i)
      if (held(i) != Scalar(0)) qdot(i) = held_rate(i);
    return count;
  }

  ReactiveControllerSettings<Scalar> settings_;
  Chain chain_;
  Gmr8 tp_gmr_;
  typename Gmr8::Workspace ws_;
  KAdaptation<Scalar> adaptation_;
  WholeArmAvoidance<Model, Scalar> avoidance_;
  DlsSolver<Scalar, dof> dls_;
  DlsSolver<Scalar, dof> dls_saturated_;  ///< the solve over the free joints (saturate_joint_limits)
  typename Chain::Data data_;
  typename Chain::Jacobian J_;
  typename Chain::Jacobian Js_;
  typename Chain::LinearJacobian Jp_;
  std::vector<AttachedCapsule<Scalar>> attached_;
  int num_attached_ = 0;
  int frames_ = 0;
  Scalar time_rate_ = Scalar(1);  ///< set_time_rate(): the caller's model-time rate this cycle
  JointVector velocity_limit_ = JointVector::Zero();
  JointVector qdot_last_ = JointVector::Zero();
  JointVector qdot0_ = JointVector::Zero();
  typename Gmr8::OutVector mean_;
  typename Gmr8::OutMatrix cov_;
  typename Gmr8::Jacobian dmean_;
  Command cmd_;
};

}  // namespace rlfd
