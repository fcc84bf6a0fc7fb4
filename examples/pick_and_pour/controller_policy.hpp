#pragma once
// The library's reactive controller (control/reactive_controller.hpp) as the simulation's policy.

#include "controller_settings.hpp"
#include "simulation.hpp"
#include "task.hpp"

#include "rlfd/control/reactive_controller.hpp"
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
      : controller_(model, controller_settings(policy, options)), can_(can_capsule(scene)) {}

  void reset() {
    controller_.reset();
    controller_.detach_all();
  }
  void set_frames(const std::array<Frame, kNumFrames>& frames) { frame_status_ = controller_.update_frames(frames.data(), kNumFrames); }
  void attach_can() { controller_.attach_capsule(can_.p0, can_.p1, can_.radius); }
  const PolicyCommand& step(double t, const JointVector& q, const rlfd::Obstacle<double>* obstacles, int count, double dt) {
    const Controller::Command& c = controller_.step(t, q, obstacles, count, dt);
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
  Controller controller_;
  CanCapsule can_;
  PolicyCommand cmd_;
  rlfd::ControlStatus frame_status_ = rlfd::ControlStatus::kOk;
};

}  // namespace pick_and_pour
