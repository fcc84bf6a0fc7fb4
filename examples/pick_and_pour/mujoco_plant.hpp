#pragma once
// The MuJoCo plant of the pick-and-pour experiment (rlfd_pick_and_pour --sim mujoco): the YuMi loaded
// from its URDF (assets/yumi/yumi_mujoco.urdf, the robot's coarse collision meshes), a table, a can
// holding water spheres, an open bucket and the obstacles, stepped by MuJoCo's dynamics with gravity
// and contacts. This header does not include MuJoCo's: only mujoco_plant.cpp does.
//
// Modelling choices (docs/pick-and-pour.md, "MuJoCo"):
//  - The arms are driven by position servos on the controller's integrated joint positions q_ref
//    (q_ref ← q_ref + q̇·dt each cycle), with the velocity q̇ as feed-forward and gravity compensation:
//    τ = kp (q_ref − q) + kv (q̇ − q̇_measured) + bias(q, q̇). A position servo does not drift from the
//    path the controller integrates (a velocity servo's error integrates), and its stiffness is a real
//    robot's, so a contact pushes the arm off that path and the controller sees it in the measured q.
//  - The grasp is a weld constraint (MuJoCo's default stiffness, solref 0.02 s) switched on at the grasp time, holding the can at its pose
//    relative to the gripper at that instant. The YuMi Smart Gripper opens to 50 mm and the can is
//    66 mm wide: the fingers cannot close on it. The gripper and the can do not collide.
//  - The can is a 12-sided prism of thin boxes on a disc; the water is spheres on three slide joints
//    (frictionless, so they do not need to roll, with a linear drag); the bucket is a 16-sided open prism, a mocap body
//    that follows the scenario's bucket path; every obstacle sphere is a mocap body on its path.
//  - MuJoCo reports the distance of every geom pair closer than its margin: the obstacles have a
//    margin (and an equal gap, so that only touching pairs push), which gives the mesh clearance of
//    the arm, the gripper and the can to each obstacle. Meshes collide as their convex hulls.

#include "criteria.hpp"
#include "scenarios.hpp"
#include "task.hpp"

#include "rlfd/safety/esf.hpp"

#include <array>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace pick_and_pour {

/// Settings of the MuJoCo scene.
struct PlantSettings {
  double timestep = 0.001;      ///< physics step [s]; a control period is a whole number of them
  double kp = 3000;             ///< [N·m/rad] position gain of the arm servos
  double kv = 100;              ///< [N·m·s/rad] velocity gain (as implicit joint damping)
  double margin = 0.1;          ///< [m] obstacle geoms report distances below this
  int water = 100;              ///< number of water spheres
  double water_radius = 0.006;  ///< [m]
  /// [N·s/m] the water's linear drag (the damping of its slide joints; 0.18 s time constant for a 0.9 g
  /// sphere): frictionless spheres without it slide out of a tipped can faster than water pours, and
  /// overshoot the bucket (docs/pick-and-pour.md, "MuJoCo").
  double water_drag = 0.005;
  double wall = 0.003;  ///< [m] the can's wall thickness
};

/// Where a robot mesh protrudes from rlfd's capsules: the largest distance of a mesh vertex outside
/// every capsule of the arm (negative: every vertex is inside, by at least that much).
struct MeshProtrusion {
  std::string geom;                                              ///< the mesh's body name
  double protrusion = -std::numeric_limits<double>::infinity();  ///< [m]
  Vector3 vertex = Vector3::Zero();  ///< the worst vertex in the base frame (at the configuration checked)
  int capsule = -1;                  ///< the capsule nearest to that vertex
};

/// The water spheres: in the can, in the bucket, elsewhere.
struct WaterCount {
  int in_can = 0, in_bucket = 0, outside = 0;
};

/// The mesh clearance of one instant: the smallest distance between an arm, gripper or can geom and
/// an obstacle sphere among the pairs closer than the margin (+inf when none is).
struct MeshClearance {
  double distance = std::numeric_limits<double>::infinity();
  int geom = -1;      ///< the robot or can geom of the minimum
  int obstacle = -1;  ///< the obstacle sphere of the minimum
  int contacts = 0;   ///< pairs touching (distance ≤ 0)
};

/// The MuJoCo scene of one trial and its stepping. Construction loads and checks the robot; reset()
/// builds a trial's scene. Errors in the scene files throw std::runtime_error with one line naming the file.
class MujocoPlant {
 public:
  MujocoPlant(const std::string& urdf_path, const PlantSettings& settings = {});
  ~MujocoPlant();
  MujocoPlant(const MujocoPlant&) = delete;
  MujocoPlant& operator=(const MujocoPlant&) = delete;

  /// Builds the scene of `trial` (the can and the bucket where it places them, its obstacles), sets
  /// the left arm to q0 and the right arm to its parked pose, and lets the water settle for `settle` s.
  void reset(const Scene& scene, const TrialSetup& trial, const JointVector& q0, double settle = 0.3);
  /// The MJCF text of the current scene (after reset).
  const std::string& scene_xml() const;

  /// The left arm's measured joint positions (rlfd's physical order).
  JointVector q() const;
  /// Moves the obstacle spheres (mocap bodies) and the bucket to where they are at this instant.
  void set_obstacles(const std::vector<rlfd::Obstacle<double>>& spheres);
  void set_bucket(const Vector2& xy);
  /// First half of a physics step: positions, collisions and contacts at the current state.
  void begin_step();
  /// Second half: the left arm's servos track q_ref with feed-forward qdot_ref, then integrate.
  void end_step(const JointVector& q_ref, const JointVector& qdot_ref);
  /// The mesh clearance from the contacts of the last begin_step(): of the left arm and its gripper,
  /// and of the can when `with_can`; the contacts count the can's always.
  MeshClearance mesh_clearance(bool with_can) const;
  /// The body name of geom g.
  std::string geom_body(int g) const;
  /// The distance from a sphere to the surface of mesh geom g, from its triangles (not MuJoCo's MPR
  /// estimate, which can be lower by a few millimetres); for a sphere outside the mesh's hull.
  double mesh_sphere_distance(int g, const Vector3& center, double radius) const;
  /// The left arm's and gripper's mesh clearance from their triangles, over the pairs of the last
  /// begin_step() within the margin (+inf when none is); `obstacles` as given to set_obstacles().
  MeshClearance exact_arm_clearance(const std::vector<rlfd::Obstacle<double>>& obstacles) const;

  /// Switches the grasp weld on at the current relative pose of the gripper and the can.
  void engage_grasp();
  bool grasp_engaged() const;
  /// The can's pose as the physics has it.
  CanPose can_pose(const Scene& scene) const;
  /// Distance of the can's origin from where the weld holds it [m] (0 before the grasp).
  double grasp_slip() const;
  /// The water spheres by where they are.
  WaterCount water(const Scene& scene, const Vector2& bucket) const;
  int water_count() const;

  /// How far each of the left arm's meshes protrudes from rlfd's capsules (vertices against the
  /// capsules at the current configuration; the meshes are rigid in their links, so any will do).
  std::vector<MeshProtrusion> capsule_protrusions() const;
  double timestep() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The URDF of the project's copy of the YuMi (examples/pick_and_pour/assets/yumi), set by CMake.
std::string default_yumi_urdf();

}  // namespace pick_and_pour
