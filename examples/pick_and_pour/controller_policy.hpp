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

#include <array>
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
        can_(can_capsule(scene)) {}

  void reset() {
    controller_.reset();
    controller_.detach_all();
    clock_.reset(0.0);
  }
  /// The model time of the next step() at trial time t: the task clock's, or t.
  double model_time(double t) const { return use_clock_ ? clock_.time() : t; }
  void set_frames(const std::array<Frame, kNumFrames>& frames) { frame_status_ = controller_.update_frames(frames.data(), kNumFrames); }
  void attach_can() { controller_.attach_capsule(can_.p0, can_.p1, can_.radius); }
  const PolicyCommand& step(double t, const JointVector& q, const rlfd::Obstacle<double>* obstacles, int count, double dt) {
    // On the task clock the controller gets controller_time(): its feed-forward then moves at the clock's rate.
    const double t_model = use_clock_ ? clock_.controller_time(controller_.settings().clik.gain_position) : t;
    const Controller::Command& c = controller_.step(t_model, q, obstacles, count, dt);
    if (use_clock_) clock_.advance(c.k, dt);
    cmd_.t_model = t_model;
    cmd_.qdot = c.qdot;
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
  static rlfd::TaskClockParams<double> clock_params(const ControllerOptions& o) {
    rlfd::TaskClockParams<double> p;
    p.resume_time = o.clock_resume_time;
    return p;
  }

  Controller controller_;
  rlfd::TaskClock<double> clock_;
  bool use_clock_ = true;
  CanCapsule can_;
  PolicyCommand cmd_;
  rlfd::ControlStatus frame_status_ = rlfd::ControlStatus::kOk;
};

}  // namespace pick_and_pour
