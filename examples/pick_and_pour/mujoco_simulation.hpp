#pragma once
// One trial in MuJoCo (rlfd_pick_and_pour --sim mujoco): the loop of simulation.hpp with the physics
// in place of q ← q + q̇·dt. The scenario's scripts (scenarios.hpp) move the obstacles and the bucket,
// the policy gives q̇ from the measured joint positions, the arm's servos track the integrated
// q_ref ← q_ref + q̇·dt (mujoco_plant.hpp), and both the kinematic criteria (criteria.hpp, on the
// measured motion) and the physical ones (PhysicalMonitor) are decided. At the grasp time the grasp is
// checked against the can where the physics has it and, if it holds, the weld is switched on and the
// policy is told to attach the can.
//
// Each cycle also records rlfd's capsule clearance (the arm's capsules and, while carried, the can's
// capsule that the controller attaches) beside MuJoCo's mesh clearance of the same geometry.

#include "controller_settings.hpp"
#include "criteria.hpp"
#include "mujoco_plant.hpp"
#include "scenarios.hpp"
#include "simulation.hpp"
#include "task.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

namespace pick_and_pour {

/// The model's task events the physical criteria need (on its clock).
struct MujocoTiming {
  double grasp = 0;       ///< the grasp time
  double pour_start = 0;  ///< the pour starts: water outside the can before this is spilled
  double pour_end = 0;    ///< the pour turns back upright: the can is held until this
};

/// One control cycle in MuJoCo, as cycles.csv stores it: the kinematic record and the physics.
struct MujocoCycleRecord {
  CycleRecord base;
  PhysicalState physics;
};

/// The result of a MuJoCo trial.
struct MujocoTrialResult {
  TrialResult kinematic;    ///< the criteria of simulation.hpp on the measured motion
  PhysicalOutcome physics;  ///< the physical criteria
  std::string worst_where;  ///< the mesh and obstacle of the smallest mesh − capsule clearance
};

/// The smallest clearance of rlfd's capsules to the obstacles: the arm's (FK in `data`) and, while
/// carried, the can's capsule in the tool frame.
inline double capsule_clearance(const Chain& chain, const Chain::Data& data, const Scene& scene, bool carried,
                                const std::vector<rlfd::Obstacle<double>>& obstacles) {
  double best = arm_clearance(chain, data, scene, nullptr, obstacles.data(), static_cast<int>(obstacles.size()));
  if (carried) {
    const CanCapsule can = can_capsule(scene);
    const Vector3 a = data.p_tool + data.R_tool * can.p0, b = data.p_tool + data.R_tool * can.p1;
    for (const auto& o : obstacles)
      best = std::min(best, capsule_sphere_clearance(a, b, can.radius, o.center, o.radius));
  }
  return best;
}

/// Runs one trial in `plant`. `on_cycle(const MujocoCycleRecord&)` is called every cycle.
template <typename Policy, typename OnCycle>
MujocoTrialResult run_mujoco_trial(const TrialSetup& trial, Policy& policy, const Chain& chain, const Scene& scene,
                                   const JointVector& q0, const MujocoTiming& timing, const SimSettings& settings,
                                   const PhysicalTolerances& physical, MujocoPlant& plant, OnCycle&& on_cycle) {
  MujocoTrialResult out;
  TrialResult& result = out.kinematic;
  CriteriaMonitor monitor(scene, settings.tolerances);
  PhysicalMonitor physics(physical);
  const double dt = settings.dt;
  const auto cycles = static_cast<long>(std::floor(trial.duration / dt + 1e-9));
  const long max_cycles = cycles + std::max(0L, static_cast<long>(std::floor(settings.max_delay / dt + 1e-9)));
  const double model_end = static_cast<double>(cycles) * dt - 0.5 * dt;
  const long substeps = std::max(1L, std::lround(dt / plant.timestep()));
  const double h = dt / static_cast<double>(substeps);
  result.step_us.reserve(static_cast<std::size_t>(cycles));

  plant.reset(scene, trial, q0);
  Chain::Data data;
  JointVector q_ref = q0;
  policy.reset();
  Vector2 bucket_xy = trial.bucket.position(0.0);
  policy.set_frames(task_frames(scene, trial.placement.can, bucket_xy));
  bool carried = false, grasp_checked = false;
  std::vector<rlfd::Obstacle<double>> obstacles;
  obstacles.reserve(static_cast<std::size_t>(trial.num_spheres()));
  MujocoCycleRecord rec;
  rec.base.obstacles = &obstacles;
  double worst_so_far = std::numeric_limits<double>::infinity();
  for (long c = 0;; ++c) {
    const double t = static_cast<double>(c) * dt;
    const double t_task = policy.model_time(t);
    if (c >= max_cycles || (c >= cycles && t_task >= model_end)) {
      result.task_delay = t - t_task;
      break;
    }
    const Vector2 b = trial.bucket.position(t);
    if (b != bucket_xy) {
      bucket_xy = b;
      policy.set_frames(task_frames(scene, trial.placement.can, bucket_xy));
    }
    plant.set_bucket(bucket_xy);
    trial.spheres(t, obstacles);
    plant.set_obstacles(obstacles);
    plant.begin_step();
    const JointVector q = plant.q();
    chain.forward_kinematics(q, data);
    const Quat q_tool = rlfd::rotation_to_quat(data.R_tool);
    if (!grasp_checked && t_task >= timing.grasp) {
      grasp_checked = true;
      const CanPose standing = plant.can_pose(scene);
      GraspCheck g = check_grasp(scene, settings.tolerances, data.p_tool, q_tool, standing.bottom.head<2>());
      g.ok = g.ok && standing.axis.z() > std::cos(settings.tolerances.grasp_angle);  // the can still stands
      monitor.on_grasp(g);
      if (g.ok) {
        carried = true;
        plant.engage_grasp();
        policy.attach_can();
      }
    }
    const CanPose can =
        carried ? grasped_can(scene, data.p_tool, data.R_tool) : standing_can(scene, trial.placement.can);
    const double clearance_now = arm_clearance(chain, data, scene, carried ? &can : nullptr, obstacles.data(),
                                               static_cast<int>(obstacles.size()));
    // The containment check compares the arm's meshes with the arm's capsules (the can is the scene's own
    // prism, held by a weld that gives a little); the clearances of the record include the carried can.
    const MeshClearance mesh_all = plant.mesh_clearance(carried);
    MeshClearance mesh = plant.mesh_clearance(false);
    double capsules = capsule_clearance(chain, data, scene, carried, obstacles);
    const double capsules_now = capsules, mesh_now = mesh_all.distance;
    double mesh_min = mesh_all.distance;
    const double arm_now = capsule_clearance(chain, data, scene, false, obstacles);
    double worst = std::isfinite(mesh.distance) ? mesh.distance - arm_now : std::numeric_limits<double>::infinity();
    double worst_mpr = worst;
    // MuJoCo's MPR estimate of a mesh distance can be a few millimetres low: where it puts a mesh
    // closer than the capsules, the distance is taken again from the meshes' triangles.
    if (worst < 0 && mesh.distance > 0) {
      const MeshClearance exact = plant.exact_arm_clearance(obstacles);
      if (std::isfinite(exact.distance)) {
        worst = exact.distance - arm_now;
        mesh = exact;
      }
    }
    int contacts = mesh_all.contacts;
    const auto t0 = std::chrono::steady_clock::now();
    const PolicyCommand& cmd = policy.step(t, q, obstacles.data(), static_cast<int>(obstacles.size()), dt);
    const auto t1 = std::chrono::steady_clock::now();
    result.step_us.push_back(static_cast<float>(std::chrono::duration<double, std::micro>(t1 - t0).count()));
    // The physics steps of this cycle; after the first, each is checked at its own instant.
    for (long j = 0; j < substeps; ++j) {
      if (j > 0) {
        const double tau = h * static_cast<double>(j);
        trial.spheres(t + tau, obstacles);
        plant.set_obstacles(obstacles);
        plant.begin_step();
        Chain::Data sub;
        chain.forward_kinematics(plant.q(), sub);
        const MeshClearance all = plant.mesh_clearance(carried), m = plant.mesh_clearance(false);
        contacts += all.contacts;
        mesh_min = std::min(mesh_min, all.distance);
        capsules = std::min(capsules, capsule_clearance(chain, sub, scene, carried, obstacles));
        const double arm = capsule_clearance(chain, sub, scene, false, obstacles);
        if (std::isfinite(m.distance) && m.distance - arm < worst) {
          worst = m.distance - arm;
          worst_mpr = std::min(worst_mpr, worst);
          mesh = m;
          if (worst < 0 && m.distance > 0) {
            const MeshClearance exact = plant.exact_arm_clearance(obstacles);
            if (std::isfinite(exact.distance)) {
              worst = exact.distance - arm;
              mesh = exact;
            }
          }
        }
      }
      plant.end_step(JointVector(q_ref + cmd.qdot * (h * static_cast<double>(j + 1))), cmd.qdot);
    }
    if (std::isfinite(worst) && worst < worst_so_far) {
      out.worst_where = plant.geom_body(mesh.geom) + "/obstacle" + std::to_string(mesh.obstacle + 1);
      worst_so_far = worst;
    }

    observe_cycle(monitor, result, t, dt, data, carried, bucket_xy, clearance_now, cmd);

    PhysicalState& ps = rec.physics;
    const WaterCount w = plant.water(scene, bucket_xy);
    ps.t = t;
    ps.grasped = plant.grasp_engaged();
    ps.before_pour = t_task < timing.pour_start;
    ps.during_hold = t_task >= timing.grasp && t_task <= timing.pour_end;
    ps.slip = plant.grasp_slip();
    ps.water = plant.water_count();
    ps.in_can = w.in_can;
    ps.in_bucket = w.in_bucket;
    ps.outside = w.outside;
    ps.mesh_clearance = mesh_min;
    ps.capsule_clearance = capsules;
    ps.mesh_minus_capsule = worst;
    ps.mpr_minus_capsule = worst_mpr;
    ps.contacts = contacts;
    physics.observe(ps);
    ps.mesh_clearance = mesh_now;  // the record keeps the cycle's first instant, as clearance does
    ps.capsule_clearance = capsules_now;

    CycleRecord& r = rec.base;
    r.t = t;
    r.t_model = cmd.t_model;
    r.q = q;
    r.p_tool = data.p_tool;
    r.q_tool = q_tool;
    r.target = cmd.target;
    const CanPose physical_can = plant.can_pose(scene);
    r.can = physical_can.bottom + 0.5 * scene.can_height * physical_can.axis;
    r.bucket = Vector3(bucket_xy.x(), bucket_xy.y(), scene.table_z);
    r.mode = cmd.mode;
    r.k = cmd.k;
    r.esf_min = cmd.esf_min;
    r.clearance = clearance_now;
    on_cycle(static_cast<const MujocoCycleRecord&>(rec));

    q_ref += cmd.qdot * dt;
  }
  result.outcome = monitor.finish();
  out.physics = physics.finish();
  return out;
}

}  // namespace pick_and_pour
