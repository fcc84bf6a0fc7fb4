// The pick-and-pour success criteria (examples/pick_and_pour/criteria.hpp): the clearance geometry
// against dense sampling, and short simulated trials built to pass every criterion or to fail exactly
// one of them (a scripted joint-path replay of a demonstration, so the truth is known by construction).
#include "criteria.hpp"
#include "demonstrator.hpp"
#include "scenarios.hpp"
#include "simulation.hpp"
#include "task.hpp"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace pp = pick_and_pour;

namespace {

/// A nominal demonstration (no noise, no warp) for a placement inside the demonstrated range.
pp::DemoResult nominal_demo(const pp::Chain& chain, const pp::Scene& scene, const pp::Placement& placement) {
  pp::Rng unused(0);
  pp::DemoSettings settings;
  settings.human = false;
  pp::DemoResult d = pp::make_demonstration(chain, scene, placement, unused, settings);
  REQUIRE(d.ok);
  return d;
}

/// A trial on `placement`, static bucket, no obstacles, as long as the demonstration.
pp::TrialSetup still_trial(const pp::Placement& placement, double duration) {
  pp::TrialSetup t;
  t.placement = placement;
  t.bucket.times = {0.0};
  t.bucket.points = {placement.bucket};
  t.duration = duration;
  return t;
}

/// A static ball at `centre`.
pp::MovingObject ball_at(const pp::Vector3& centre, double radius) {
  pp::MovingObject o;
  o.kind = "ball";
  o.offsets = {pp::Vector3::Zero()};
  o.radii = {radius};
  o.path.times = {0.0};
  o.path.points = {centre};
  return o;
}

/// Replays the joint path of `demo` (or `joints`, a changed copy of it) on `trial`.
pp::TrialOutcome replay(const pp::Chain& chain, const pp::Scene& scene, const pp::DemoResult& demo,
                        const std::vector<pp::JointVector>& joints, const pp::TrialSetup& trial) {
  pp::ReplayPolicy policy(joints, 0.04);
  pp::SimSettings sim;
  sim.dt = 0.004;
  const pp::TrialResult r = pp::run_trial(trial, policy, chain, scene, joints.front(),
                                          pp::TaskTiming{demo.events.grasp}, sim, [](const pp::CycleRecord&) {});
  return r.outcome;
}

/// The demonstration's joint path with `f(t, q)` applied to every sample.
template <typename F>
std::vector<pp::JointVector> changed(const pp::DemoResult& demo, F&& f) {
  std::vector<pp::JointVector> out = demo.joints;
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = f(demo.samples(0, static_cast<Eigen::Index>(k)), out[k]);
  return out;
}

double smooth_window(double t, double a, double b, double ramp) {
  auto s = [](double x) { return x <= 0 ? 0.0 : x >= 1 ? 1.0 : x * x * (3 - 2 * x); };
  return std::min(s((t - a) / ramp), s((b - t) / ramp));
}

/// A replay on a model clock that stops for `pause` seconds at model time `at` (a task clock waiting
/// while the arm evades): the joint path is followed in model time, the simulation sees the model time.
class PausedReplay {
 public:
  PausedReplay(std::vector<pp::JointVector> path, double period, double at, double pause)
      : path_(std::move(path), period), at_(at), pause_(pause) {}
  void reset() {}
  double model_time(double t) const { return t < at_ ? t : t < at_ + pause_ ? at_ : t - pause_; }
  void set_frames(const std::array<pp::Frame, pp::kNumFrames>&) {}
  void attach_can() {}
  const pp::PolicyCommand& step(double t, const pp::JointVector& q, const rlfd::Obstacle<double>*, int, double dt) {
    cmd_.qdot = (path_.at(model_time(t + dt)) - q) / dt;
    cmd_.t_model = model_time(t);
    return cmd_;
  }

 private:
  pp::ReplayPolicy path_;
  double at_, pause_;
  pp::PolicyCommand cmd_;
};

}  // namespace

TEST_CASE("capsule-sphere clearance equals the minimum over a dense sampling of the axis", "[pick_and_pour]") {
  pp::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const pp::Vector3 a = 0.3 * rng.unit_vector();
    const pp::Vector3 b = a + rng.uniform(0.0, 0.4) * rng.unit_vector();
    const pp::Vector3 c = rng.uniform(0.0, 0.6) * rng.unit_vector();
    const double rc = rng.uniform(0.0, 0.08), rs = rng.uniform(0.0, 0.08);
    double sampled = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 20000; ++i) sampled = std::min(sampled, (a + (i / 20000.0) * (b - a) - c).norm());
    const double exact = pp::capsule_sphere_clearance(a, b, rc, c, rs);
    CHECK(exact <= sampled - rc - rs + 1e-12);
    CHECK(exact >= sampled - rc - rs - 1e-4);
  }
}

TEST_CASE("cylinder-point distance equals the distance to a dense sampling of the solid cylinder", "[pick_and_pour]") {
  pp::Rng rng(12);
  const double h = 0.12, r = 0.033;
  for (int trial = 0; trial < 60; ++trial) {
    const pp::Vector3 bottom = 0.2 * rng.unit_vector();
    const pp::Vector3 axis = rng.unit_vector();
    pp::Vector3 u = axis.unitOrthogonal(), v = axis.cross(u);
    const pp::Vector3 p = bottom + 0.5 * h * axis + rng.uniform(0.0, 0.15) * rng.unit_vector();
    // The surface: mantle and both caps, sampled on a grid.
    double to_surface = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 240; ++i) {
      const double phi = 2 * pp::kPi * i / 240.0;
      const pp::Vector3 radial = std::cos(phi) * u + std::sin(phi) * v;
      for (int j = 0; j <= 120; ++j) {
        to_surface = std::min(to_surface, (bottom + (h * j / 120.0) * axis + r * radial - p).norm());
        to_surface = std::min(to_surface, (bottom + (r * j / 120.0) * radial - p).norm());
        to_surface = std::min(to_surface, (bottom + h * axis + (r * j / 120.0) * radial - p).norm());
      }
    }
    const pp::Vector3 d = p - bottom;
    const double along = d.dot(axis), radial = (d - along * axis).norm();
    const bool inside = along >= 0 && along <= h && radial <= r;
    const double expected = inside ? -to_surface : to_surface;
    CHECK(pp::cylinder_point_distance(bottom, axis, h, r, p) == Approx(expected).margin(1.5e-3));
  }
}

TEST_CASE("the grasp check passes within its tolerances and fails beyond them", "[pick_and_pour]") {
  const pp::Scene scene;
  const pp::Tolerances tol;
  const pp::Vector2 can(0.5, 0.3);
  const pp::Pose g = pp::grasp_pose(scene, can);
  CHECK(pp::check_grasp(scene, tol, g.p, g.q, can).ok);
  CHECK(pp::check_grasp(scene, tol, g.p + pp::Vector3(0.0, 0.0, 0.9 * tol.grasp_position), g.q, can).ok);
  CHECK_FALSE(pp::check_grasp(scene, tol, g.p + pp::Vector3(1.1 * tol.grasp_position, 0.0, 0.0), g.q, can).ok);
  const pp::Quat turned_in = rlfd::quat_multiply(g.q, rlfd::quat_exp(pp::Vector3(0.0, 0.0, 0.9 * tol.grasp_angle)));
  const pp::Quat turned_out = rlfd::quat_multiply(g.q, rlfd::quat_exp(pp::Vector3(1.1 * tol.grasp_angle, 0.0, 0.0)));
  CHECK(pp::check_grasp(scene, tol, g.p, turned_in, can).ok);
  CHECK_FALSE(pp::check_grasp(scene, tol, g.p, turned_out, can).ok);
  CHECK(pp::check_grasp(scene, tol, g.p, -g.q, can).ok);  // q and −q are the same orientation
}

TEST_CASE("the monitor tells a pour over the bucket from a spill beside it", "[pick_and_pour]") {
  const pp::Scene scene;
  const pp::Tolerances tol;
  const pp::Vector2 bucket(0.5, 0.0);
  const pp::Matrix3 upright = pp::grasp_rotation_in_object();  // the can's axis (tool y) up
  auto state = [&](const pp::Vector3& p, double tilt, bool carried) {
    pp::CycleState s;
    s.dt = 0.01;
    s.p_tool = p;
    s.R_tool = upright * pp::tool_roll(tilt);
    s.carried = carried;
    s.bucket = bucket;
    return s;
  };
  // The TCP beside the bucket's axis so that the tilted mouth is above it.
  const double tilt = 100 * pp::kDeg;
  const pp::Vector3 over(bucket.x(), bucket.y() + (scene.can_height - scene.grasp_height) * std::sin(tilt), 0.22);
  const pp::Vector3 away(bucket.x(), 0.3, 0.22);
  const pp::GraspCheck grasped{0.0, 0.0, true};

  SECTION("upright carry, then a pour over the bucket: success") {
    pp::CriteriaMonitor m(scene, tol);
    m.on_grasp(grasped);
    m.observe(state(away, 5 * pp::kDeg, true));
    m.observe(state(over, tilt, true));
    const pp::TrialOutcome o = m.finish();
    CHECK(o.success());
    CHECK(o.max_pour_tilt == Approx(tilt));
    CHECK(o.pour_distance < 1e-9);
  }
  SECTION("the same pour beside the bucket: spilled and not poured") {
    pp::CriteriaMonitor m(scene, tol);
    m.on_grasp(grasped);
    m.observe(state(away, tilt, true));
    const pp::TrialOutcome o = m.finish();
    CHECK_FALSE(o.upright_ok);
    CHECK_FALSE(o.pour_ok);
    CHECK(o.grasp_ok);
    CHECK(o.clearance_ok);
  }
  SECTION("a tilt beyond the tolerance on the way, then the pour: spilled") {
    pp::CriteriaMonitor m(scene, tol);
    m.on_grasp(grasped);
    m.observe(state(away, tol.tilt + 2 * pp::kDeg, true));
    m.observe(state(over, tilt, true));
    const pp::TrialOutcome o = m.finish();
    CHECK_FALSE(o.upright_ok);
    CHECK(o.pour_ok);
  }
  SECTION("a tilt just within the tolerance is not a spill") {
    pp::CriteriaMonitor m(scene, tol);
    m.on_grasp(grasped);
    m.observe(state(away, tol.tilt - 2 * pp::kDeg, true));
    m.observe(state(over, tilt, true));
    CHECK(m.finish().success());
  }
  SECTION("a failed grasp fails everything that needs the can") {
    pp::CriteriaMonitor m(scene, tol);
    m.on_grasp(pp::GraspCheck{0.05, 0.0, false});
    m.observe(state(over, tilt, false));
    const pp::TrialOutcome o = m.finish();
    CHECK_FALSE(o.grasp_ok);
    CHECK_FALSE(o.upright_ok);
    CHECK_FALSE(o.pour_ok);
    CHECK(o.clearance_ok);
  }
  SECTION("no grasp check at all is not a grasp") {
    pp::CriteriaMonitor m(scene, tol);
    m.observe(state(over, tilt, true));
    CHECK_FALSE(m.finish().grasp_ok);
  }
  SECTION("a clearance of zero is a contact; any positive clearance is not") {
    pp::CriteriaMonitor touching(scene, tol), clear(scene, tol);
    pp::CycleState s = state(away, 0.0, true);
    s.clearance = 1e-6;
    clear.observe(s);
    s.t = 2.5;
    s.clearance = 0.0;
    touching.observe(s);
    CHECK(clear.finish().clearance_ok);
    CHECK_FALSE(touching.finish().clearance_ok);
    CHECK(touching.finish().first_contact_time == 2.5);
  }
}

TEST_CASE("short trials built to pass or to fail one criterion are judged so", "[pick_and_pour]") {
  const pp::Chain chain;
  const pp::Scene scene;
  const pp::Placement placement{pp::Vector2(0.50, 0.31), pp::Vector2(0.49, 0.04)};
  const pp::DemoResult demo = nominal_demo(chain, scene, placement);
  const pp::DemoEvents& e = demo.events;
  const pp::TrialSetup trial = still_trial(placement, e.end);

  SECTION("replaying the demonstration on its own placement succeeds") {
    const pp::TrialOutcome o = replay(chain, scene, demo, demo.joints, trial);
    CHECK(o.grasp_ok);
    CHECK(o.grasp.position_error < 1e-3);
    CHECK(o.upright_ok);
    CHECK(o.max_spill_tilt < 2 * pp::kDeg);
    CHECK(o.pour_ok);
    CHECK(o.max_pour_tilt == Approx(demo.pour_angle).margin(1 * pp::kDeg));
    CHECK(o.clearance_ok);
    CHECK(o.success());
  }
  SECTION("on a model clock that pauses before the grasp, the grasp is checked at the model's grasp time") {
    // The clock stops for 1 s, 0.8 s before the grasp: at the trial's grasp time the arm is still 0.8 s of
    // approach away. The grasp is checked when the model time reaches it; the trial runs 1 s longer.
    pp::SimSettings sim;
    sim.dt = 0.004;
    PausedReplay paused(demo.joints, 0.04, e.grasp - 0.8, 1.0);
    const pp::TrialResult r = pp::run_trial(trial, paused, chain, scene, demo.joints.front(), pp::TaskTiming{e.grasp},
                                            sim, [](const pp::CycleRecord&) {});
    CHECK(r.outcome.grasp_ok);
    CHECK(r.outcome.grasp.position_error < 1e-3);
    CHECK(r.outcome.success());
    CHECK(r.task_delay == Approx(1.0).margin(sim.dt));
    CHECK(r.outcome.duration == Approx(trial.duration + 1.0).margin(2 * sim.dt));
    // Without the room to wait (max_delay below the pause) the trial ends before the pour: not poured.
    sim.max_delay = 0.5;
    PausedReplay cut(demo.joints, 0.04, e.pour_start - 0.5, 10.0);  // still paused at the end
    const pp::TrialResult c = pp::run_trial(trial, cut, chain, scene, demo.joints.front(), pp::TaskTiming{e.grasp}, sim,
                                            [](const pp::CycleRecord&) {});
    CHECK(c.outcome.grasp_ok);
    CHECK_FALSE(c.outcome.pour_ok);
    CHECK(c.outcome.duration == Approx(trial.duration + 0.5).margin(2 * sim.dt));
  }
  SECTION("the can 3 cm away from where the arm grasps: the grasp fails, and with it upright and pour") {
    pp::TrialSetup moved = trial;
    moved.placement.can += pp::Vector2(0.0, 0.03);
    const pp::TrialOutcome o = replay(chain, scene, demo, demo.joints, moved);
    CHECK_FALSE(o.grasp_ok);
    CHECK(o.grasp.position_error == Approx(0.03).margin(1e-3));
    CHECK_FALSE(o.upright_ok);
    CHECK_FALSE(o.pour_ok);
    CHECK(o.clearance_ok);
    CHECK_FALSE(o.success());
  }
  SECTION("the wrist rolled 40 degrees during the carry: a spill, everything else holds") {
    const auto joints = changed(demo, [&](double t, pp::JointVector q) {
      q(6) += 40 * pp::kDeg *
              smooth_window(t, e.carry_start, e.pour_start - 0.3, 0.3);  // the last joint turns about the tool's z
      return q;
    });
    const pp::TrialOutcome o = replay(chain, scene, demo, joints, trial);
    CHECK(o.grasp_ok);
    CHECK_FALSE(o.upright_ok);
    CHECK(o.max_spill_tilt == Approx(40 * pp::kDeg).margin(2 * pp::kDeg));
    CHECK(o.pour_ok);
    CHECK(o.clearance_ok);
  }
  SECTION("a pour only 40 % as deep: not poured, and no spill either (over the bucket)") {
    const double start = e.pour_start;
    const std::size_t k0 = static_cast<std::size_t>(std::lround(start / 0.04));
    const pp::JointVector q_start = demo.joints[k0];
    const auto joints = changed(demo, [&](double t, pp::JointVector q) {
      return t > start ? pp::JointVector(q_start + 0.4 * (q - q_start)) : q;
    });
    const pp::TrialOutcome o = replay(chain, scene, demo, joints, trial);
    CHECK(o.grasp_ok);
    CHECK(o.upright_ok);
    CHECK_FALSE(o.pour_ok);
    CHECK(o.max_pour_tilt < 60 * pp::kDeg);
    CHECK(o.max_pour_tilt > 30 * pp::kDeg);
    CHECK(o.clearance_ok);
  }
  SECTION("the bucket 25 cm from where the arm pours: the pour misses it") {
    pp::TrialSetup moved = trial;
    moved.bucket.points = {placement.bucket + pp::Vector2(0.0, -0.25)};
    const pp::TrialOutcome o = replay(chain, scene, demo, demo.joints, moved);
    CHECK(o.grasp_ok);
    CHECK_FALSE(o.pour_ok);
    CHECK_FALSE(o.upright_ok);  // the tilt happened away from the bucket
    CHECK(o.clearance_ok);
  }
  SECTION("a ball standing on the carry path: a collision, everything else holds") {
    const double t_mid = 0.5 * (e.carry_start + e.pour_start);
    pp::Chain::Data data;
    chain.forward_kinematics(pp::ReplayPolicy(demo.joints, 0.04).at(t_mid), data);
    pp::TrialSetup blocked = trial;
    blocked.objects.push_back(ball_at(data.p_tool, 0.02));
    const pp::TrialOutcome o = replay(chain, scene, demo, demo.joints, blocked);
    CHECK_FALSE(o.clearance_ok);
    CHECK(o.min_clearance < 0);
    CHECK(o.first_contact_time < t_mid);
    CHECK(o.grasp_ok);
    CHECK(o.upright_ok);
    CHECK(o.pour_ok);
  }
  SECTION("a small ball touching only the bottom of the carried can: a collision") {
    const double t_mid = 0.5 * (e.carry_start + e.pour_start);
    pp::Chain::Data data;
    chain.forward_kinematics(pp::ReplayPolicy(demo.joints, 0.04).at(t_mid), data);
    const pp::CanPose can = pp::grasped_can(scene, data.p_tool, data.R_tool);
    const pp::Vector3 centre = can.bottom - 0.005 * can.axis;
    const rlfd::Obstacle<double> sphere{centre, 0.01, pp::Vector3::Zero()};
    // The arm alone is clear of it at that moment; the can is not.
    CHECK(pp::arm_clearance(chain, data, scene, nullptr, &sphere, 1) > 0.01);
    CHECK(pp::arm_clearance(chain, data, scene, &can, &sphere, 1) == Approx(-0.005).margin(1e-9));
    pp::TrialSetup blocked = trial;
    blocked.objects.push_back(ball_at(centre, 0.01));
    const pp::TrialOutcome o = replay(chain, scene, demo, demo.joints, blocked);
    CHECK_FALSE(o.clearance_ok);
    CHECK(o.grasp_ok);
  }
}

TEST_CASE("the scenario scripts are reproducible from the seed", "[pick_and_pour]") {
  const pp::Chain chain;
  const pp::Scene scene;
  const pp::Placement placement{pp::Vector2(0.50, 0.31), pp::Vector2(0.49, 0.04)};
  const pp::DemoResult demo = nominal_demo(chain, scene, placement);
  pp::NominalRun run;
  run.dt = 0.04;
  run.q = demo.joints;
  const auto nominal = [&](const pp::TrialSetup&) { return run; };
  const pp::ScenarioSettings settings;
  for (pp::ScenarioKind kind : pp::all_scenarios()) {
    const pp::TrialSetup a = pp::make_trial(kind, 3, 7, chain, scene, demo.events, demo.events.end, settings, nominal);
    const pp::TrialSetup b = pp::make_trial(kind, 3, 7, chain, scene, demo.events, demo.events.end, settings, nominal);
    const pp::TrialSetup c = pp::make_trial(kind, 4, 7, chain, scene, demo.events, demo.events.end, settings, nominal);
    CHECK(a.placement.can == b.placement.can);
    CHECK(a.placement.bucket == b.placement.bucket);
    REQUIRE(a.objects.size() == b.objects.size());
    for (std::size_t i = 0; i < a.objects.size(); ++i) CHECK(a.objects[i].path.points == b.objects[i].path.points);
    CHECK(a.placement.can != c.placement.can);
    if (kind == pp::ScenarioKind::crossing || kind == pp::ScenarioKind::crowd) {
      CHECK(a.max_speed >= settings.min_speed);
      CHECK(a.max_speed <= settings.max_speed);
    }
  }
}
