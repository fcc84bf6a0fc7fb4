#pragma once
// The settings of the library's reactive controller (control/reactive_controller.hpp) for this
// experiment: the paper's k table (ρ0 = 0.3 m, ρ1 = 0.2 m, λ = 1), the options the runner exposes, the
// two baselines, and the can as a capsule attached to the tool.

#include "task.hpp"

#include "rlfd/control/reactive_controller.hpp"

#include <cmath>
#include <vector>

namespace pick_and_pour {

using Controller = rlfd::ReactiveController<Arm, double>;

/// The controllers compared: the paper's, and the two baselines.
inline const std::vector<rlfd::ControlPolicy>& all_controllers() {
  static const std::vector<rlfd::ControlPolicy> c{rlfd::ControlPolicy::kPaper, rlfd::ControlPolicy::kClikOnly,
                                                  rlfd::ControlPolicy::kNoAvoidance};
  return c;
}

/// What the experiment sets beyond the paper's k table (flags of rlfd_pick_and_pour).
struct ControllerOptions {
  /// ESF_min ≤ 0: true = k = 0 and evade (q̇ = q̇0), false = the paper's protective stop (q̇ = 0).
  /// Deviation: evading is the default, since the scripted obstacles never stop and a stopped arm is hit.
  bool evade_on_contact = true;
  /// [s] k's ramp back to 1 (control/k_adaptation.hpp). The paper sets k = 1 at once when the end
  /// effector leaves the tube; 20 ms (20 cycles at 1 kHz) only takes the step out of it.
  double recovery_time = 0.02;
  /// The variant CLIK keeps the orientation rows at k = 1 (ReactiveControllerSettings::keep_orientation),
  /// so that the carried can evades upright. false: the paper's Eq. (15), every row relaxed by k.
  bool keep_orientation = true;
  /// The task clock (control/task_clock.hpp): the model time the controller's GMR is evaluated at
  /// advances at the rate f(k), so that the task waits while the arm evades. false: the paper's clock
  /// (the model time is the time since the start of the trial).
  bool task_clock = true;
  /// [s] the task clock's resume ramp, from stopped to full rate: long enough for an arm pushed off the
  /// path to return before the task goes on (0.3 s: crowd success 5–12 points lower over 100 trials, two seeds).
  double clock_resume_time = 1.0;
  /// [rad] the joint-limit margin (ControllerPolicy): within it, a push away from the limit in the null
  /// space of the tool task; 0: none (the controller alone only stops a joint at its limit, and a task
  /// that needs that joint then drifts: the YuMi's shoulder joint 2 works 15° from its lower limit).
  double joint_limit_margin = 20 * kDeg;
  double joint_limit_gain = 20.0;  ///< [rad/s] that push at the limit
  /// The controller's saturation in the null space (ReactiveControllerSettings::saturate_joint_limits): a
  /// joint its position limit stops is held and the task solved again over the others.
  bool saturate_joint_limits = false;
  /// [s] the ESF's velocity gain, Eq. (7): the look-ahead on an approaching obstacle. The paper's α is
  /// its 30 ms cycle; 60 ms sees an obstacle at 1 m/s 6 cm ahead.
  double alpha = 0.06;
  double eta = 50;  ///< η of Eq. (12) (the library's default)
  /// [rad/s²] ReactiveControllerSettings::joint_acceleration_limit (+inf: none). Without it the evasion
  /// commands velocity steps (the TCP's acceleration reaches hundreds of m/s² when k falls) and the
  /// water of a carried can is thrown out; 40 rad/s² keeps the TCP's acceleration (averaged over 10 ms)
  /// near 20 m/s² (docs/pick-and-pour.md).
  double joint_acceleration_limit = 40.0;
  /// [m/s] ClikParams::max_correction_speed (+inf: none): the return to the path after an evasion.
  double max_correction_speed = 0.5;
};

/// The controller's settings for this experiment: the paper's k table (ρ0 = 0.3 m, ρ1 = 0.2 m, λ = 1).
inline rlfd::ReactiveControllerSettings<double> controller_settings(rlfd::ControlPolicy policy,
                                                                    const ControllerOptions& o = {}) {
  rlfd::ReactiveControllerSettings<double> s;
  s.policy = policy;
  s.adaptation.rho0 = 0.3;
  s.adaptation.rho1 = 0.2;
  s.adaptation.lambda = 1.0;
  s.adaptation.recovery_time = o.recovery_time;
  s.adaptation.on_contact = o.evade_on_contact ? rlfd::ContactPolicy::kEvadeOnly : rlfd::ContactPolicy::kProtectiveStop;
  s.keep_orientation = o.keep_orientation;
  s.saturate_joint_limits = o.saturate_joint_limits;
  s.avoidance.alpha = o.alpha;
  s.avoidance.eta = o.eta;
  s.joint_acceleration_limit = o.joint_acceleration_limit;
  s.clik.max_correction_speed = o.max_correction_speed;
  s.obstacle_capacity = 32;
  s.attached_capsule_capacity = 2;
  return s;
}

/// The can as a capsule in the tool frame: it encloses the cylinder (radius r, height h, the TCP
/// grasp_height above the bottom) with a capsule of radius r + 0.007 whose segment ends where the
/// cylinder's rims are still inside the caps.
struct CanCapsule {
  Vector3 p0 = Vector3::Zero(), p1 = Vector3::Zero();
  double radius = 0;
};
inline CanCapsule can_capsule(const Scene& scene) {
  CanCapsule c;
  c.radius = scene.can_radius + 0.007;
  const double inset = std::sqrt(c.radius * c.radius - scene.can_radius * scene.can_radius);  // cap covers the rim
  c.p0 = Vector3(0.0, -scene.grasp_height + inset, 0.0);
  c.p1 = Vector3(0.0, scene.can_height - scene.grasp_height - inset, 0.0);
  return c;
}

}  // namespace pick_and_pour
