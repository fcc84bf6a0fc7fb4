#pragma once
// One trial of rlfd_pick_and_pour --sim mujoco with its files' rows (mujoco_trials.cpp): the MuJoCo loop
// (mujoco_simulation.hpp) in its own translation unit, so that trials.cpp, which runs the kinematic
// loop, compiles as it does without MuJoCo and the kinematic default's output stays the same.

#include "criteria.hpp"
#include "runner.hpp"
#include "scenarios.hpp"
#include "simulation.hpp"

#include <string>

namespace pick_and_pour {

struct MujocoTiming;

/// What a MuJoCo trial gives trials.cpp.
struct MujocoTask {
  TrialResult result;       ///< the kinematic criteria on the measured motion
  PhysicalOutcome physics;  ///< the physical criteria
  std::string worst_mesh;   ///< where the mesh clearance came closest to the capsule clearance
  std::string cycles;       ///< its cycles.csv rows, the physical columns included
};

/// Runs trial `setup` with `controller` in a MuJoCo plant loaded from opt.urdf; `prefix` starts every
/// cycles.csv row and `max_spheres` is the number of obstacle columns.
MujocoTask run_mujoco_task(const Options& opt, const Learned& learned, const Chain& chain, const Scene& scene,
                           const JointVector& q0, const SimSettings& sim, const TrialSetup& setup,
                           rlfd::ControlPolicy controller, const std::string& prefix, int max_spheres);

}  // namespace pick_and_pour
