#pragma once
// The library's reactive controller (control/reactive_controller.hpp) as the simulation's policy, on
// the task clock (control/task_clock.hpp) or on the trial's own clock.

#include "controller_settings.hpp"
#include "simulation.hpp"
#include "task.hpp"

#include "rlfd/control/reactive_controller.hpp"
#include "rlfd/control/task_clock.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/safety/esf.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace pick_and_pour {

/// The reactive controller behind the simulation's policy interface.
class ControllerPolicy {
 public:
  ControllerPolicy(const rlfd::TaskParameterizedGmm<double>& model, const Scene& scene, rlfd::ControlPolicy policy,
                   const ControllerOptions& options = {})
      : controller_(model, controller_settings(policy, options)),
        clock_(clock_params(options)),
        use_clock_(options.task_clock),
        limit_margin_(options.joint_limit_margin),
        limit_gain_(options.joint_limit_gain),
        can_(can_capsule(scene)) {}

  void reset() {
    controller_.reset();
    controller_.detach_all();
    clock_.reset(0.0);
    controller_.set_time_rate(1.0);
  }
  /// The model time of the next step() at trial time t: the task clock's, or t.
  double model_time(double t) const { return use_clock_ ? clock_.time() : t; }
  void set_frames(const std::array<Frame, kNumFrames>& frames) {
    frame_status_ = controller_.update_frames(frames.data(), kNumFrames);
  }
  void attach_can() { controller_.attach_capsule(can_.p0, can_.p1, can_.radius); }
  const PolicyCommand& step(double t, const JointVector& q, const rlfd::Obstacle<double>* obstacles, int count,
                            double dt) {
    // On the task clock the controller gets τ and the clock's rate, which scales its feed-forward.
    const double t_model = use_clock_ ? clock_.time() : t;
    if (use_clock_) controller_.set_time_rate(clock_.rate());
    const Controller::Command& c = controller_.step(t_model, q, obstacles, count, dt);
    if (use_clock_) clock_.advance(c.k, dt);
    cmd_.t_model = t_model;
    cmd_.qdot = c.qdot;
    if (limit_margin_ > 0 && !rlfd::is_failure(c.status) && c.mode != rlfd::ControlMode::kStop) add_limit_margin(q, dt);
    cmd_.mode = static_cast<int>(c.mode);
    cmd_.k = c.k;
    cmd_.esf_min = c.esf_min;
    cmd_.outside_tube = c.outside_tube;
    cmd_.target = c.target_position;
    cmd_.failure = rlfd::is_failure(c.status);
    return cmd_;
  }
  const Controller& controller() const { return controller_; }
  rlfd::ControlStatus frame_status() const { return frame_status_; }

 private:
  /// The joint-limit margin: q̇ += (I − J†J) q̇_L, q̇_L,i = gain · (margin − d_i)/margin away from a limit
  /// that joint i is within `margin` of (d_i its distance), then the controller's position and speed
  /// limits again. In the null space of the whole tool task, it changes neither the task nor k.
  void add_limit_margin(const JointVector& q, double dt) {
    const Controller::Chain& chain = controller_.chain();
    chain.tool_jacobian(controller_.kinematics(), J_);
    if (!dls_.factor(J_, controller_.settings().clik)) return;
    JointVector push = JointVector::Zero();
    const JointVector& lo = chain.position_lower();
    const JointVector& hi = chain.position_upper();
    for (int i = 0; i < Controller::dof; ++i) {
      const double d_lo = q(i) - lo(i), d_hi = hi(i) - q(i);
      if (d_lo < limit_margin_) push(i) += limit_gain_ * (limit_margin_ - d_lo) / limit_margin_;
      if (d_hi < limit_margin_) push(i) -= limit_gain_ * (limit_margin_ - d_hi) / limit_margin_;
    }
    if (push.isZero()) return;
    JointVector qdot = cmd_.qdot + push - dls_.solve(J_ * push);  // (I − J†J) push
    const JointVector limit = controller_.settings().velocity_limit_scale * chain.velocity_limit();
    for (int i = 0; i < Controller::dof;
         ++i) {  // the controller's limits: none crossed within dt, then one speed scale
      const double up = (hi(i) - q(i)) / dt, down = (lo(i) - q(i)) / dt;
      if (qdot(i) > up) qdot(i) = std::max(up, 0.0);
      if (qdot(i) < down) qdot(i) = std::min(down, 0.0);
    }
    double scale = 1;
    for (int i = 0; i < Controller::dof; ++i)
      if (std::abs(qdot(i)) * scale > limit(i)) scale = limit(i) / std::abs(qdot(i));
    cmd_.qdot = scale * qdot;
  }

  static rlfd::TaskClockParams<double> clock_params(const ControllerOptions& o) {
    rlfd::TaskClockParams<double> p;
    p.resume_time = o.clock_resume_time;
    return p;
  }

  Controller controller_;
  rlfd::TaskClock<double> clock_;
  bool use_clock_ = true;
  double limit_margin_ = 0, limit_gain_ = 0;
  rlfd::DlsSolver<double, Controller::dof> dls_;
  Controller::Chain::Jacobian J_;
  CanCapsule can_;
  PolicyCommand cmd_;
  rlfd::ControlStatus frame_status_ = rlfd::ControlStatus::kOk;
};

}  // namespace pick_and_pour
