#pragma once
/// \file
/// The k adaptation of the paper, Eqs. (15)–(17), as a small state machine: from ESF_min (the
/// smallest elementary safety field over the arm and the obstacles) and whether the end effector is
/// inside its tolerance tube (Eq. 16), it picks the row of the k table and the k of Eq. (15),
///
///     q̇ = k q̇_T + (I − k J†J) q̇0.
///
/// | row (first that applies wins)  | mode       | k                                          | q̇0 used |
/// |--------------------------------|------------|--------------------------------------------|---------|
/// | ESF_min not finite              | kStop      | 0 (q̇ = 0)                                  | –       |
/// | ESF_min ≤ 0                     | kStop      | 0, q̇ = 0 (protective stop, the default)    | –       |
/// |                                 | kVariant   | 0, q̇ = q̇0 (ContactPolicy::kEvadeOnly)      | yes     |
/// | ESF_min ≤ ρ1, outside the tube  | kVariant   | target 1 (the tube reset of the paper)     | yes     |
/// | ESF_min ≤ ρ1                    | kVariant   | Eq. (17): k_last · ESF_min / ESF_min_last  | yes     |
/// | ρ1 < ESF_min ≤ ρ0               | kNullSpace | target 1 (standard CLIK)                   | yes     |
/// | ESF_min > ρ0                    | kTask      | target 1, task only                        | no      |
///
/// Decisions the paper leaves open:
/// - Eq. (17) is guarded: on the first cycle, and whenever ESF_min_last ≤ 0 or is not finite, the ratio
///   is taken as 1 (k = k_last); the result is clamped into [0, 1] (after a tube reset a rising ESF_min
///   would otherwise push it above 1).
/// - The tube reset wins over Eq. (17) (the task constraint holds, as in the paper), but not over the
///   protective stop.
/// - k never jumps up: a target above k_last is approached at the rate 1/recovery_time per second
///   (k rises from 0 to 1 in recovery_time), so q̇ stays continuous when the danger has passed or on a
///   tube reset. k falls at once (Eq. (17) follows ESF_min, which is continuous in time). With
///   recovery_time = 0, k snaps to its target.
/// - In the kTask and kNullSpace rows while k < 1 (recovering), Eq. (15) is used with that k.
///
/// noexcept and allocation-free; the constructor validates the parameters (throws, naming them).

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"

#include <cstdint>

namespace rlfd {

/// The row of the k table a control cycle used.
enum class ControlMode : std::uint8_t {
  kTask = 0,       ///< ESF_min > ρ0: the task alone (no avoidance term)
  kNullSpace = 1,  ///< ρ1 < ESF_min ≤ ρ0: standard CLIK, q̇ = q̇_T + (I − J†J) q̇0
  kVariant = 2,    ///< ESF_min ≤ ρ1: the variant CLIK of Eq. (15) with k of Eq. (17)
  kStop = 3,       ///< protective stop (ESF_min ≤ 0, or a bad input): q̇ = 0
};

/// Name of a ControlMode ("task", "null_space", "variant", "stop").
inline const char* to_string(ControlMode m) noexcept {
  switch (m) {
    case ControlMode::kTask: return "task";
    case ControlMode::kNullSpace: return "null_space";
    case ControlMode::kVariant: return "variant";
    case ControlMode::kStop: return "stop";
  }
  return "unknown";
}

/// What the controller does when an obstacle touches the arm (ESF_min ≤ 0).
enum class ContactPolicy : std::uint8_t {
  kProtectiveStop = 0,  ///< q̇ = 0 (the default)
  kEvadeOnly = 1,       ///< k = 0: q̇ = q̇0, the avoidance motion alone
};

/// The thresholds of the k table (metres of ESF, seconds). Paper: ρ0 = 0.3, ρ1 = 0.2, λ = 1.
template <typename Scalar>
struct KAdaptationParams {
  Scalar rho0 = Scalar(0.3);           ///< ρ0: above it the task runs alone
  Scalar rho1 = Scalar(0.2);           ///< ρ1: at or below it the variant CLIK with Eq. (17)
  Scalar lambda = Scalar(1);           ///< λ of Eq. (16): the tube is x_n ± λ σ_n
  Scalar recovery_time = Scalar(0.5);  ///< k rises from 0 to 1 in this time at most (0: snaps)
  ContactPolicy on_contact = ContactPolicy::kProtectiveStop;

  /// Throws std::invalid_argument naming the first bad parameter.
  void validate(const char* where = "KAdaptationParams") const {
    check_argument(detail::is_finite_value(rho1) && rho1 > Scalar(0), where, ": rho1 must be finite and > 0 (got ",
                   rho1, ")");
    check_argument(detail::is_finite_value(rho0) && rho0 >= rho1, where,
                   ": rho0 must be finite and >= rho1 (got rho0 = ", rho0, ", rho1 = ", rho1, ")");
    check_argument(detail::is_finite_value(lambda) && lambda > Scalar(0), where,
                   ": lambda must be finite and > 0 (got ", lambda, ")");
    check_argument(detail::is_finite_value(recovery_time) && recovery_time >= Scalar(0), where,
                   ": recovery_time must be finite and >= 0 (got ", recovery_time, ")");
  }
};

/// One cycle's choice.
template <typename Scalar>
struct KDecision {
  ControlMode mode = ControlMode::kTask;
  Scalar k = Scalar(1);        ///< k of Eq. (15), in [0, 1]
  bool use_avoidance = false;  ///< q̇0 enters the command
  bool tube_reset = false;     ///< the end effector was outside the tube: k's target was 1
};

/// The k table as a state machine (k_last, ESF_min_last).
template <typename Scalar>
class KAdaptation {
 public:
  explicit KAdaptation(const KAdaptationParams<Scalar>& params = {}) : params_(params) {
    params_.validate("KAdaptation");
    reset();
  }

  /// Back to the initial state: k_last = 1, no ESF_min_last.
  void reset() noexcept {
    k_last_ = Scalar(1);
    esf_last_ = Scalar(0);
    have_last_ = false;
  }

  /// One cycle: ESF_min now, whether the end effector is outside the tube (Eq. 16), the cycle time dt
  /// (for the recovery ramp; a non-finite or negative dt counts as 0). Updates k_last and ESF_min_last.
  KDecision<Scalar> update(const Scalar& esf_min, bool outside_tube, const Scalar& dt) noexcept {
    KDecision<Scalar> d;
    const Scalar step = detail::is_finite_value(dt) && dt > Scalar(0) ? dt : Scalar(0);
    if (!detail::is_finite_value(esf_min)) {
      d.mode = ControlMode::kStop;
      d.k = Scalar(0);
      remember(Scalar(0), esf_min);
      return d;
    }
    if (esf_min <= Scalar(0)) {
      d.k = Scalar(0);
      if (params_.on_contact == ContactPolicy::kEvadeOnly) {
        d.mode = ControlMode::kVariant;
        d.use_avoidance = true;
      } else {
        d.mode = ControlMode::kStop;
      }
      remember(d.k, esf_min);
      return d;
    }
    Scalar target = Scalar(1);
    if (esf_min <= params_.rho1) {
      d.mode = ControlMode::kVariant;
      d.use_avoidance = true;
      if (outside_tube) {
        d.tube_reset = true;
      } else {
        target = eq17(esf_min);
      }
    } else if (esf_min <= params_.rho0) {
      d.mode = ControlMode::kNullSpace;
      d.use_avoidance = true;
    } else {
      d.mode = ControlMode::kTask;
    }
    d.k = ramp(target, step);
    remember(d.k, esf_min);
    return d;
  }

  /// Eq. (17) from the current state: k_last · ESF_min / ESF_min_last clamped into [0, 1] (ratio 1
  /// on the first cycle or when ESF_min_last ≤ 0).
  Scalar eq17(const Scalar& esf_min) const noexcept {
    Scalar k = k_last_;
    if (have_last_ && detail::is_finite_value(esf_last_) && esf_last_ > Scalar(0)) k = k_last_ * (esf_min / esf_last_);
    if (!(k >= Scalar(0))) k = Scalar(0);  // also NaN
    if (k > Scalar(1)) k = Scalar(1);
    return k;
  }

  const KAdaptationParams<Scalar>& params() const noexcept { return params_; }
  Scalar k_last() const noexcept { return k_last_; }
  /// ESF_min of the last update() (meaningful when has_last()).
  Scalar esf_min_last() const noexcept { return esf_last_; }
  bool has_last() const noexcept { return have_last_; }

 private:
  Scalar ramp(const Scalar& target, const Scalar& dt) const noexcept {
    if (!(target > k_last_)) return target;  // falls at once
    if (!(params_.recovery_time > Scalar(0))) return target;
    const Scalar limit = k_last_ + dt / params_.recovery_time;
    return target < limit ? target : limit;
  }
  void remember(const Scalar& k, const Scalar& esf) noexcept {
    k_last_ = k;
    esf_last_ = esf;
    have_last_ = true;
  }

  KAdaptationParams<Scalar> params_;
  Scalar k_last_ = Scalar(1);
  Scalar esf_last_ = Scalar(0);
  bool have_last_ = false;
};

}  // namespace rlfd
