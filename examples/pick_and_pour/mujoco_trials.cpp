// rlfd_pick_and_pour --sim mujoco: one trial in MuJoCo and its cycles.csv rows (mujoco_trials.hpp).
#include "mujoco_trials.hpp"

#include "controller_policy.hpp"
#include "mujoco_plant.hpp"
#include "mujoco_simulation.hpp"
#include "output.hpp"

#include <limits>

namespace pick_and_pour {

MujocoTask run_mujoco_task(const Options& opt, const Learned& learned, const Chain& chain, const Scene& scene,
                           const JointVector& q0, const SimSettings& sim, const TrialSetup& setup,
                           rlfd::ControlPolicy controller, const std::string& prefix, int max_spheres) {
  MujocoTask out;
  const MujocoTiming timing{learned.events.grasp, learned.events.pour_start, learned.events.pour_back};
  ControllerPolicy policy(learned.model, scene, controller, opt.controller);
  MujocoPlant plant(opt.urdf);
  long cycle = 0;
  CsvRow row;
  const MujocoTrialResult r = run_mujoco_trial(
      setup, policy, chain, scene, q0, timing, sim, opt.physical, plant, [&](const MujocoCycleRecord& rec) {
        if (opt.cycles_every == 0 || cycle++ % opt.cycles_every != 0) return;
        const CycleRecord& c = rec.base;
        // The columns of the kinematic loop's rows (trials.cpp), then the physical ones.
        row.str(prefix).num(c.t, 9);
        for (int k = 0; k < 7; ++k) row.num(c.q(k), 7);
        for (int k = 0; k < 3; ++k) row.num(c.p_tool(k), 7);
        for (int k = 0; k < 4; ++k) row.num(c.q_tool(k), 7);
        for (int k = 0; k < 3; ++k) row.num(c.target(k), 7);
        for (int k = 0; k < 3; ++k) row.num(c.can(k), 7);
        for (int k = 0; k < 3; ++k) row.num(c.bucket(k), 7);
        for (int i = 0; i < max_spheres; ++i) {
          if (i < static_cast<int>(c.obstacles->size())) {
            const auto& o = (*c.obstacles)[static_cast<std::size_t>(i)];
            row.num(o.center.x(), 7).num(o.center.y(), 7).num(o.center.z(), 7).num(o.radius, 7);
          } else {
            row.empty().empty().empty().empty();
          }
        }
        row.integer(c.mode)
            .num(c.k, 7)
            .num(c.esf_min > 1e300 ? std::numeric_limits<double>::infinity() : c.esf_min, 7)
            .num(c.clearance, 7);
        row.num(c.t_model, 9);
        const PhysicalState& ps = rec.physics;
        row.num(ps.capsule_clearance, 7)
            .num(ps.mesh_clearance, 7)
            .integer(ps.in_can)
            .integer(ps.in_bucket)
            .integer(ps.outside);
        row.flag(ps.grasped).num(ps.slip, 4).integer(ps.contacts).num(ps.mesh_minus_capsule, 7);
        row.append_to(out.cycles);
      });
  out.result = r.kinematic;
  out.physics = r.physics;
  out.worst_mesh = r.worst_where;
  return out;
}

}  // namespace pick_and_pour
