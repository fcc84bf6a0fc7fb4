#pragma once
// The kinematic closed-loop simulation of one trial: q ← q + q̇·dt at a fixed control period. The can
// is grasped when the policy's model time reaches the grasp time, if the TCP is then within the grasp
// tolerance (criterion 1); from then on
// it moves with the gripper and is part of the arm's collision model (the policy is told to attach it).
// The bucket and the obstacles follow the trial's scripts (on the trial's clock); the task frames
// follow the bucket. A trial ends when the model time reaches the trial's duration, or max_delay after
// it on the trial's clock (a task that waited that long is not finished).
//
// The loop is generic over a Policy, which gives the joint velocity:
//     void reset();
//     double model_time(double t) const;   // the model time of the next step() at trial time t
//     void set_frames(const std::array<Frame, kNumFrames>& frames);
//     void attach_can();
//     const PolicyCommand& step(double t, const JointVector& q, const rlfd::Obstacle<double>* obstacles, int count, double dt);
// The reactive controller is one (controller_policy.hpp); a joint-path replay is another (tests).

#include "criteria.hpp"
#include "scenarios.hpp"
#include "task.hpp"

#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <array>
#include <chrono>
#include <cmath>
#include <vector>

namespace pick_and_pour {

/// What a policy returns each cycle.
struct PolicyCommand {
  JointVector qdot = JointVector::Zero();
  int mode = 0;  ///< row of the k table: 0 task, 1 null space, 2 variant, 3 stop
  double k = 1;  ///< k of Eq. (15)
  double esf_min = std::numeric_limits<double>::infinity();
  bool outside_tube = false;
  Vector3 target = Vector3::Zero();  ///< x_n, the task's target position
  bool failure = false;              ///< the policy commanded q̇ = 0 because of a failure
  double t_model = 0;                ///< the time the policy evaluated its model at
};

/// Settings of a simulated trial.
struct SimSettings {
  double dt = 0.001;  ///< control period [s] (--dt; the paper's is 0.03)
  double max_delay =
      5.0;  ///< [s] a trial may run this much longer than its duration while its model time lags (--max-delay)
  Tolerances tolerances;
};

/// One control cycle, as cycles.csv stores it.
struct CycleRecord {
  double t = 0;
  double t_model = 0;  ///< the time the controller evaluated its model at
  JointVector q = JointVector::Zero();
  Vector3 p_tool = Vector3::Zero();
  Quat q_tool = Quat(1, 0, 0, 0);
  Vector3 target = Vector3::Zero();
  Vector3 can = Vector3::Zero();     ///< the can's centre (on the table, or in the gripper)
  Vector3 bucket = Vector3::Zero();  ///< the bucket's bottom centre
  const std::vector<rlfd::Obstacle<double>>* obstacles = nullptr;
  int mode = 0;
  double k = 1;
  double esf_min = 0;
  double clearance = 0;  ///< at this instant (the criteria use the smallest over the cycle)
};

/// The result of a trial.
struct TrialResult {
  TrialOutcome outcome;
  double min_esf = std::numeric_limits<double>::infinity();
  int failures = 0;                 ///< cycles with a policy failure
  double final_position_error = 0;  ///< TCP to the task's target at the end [m]
  double task_delay = 0;            ///< [s] the trial's time minus the model time at the end
  std::vector<float> step_us;       ///< policy step times [µs], one per cycle
};

/// The model's task events that the simulation needs (its clock).
struct TaskTiming {
  double grasp = 0;  ///< the grasp time
};

/// One cycle seen by the criteria and the trial's running figures (the kinematic and the MuJoCo loop).
inline void observe_cycle(CriteriaMonitor& monitor, TrialResult& result, double t, double dt, const Chain::Data& data,
                          bool carried, const Vector2& bucket_xy, double clearance, const PolicyCommand& cmd) {
  CycleState state;
  state.t = t;
  state.dt = dt;
  state.p_tool = data.p_tool;
  state.R_tool = data.R_tool;
  state.carried = carried;
  state.bucket = bucket_xy;
  state.clearance = clearance;
  state.mode = cmd.mode;
  state.outside_tube = cmd.outside_tube;
  monitor.observe(state);
  result.min_esf = std::min(result.min_esf, cmd.esf_min);
  if (cmd.failure) ++result.failures;
  result.final_position_error = (cmd.target - data.p_tool).norm();
}

/// Runs one trial. `on_cycle(const CycleRecord&)` is called every cycle (for cycles.csv); `nominal`,
/// when given, receives q every `nominal->dt`.
template <typename Policy, typename OnCycle>
TrialResult run_trial(const TrialSetup& trial, Policy& policy, const Chain& chain, const Scene& scene,
                      const JointVector& q0, const TaskTiming& timing, const SimSettings& settings, OnCycle&& on_cycle,
                      NominalRun* nominal = nullptr) {
  TrialResult result;
  CriteriaMonitor monitor(scene, settings.tolerances);
  const double dt = settings.dt;
  const auto cycles = static_cast<long>(std::floor(trial.duration / dt + 1e-9));
  const long max_cycles = cycles + std::max(0L, static_cast<long>(std::floor(settings.max_delay / dt + 1e-9)));
  const double model_end = static_cast<double>(cycles) * dt - 0.5 * dt;  // the model time that ends the trial
  result.step_us.reserve(static_cast<std::size_t>(cycles));
  Chain::Data data;
  JointVector q = q0;
  policy.reset();
  Vector2 bucket_xy = trial.bucket.position(0.0);
  policy.set_frames(task_frames(scene, trial.placement.can, bucket_xy));
  bool carried = false, grasp_checked = false;
  std::vector<rlfd::Obstacle<double>> obstacles;
  obstacles.reserve(static_cast<std::size_t>(trial.num_spheres()));
  CycleRecord rec;
  rec.obstacles = &obstacles;
  long nominal_every = 0;
  if (nominal) {
    nominal->q.clear();
    nominal_every = std::max(1L, std::lround(nominal->dt / dt));
    nominal->dt = static_cast<double>(nominal_every) * dt;
  }
  // The clearance is checked at least every millisecond: a cycle longer than that (the paper's 30 ms)
  // is checked at sub-steps along q + q̇·τ, with the obstacles where they are at t + τ.
  const long substeps = std::max(1L, static_cast<long>(std::ceil(dt / 0.001 - 1e-9)));
  std::vector<rlfd::Obstacle<double>> obstacles_sub;
  obstacles_sub.reserve(static_cast<std::size_t>(trial.num_spheres()));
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
    trial.spheres(t, obstacles);
    chain.forward_kinematics(q, data);
    const Quat q_tool = rlfd::rotation_to_quat(data.R_tool);
    if (!grasp_checked && t_task >= timing.grasp) {
      grasp_checked = true;
      const GraspCheck g = check_grasp(scene, settings.tolerances, data.p_tool, q_tool, trial.placement.can);
      monitor.on_grasp(g);
      if (g.ok) {
        carried = true;
        policy.attach_can();
      }
    }
    const CanPose can =
        carried ? grasped_can(scene, data.p_tool, data.R_tool) : standing_can(scene, trial.placement.can);
    const double clearance_now = arm_clearance(chain, data, scene, carried ? &can : nullptr, obstacles.data(),
                                               static_cast<int>(obstacles.size()));
    double clearance = clearance_now;  // the smallest over the cycle, for the criteria
    const auto t0 = std::chrono::steady_clock::now();
    const PolicyCommand& cmd = policy.step(t, q, obstacles.data(), static_cast<int>(obstacles.size()), dt);
    const auto t1 = std::chrono::steady_clock::now();
    result.step_us.push_back(static_cast<float>(std::chrono::duration<double, std::micro>(t1 - t0).count()));
    if (substeps > 1 && !obstacles.empty()) {
      Chain::Data sub;
      for (long j = 1; j < substeps; ++j) {
        const double tau = dt * static_cast<double>(j) / static_cast<double>(substeps);
        chain.forward_kinematics(JointVector(q + cmd.qdot * tau), sub);
        trial.spheres(t + tau, obstacles_sub);
        const CanPose can_sub = grasped_can(scene, sub.p_tool, sub.R_tool);
        clearance = std::min(clearance, arm_clearance(chain, sub, scene, carried ? &can_sub : nullptr,
                                                      obstacles_sub.data(), static_cast<int>(obstacles_sub.size())));
      }
    }

    observe_cycle(monitor, result, t, dt, data, carried, bucket_xy, clearance, cmd);

    rec.t = t;
    rec.t_model = cmd.t_model;
    rec.q = q;
    rec.p_tool = data.p_tool;
    rec.q_tool = q_tool;
    rec.target = cmd.target;
    rec.can = 0.5 * (can.bottom + can.mouth);
    rec.bucket = Vector3(bucket_xy.x(), bucket_xy.y(), scene.table_z);
    rec.mode = cmd.mode;
    rec.k = cmd.k;
    rec.esf_min = cmd.esf_min;
    rec.clearance = clearance_now;
    on_cycle(static_cast<const CycleRecord&>(rec));
    if (nominal && c % nominal_every == 0) nominal->q.push_back(q);

    q += cmd.qdot * dt;
  }
  result.outcome = monitor.finish();
  return result;
}

/// A policy that replays a joint path (q at t = k·period, linearly interpolated) by q̇ = (q_path(t + dt) − q)/dt.
/// Used to check the simulation and the criteria on known motions.
class ReplayPolicy {
 public:
  ReplayPolicy(std::vector<JointVector> path, double period) : path_(std::move(path)), period_(period) {}
  void reset() {}
  double model_time(double t) const { return t; }
  void set_frames(const std::array<Frame, kNumFrames>&) {}
  void attach_can() { attached_ = true; }
  bool attached() const { return attached_; }
  const PolicyCommand& step(double t, const JointVector& q, const rlfd::Obstacle<double>*, int, double dt) {
    cmd_.qdot = (at(t + dt) - q) / dt;
    cmd_.t_model = t;
    cmd_.mode = 0;
    cmd_.k = 1;
    return cmd_;
  }
  JointVector at(double t) const {
    const double x = std::max(0.0, t / period_);
    const auto i = static_cast<std::size_t>(x);
    if (i + 1 >= path_.size()) return path_.back();
    const double s = x - static_cast<double>(i);
    return (1.0 - s) * path_[i] + s * path_[i + 1];
  }

 private:
  std::vector<JointVector> path_;
  double period_;
  PolicyCommand cmd_;
  bool attached_ = false;
};

}  // namespace pick_and_pour
