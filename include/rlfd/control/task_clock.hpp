#pragma once
/// \file
/// A task clock for a time-indexed task model (beyond the paper): the model time τ at which the GMR
/// target is evaluated advances at a rate that falls while the arm evades and resumes smoothly after,
/// so that the task waits for the arm instead of running on without it ("phase stopping"). The paper's
/// controller evaluates GMR at the wall-clock time t; with this clock it evaluates it at τ(t).
///
///     τ̇ = r,   r* = f(k) = clamp((k − k_stop) / (k_full − k_stop), 0, 1)
///     r falls to r* at once, and rises toward r* by at most dt / resume_time per cycle
///
/// k is the k of Eq. (15) the controller used in the cycle (the share of the task in the command; the
/// k table of control/k_adaptation.hpp): with k = 1 the clock runs at wall-clock rate (τ = t when k is
/// always 1), with k ≤ k_stop it stops, in between it runs at the linear rate f(k). It resumes from a
/// stop to full rate in resume_time at the earliest, so the target's velocity r·ẋ_n never jumps up.
///
/// ReactiveController takes τ as its t and r by set_time_rate(r), which scales its feed-forward to r ẋ_n.
/// A controller whose feed-forward v = K e + ẋ_n(t) assumes that the model time advances at one unit per
/// second gets controller_time() instead, so that, to first order, it tracks the clock's target with the
/// feed-forward scaled by r: evaluating at t' = τ − (1 − r)/K gives
///     K (x_n(t') − x) + ẋ_n(t') = K (x_n(τ) − x) + r ẋ_n(τ) + O(K ((1 − r)/K)² ẍ_n)
/// (exact when x_n is linear in time). At r = 1, t' = τ.
///
/// noexcept and allocation-free; the constructor validates the parameters (throws, naming them).

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"

namespace rlfd {

/// Parameters of TaskClock (seconds).
template <typename Scalar>
struct TaskClockParams {
  Scalar k_stop = Scalar(0);         ///< at or below this k the clock stops
  Scalar k_full = Scalar(1);         ///< at or above this k it runs at full rate; linear in between
  Scalar resume_time = Scalar(0.3);  ///< [s] the rate rises from 0 to 1 in this time at the earliest (0: at once)

  /// Throws std::invalid_argument naming the first bad parameter.
  void validate(const char* where = "TaskClockParams") const {
    check_argument(detail::is_finite_value(k_stop) && k_stop >= Scalar(0), where,
                   ": k_stop must be finite and >= 0 (got ", k_stop, ")");
    check_argument(detail::is_finite_value(k_full) && k_full > k_stop && k_full <= Scalar(1), where,
                   ": k_full must be in (k_stop, 1] (got k_full = ", k_full, ", k_stop = ", k_stop, ")");
    check_argument(detail::is_finite_value(resume_time) && resume_time >= Scalar(0), where,
                   ": resume_time must be finite and >= 0 (got ", resume_time, ")");
  }
};

/// The model time τ and its rate r.
template <typename Scalar>
class TaskClock {
 public:
  explicit TaskClock(const TaskClockParams<Scalar>& params = {}) : params_(params) {
    params_.validate("TaskClock");
    reset();
  }

  /// τ = tau0, r = 1.
  void reset(const Scalar& tau0 = Scalar(0)) noexcept {
    tau_ = detail::is_finite_value(tau0) ? tau0 : Scalar(0);
    rate_ = Scalar(1);
  }

  /// The rate the clock tends to for a k: f(k) above (0 for a k that is not a number).
  Scalar target_rate(const Scalar& k) const noexcept {
    if (!detail::is_finite_value(k)) return Scalar(0);
    const Scalar f = (k - params_.k_stop) / (params_.k_full - params_.k_stop);
    if (!(f > Scalar(0))) return Scalar(0);
    return f < Scalar(1) ? f : Scalar(1);
  }

  /// One cycle of length dt after a command with this k: the new rate (falls at once, rises by at most
  /// dt/resume_time), then τ += r·dt. A dt that is not finite or not > 0 leaves τ and r unchanged.
  /// Returns the new τ.
  Scalar advance(const Scalar& k, const Scalar& dt) noexcept {
    if (!detail::is_finite_value(dt) || !(dt > Scalar(0))) return tau_;
    const Scalar target = target_rate(k);
    if (target > rate_ && params_.resume_time > Scalar(0)) {  // rising: by at most dt/resume_time
      const Scalar limit = rate_ + dt / params_.resume_time;
      rate_ = target < limit ? target : limit;
    } else {  // falling (at once), or no ramp
      rate_ = target;
    }
    tau_ += rate_ * dt;
    return tau_;
  }

  /// The model time τ.
  Scalar time() const noexcept { return tau_; }
  /// The rate r of the last advance() (1 after reset()).
  Scalar rate() const noexcept { return rate_; }

  /// The time to pass to a controller whose feed-forward assumes rate 1 and whose task gain is `gain`
  /// [1/s]: τ − (1 − r)/gain (see the file comment). τ for a gain that is not finite or not > 0.
  Scalar controller_time(const Scalar& gain) const noexcept {
    if (!detail::is_finite_value(gain) || !(gain > Scalar(0))) return tau_;
    return tau_ - (Scalar(1) - rate_) / gain;
  }

  const TaskClockParams<Scalar>& params() const noexcept { return params_; }

 private:
  TaskClockParams<Scalar> params_;
  Scalar tau_ = Scalar(0);
  Scalar rate_ = Scalar(1);
};

}  // namespace rlfd
