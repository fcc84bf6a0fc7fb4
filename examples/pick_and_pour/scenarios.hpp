#pragma once
// The scenarios of the experiment: randomised placements, bucket moves and obstacle scripts, each
// drawn from (seed, scenario, trial index) alone, so that every controller meets the same trials.
//
//  generalisation  new can and bucket places, alternately inside the demonstrated range and in a band
//                  `outside_margin` wide around it; no obstacles.
//  moving-bucket   during the carry the bucket is moved quickly (0.3–0.6 m/s) to a new random place
//                  0.08–0.2 m away (the paper's Fig. 8 a–c).
//  null-space      a ball (radius 0.03–0.05 m) moves (0.05–0.3 m/s) toward the elbow, from outside the
//                  arm, while the end effector holds its pose (the grasp or the pour), and stops where
//                  it would overlap the nominal arm by up to 3 cm or clear it by up to 2 cm; it stays
//                  0.6 s and leaves (Fig. 8 d–e). An arm that does not move its elbow away is hit.
//  crossing        a ball (radius 0.03–0.06 m) crosses the can's nominal path during the carry,
//                  horizontally ±20°, at 0.05–1 m/s, through the can's centre (Fig. 8 f).
//  crowd           3–5 objects at once, balls (radius 0.03–0.06 m) or sticks (three spheres of 0.025 m
//                  in a row), each passing within 0.2 m of a random point of a random link 3–6 of the
//                  nominal arm at a random time, from a random direction (±45° of horizontal), at
//                  0.05–1 m/s.
// Obstacles are spheres; an object of several spheres moves rigidly. Where the arm will be is taken
// from the nominal run (the same placement without obstacles, given by the caller), so that the
// scripts aim at the arm on purpose. Paths that would pass within 5 cm of the two shoulder links
// (which cannot get out of the way) or within 1 cm of the can standing on the table are redrawn, and
// an object waits before and after its pass at least 0.35 m from the nominal arm (outside the
// controller's reaction range ρ0 = 0.3 m).

#include "criteria.hpp"
#include "demonstrator.hpp"
#include "task.hpp"

#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pick_and_pour {

/// A piecewise-linear path through waypoints (times increasing); it waits at the first point before
/// the first time and at the last point after the last time.
template <int N>
struct LinearPath {
  using Point = Eigen::Matrix<double, N, 1>;
  std::vector<double> times;
  std::vector<Point> points;

  Point position(double t) const {
    if (times.size() == 1 || t <= times.front()) return points.front();
    if (t >= times.back()) return points.back();
    std::size_t i = 0;
    while (t >= times[i + 1]) ++i;
    const double s = (t - times[i]) / (times[i + 1] - times[i]);
    return points[i] + s * (points[i + 1] - points[i]);
  }
  Point velocity(double t) const {
    if (times.size() == 1 || t < times.front() || t >= times.back()) return Point::Zero();
    std::size_t i = 0;
    while (t >= times[i + 1]) ++i;
    return (points[i + 1] - points[i]) / (times[i + 1] - times[i]);
  }
  double max_speed() const {
    double v = 0;
    for (std::size_t i = 0; i + 1 < times.size(); ++i)
      v = std::max(v, (points[i + 1] - points[i]).norm() / (times[i + 1] - times[i]));
    return v;
  }
  bool moves() const { return max_speed() > 0; }
};

/// A rigid obstacle: spheres at offsets from a reference point that follows a path.
struct MovingObject {
  std::string kind;              ///< "ball" or "stick"
  std::vector<Vector3> offsets;  ///< sphere centres relative to the reference point
  std::vector<double> radii;
  LinearPath<3> path;

  int num_spheres() const { return static_cast<int>(offsets.size()); }
  rlfd::Obstacle<double> sphere(int i, double t) const {
    rlfd::Obstacle<double> o;
    o.center = path.position(t) + offsets[static_cast<std::size_t>(i)];
    o.radius = radii[static_cast<std::size_t>(i)];
    o.velocity = path.velocity(t);
    return o;
  }
};

/// Everything a trial needs besides the controller.
struct TrialSetup {
  ScenarioKind scenario = ScenarioKind::generalisation;
  int index = 0;             ///< trial number within the scenario
  std::uint64_t seed = 0;    ///< the run's seed
  Placement placement;       ///< where the can and the bucket stand at t = 0
  bool inside_range = true;  ///< the placement is inside the demonstrated range
  LinearPath<2> bucket;      ///< the bucket's position over time
  std::vector<MovingObject> objects;
  double duration = 0;   ///< [s]
  double max_speed = 0;  ///< fastest obstacle [m/s] (0 without obstacles)
  std::string aim;       ///< what the obstacles were aimed at

  int num_spheres() const {
    int n = 0;
    for (const auto& o : objects) n += o.num_spheres();
    return n;
  }
  /// Every obstacle sphere at time t, appended to `out` (cleared first).
  void spheres(double t, std::vector<rlfd::Obstacle<double>>& out) const {
    out.clear();
    for (const auto& o : objects)
      for (int i = 0; i < o.num_spheres(); ++i) out.push_back(o.sphere(i, t));
  }
};

/// The run without obstacles that the scripts aim at: q at t = k·dt.
struct NominalRun {
  double dt = 0.01;
  std::vector<JointVector> q;
  JointVector at(double t) const {
    const auto k = static_cast<std::size_t>(std::clamp(std::lround(t / dt), 0L, static_cast<long>(q.size()) - 1));
    return q[k];
  }
};

/// Settings of the scenario generator.
struct ScenarioSettings {
  PlacementRange range;          ///< the demonstrated range
  double outside_margin = 0.04;  ///< generalisation: the band around it [m]
  double min_speed = 0.05;       ///< crossing and crowd obstacle speeds [m/s]
  double max_speed = 1.0;
  double settle = 1.0;      ///< a trial lasts the model's duration plus this [s]
  double crowd_miss = 0.2;  ///< crowd: an object passes its aim point at up to this distance [m]
  /// null-space: where the ball stops, as a clearance from the nominal arm [m] (negative: inside it, so
  /// that an arm that does not move its elbow away is hit).
  double null_space_clearance_min = -0.03, null_space_clearance_max = 0.02;
};

namespace detail {

/// Whether the nominal demonstration of a placement is reachable.
inline bool reachable(const Chain& chain, const Scene& scene, const Placement& p) {
  Rng unused(0);
  DemoSettings nominal;
  nominal.human = false;
  return make_demonstration(chain, scene, p, unused, nominal).ok;
}

/// Smallest clearance of an object's spheres to a set of the arm's capsules over the nominal run
/// (sampled every 20 ms); capsules [first, last].
inline double path_clearance(const Chain& chain, const NominalRun& run, const MovingObject& obj, double duration,
                             int first, int last) {
  Chain::Data data;
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0; t <= duration; t += 0.02) {
    chain.forward_kinematics(run.at(t), data);
    for (int c = first; c <= last; ++c) {
      Vector3 a, b;
      chain.capsule_segment(data, c, a, b);
      for (int i = 0; i < obj.num_spheres(); ++i) {
        const rlfd::Obstacle<double> s = obj.sphere(i, t);
        best = std::min(best, capsule_sphere_clearance(a, b, chain.capsule_radius(c), s.center, s.radius));
      }
    }
  }
  return best;
}

/// Smallest clearance of an object's spheres to the nominal arm (every capsule) while the object
/// stands still (before its first and after its last waypoint), sampled every 20 ms.
inline double idle_clearance(const Chain& chain, const Scene& scene, const NominalRun& run, const MovingObject& obj,
                             double duration) {
  Chain::Data data;
  double best = std::numeric_limits<double>::infinity();
  for (double t = 0; t <= duration; t += 0.02) {
    if (t > obj.path.times.front() && t < obj.path.times.back()) continue;
    chain.forward_kinematics(run.at(t), data);
    for (int i = 0; i < obj.num_spheres(); ++i) {
      const rlfd::Obstacle<double> s = obj.sphere(i, t);
      best = std::min(best, arm_clearance(chain, data, scene, nullptr, &s, 1));
    }
  }
  return best;
}

/// An object passing through `point` at time t_c along unit direction d at `speed`, from `reach`
/// before the point to `reach` after it. The reach grows (0.6 m up to 1.5 m) until the object, while
/// it waits before and after its pass, keeps `idle` clearance from the nominal arm.
inline MovingObject passing_object(MovingObject obj, const Vector3& point, const Vector3& d, double speed, double t_c,
                                   const Chain& chain, const Scene& scene, const NominalRun& run, double duration,
                                   double idle = 0.35) {
  for (double reach = 0.6;; reach += 0.3) {
    const double half = reach / speed;
    obj.path.times = {t_c - half, t_c + half};
    obj.path.points = {point - reach * d, point + reach * d};
    if (reach >= 1.5 || idle_clearance(chain, scene, run, obj, duration) >= idle) return obj;
  }
}

inline MovingObject ball(double radius) {
  MovingObject o;
  o.kind = "ball";
  o.offsets = {Vector3::Zero()};
  o.radii = {radius};
  return o;
}

/// Three spheres in a row along `axis` (a stick or a bottle), 0.04 m apart.
inline MovingObject stick(double radius, const Vector3& axis) {
  MovingObject o;
  o.kind = "stick";
  o.offsets = {-0.04 * axis, Vector3::Zero(), 0.04 * axis};
  o.radii = {radius, radius, radius};
  return o;
}

inline Vector3 random_horizontal_ish(Rng& rng, double max_elevation) {
  const double az = rng.uniform(0.0, 2.0 * kPi);
  const double el = rng.uniform(-max_elevation, max_elevation);
  return Vector3(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
}

}  // namespace detail

/// Draws trial `index` of `kind`. `events` are the model's task events (its clock), `duration` the
/// model's span; `nominal(placement, bucket)` runs the task without obstacles.
inline TrialSetup make_trial(ScenarioKind kind, int index, std::uint64_t seed, const Chain& chain, const Scene& scene,
                             const DemoEvents& events, double duration, const ScenarioSettings& s,
                             const std::function<NominalRun(const TrialSetup&)>& nominal) {
  TrialSetup trial;
  trial.scenario = kind;
  trial.index = index;
  trial.seed = seed;
  trial.duration = duration + s.settle;
  Rng rng = Rng::stream(seed, static_cast<std::uint64_t>(kind) * 1000003ull + static_cast<std::uint64_t>(index));

  // The placement: inside the demonstrated range, or (generalisation, odd trials) in the band around it.
  const bool outside = kind == ScenarioKind::generalisation && index % 2 == 1;
  const PlacementRange wide = s.range.grown(s.outside_margin);
  for (;;) {
    Placement p = draw_placement(rng, outside ? wide : s.range);
    if (outside && s.range.contains(p)) continue;
    if (!detail::reachable(chain, scene, p)) continue;
    trial.placement = p;
    break;
  }
  trial.inside_range = s.range.contains(trial.placement);
  trial.bucket.times = {0.0};
  trial.bucket.points = {trial.placement.bucket};
  if (kind == ScenarioKind::generalisation) return trial;

  if (kind == ScenarioKind::moving_bucket) {
    const double carry = events.pour_start - events.carry_start;
    for (;;) {
      const double angle = rng.uniform(0.0, 2.0 * kPi);
      const Vector2 to = trial.placement.bucket + rng.uniform(0.08, 0.2) * Vector2(std::cos(angle), std::sin(angle));
      Placement moved{trial.placement.can, to};
      if (!wide.contains(moved) || (to - trial.placement.can).norm() < s.range.min_separation) continue;
      if (!detail::reachable(chain, scene, moved)) continue;
      const double t_move = events.carry_start + rng.uniform(0.0, 0.6) * carry;
      const double speed = rng.uniform(0.3, 0.6);
      trial.bucket.times = {t_move, t_move + (to - trial.placement.bucket).norm() / speed};
      trial.bucket.points = {trial.placement.bucket, to};
      trial.aim = "bucket moved at " + std::to_string(speed).substr(0, 4) + " m/s";
      break;
    }
    return trial;
  }

  const NominalRun run = nominal(trial);
  Chain::Data data;
  // A script may not come within 5 cm of the shoulder links, nor start within 10 cm of the arm, nor pass
  // within 1 cm of the can standing on the table (the gripper would close on a can with an obstacle in it).
  const CanPose standing = standing_can(scene, trial.placement.can);
  auto valid = [&](const MovingObject& obj) {
    if (detail::path_clearance(chain, run, obj, trial.duration, 0, 1) < 0.05) return false;
    for (double t = 0; t <= trial.duration; t += 0.02)
      for (int i = 0; i < obj.num_spheres(); ++i) {
        const rlfd::Obstacle<double> sph = obj.sphere(i, t);
        const double d =
            cylinder_point_distance(standing.bottom, standing.axis, scene.can_height, scene.can_radius, sph.center);
        if (d - sph.radius < 0.01) return false;
      }
    chain.forward_kinematics(run.at(0.0), data);
    for (int i = 0; i < obj.num_spheres(); ++i) {
      const rlfd::Obstacle<double> sph = obj.sphere(i, 0.0);
      if (arm_clearance(chain, data, scene, nullptr, &sph, 1) < 0.1) return false;
    }
    return true;
  };
  constexpr int kMaxAttempts = 1000;
  for (int attempt = 0;; ++attempt) {
    trial.objects.clear();
    if (kind == ScenarioKind::null_space) {
      // Toward the elbow (DH frame 3) from outside the arm, during a hold of the end effector.
      const bool at_grasp = rng.uniform() < 0.5;
      const double t_hold =
          at_grasp ? 0.5 * (events.grasp_start + events.lift_start) : 0.5 * (events.pour_full + events.pour_back);
      chain.forward_kinematics(run.at(t_hold), data);
      const Vector3 o1 = data.p[1], o3 = data.p[3], o5 = data.p[5];
      const Vector3 u = (o5 - o1).normalized();
      Vector3 n = (o3 - o1) - (o3 - o1).dot(u) * u;
      n.normalize();
      n = Eigen::AngleAxisd(rng.uniform(-30.0, 30.0) * kDeg, u) * n;
      MovingObject obj = detail::ball(rng.uniform(0.03, 0.05));
      const double target = rng.uniform(s.null_space_clearance_min, s.null_space_clearance_max);
      // Bisection along the ray for the point at `target` clearance from the nominal arm.
      double lo = 0.0, hi = 0.6;
      for (int i = 0; i < 50; ++i) {
        const double mid = 0.5 * (lo + hi);
        const rlfd::Obstacle<double> sph{o3 + mid * n, obj.radii[0], Vector3::Zero()};
        (arm_clearance(chain, data, scene, nullptr, &sph, 1) < target ? lo : hi) = mid;
      }
      const Vector3 stop = o3 + hi * n;
      const double speed = rng.uniform(0.05, 0.3);
      const double dwell = 0.6, reach = 0.6;
      const double t_in = t_hold - 0.5 * dwell, t_out = t_hold + 0.5 * dwell;
      obj.path.times = {t_in - reach / speed, t_in, t_out, t_out + reach / speed};
      obj.path.points = {stop + reach * n, stop, stop, stop + reach * n};
      for (double r = reach + 0.3; r <= 1.5 && detail::idle_clearance(chain, scene, run, obj, trial.duration) < 0.35;
           r += 0.3) {
        obj.path.times = {t_in - r / speed, t_in, t_out, t_out + r / speed};
        obj.path.points = {stop + r * n, stop, stop, stop + r * n};
      }
      trial.objects.push_back(obj);
      trial.aim = std::string("elbow during the ") + (at_grasp ? "grasp" : "pour") + ", clearance " +
                  std::to_string(target).substr(0, 5);
    } else if (kind == ScenarioKind::crossing) {
      // Across the can's nominal path during the carry.
      const double carry = events.pour_start - events.carry_start;
      const double t_c = events.carry_start + rng.uniform(0.15, 0.85) * carry;
      chain.forward_kinematics(run.at(t_c), data);
      const CanPose can = grasped_can(scene, data.p_tool, data.R_tool);
      const Vector3 centre = 0.5 * (can.bottom + can.mouth);
      chain.forward_kinematics(run.at(t_c + 0.02), data);
      const CanPose later = grasped_can(scene, data.p_tool, data.R_tool);
      Vector3 v = 0.5 * (later.bottom + later.mouth) - centre;
      v.z() = 0;
      Vector3 side = v.norm() > 1e-9 ? Vector3(-v.y(), v.x(), 0).normalized() : Vector3::UnitX();
      if (rng.uniform() < 0.5) side = -side;
      const double el = rng.uniform(-20.0, 20.0) * kDeg;
      const Vector3 d = (std::cos(el) * side + std::sin(el) * Vector3::UnitZ()).normalized();
      const double speed = rng.uniform(s.min_speed, s.max_speed);
      trial.objects.push_back(detail::passing_object(detail::ball(rng.uniform(0.03, 0.06)), centre, d, speed, t_c,
                                                     chain, scene, run, trial.duration));
      trial.aim = "the can's path";
    } else {  // crowd
      const int count = 3 + static_cast<int>(rng.uniform(0.0, 3.0));
      for (int i = 0, tries = 0; i < count; ++tries) {  // each object drawn until its script is valid
        if (tries > kMaxAttempts)
          throw std::runtime_error("pick_and_pour: crowd trial " + std::to_string(index) +
                                   ": no valid script for object " + std::to_string(i + 1) + " in " +
                                   std::to_string(kMaxAttempts) + " draws");
        const double t_c = rng.uniform(0.5, duration - 0.5);
        chain.forward_kinematics(run.at(t_c), data);
        // Aimed at the links the arm can move out of the way in its null space (links 3 to 6: upper arm,
        // elbow, forearm, wrist); the end effector and the can are the crossing scenario's.
        Vector3 a, b;
        chain.capsule_segment(data, 2 + static_cast<int>(rng.uniform(0.0, 4.0)), a, b);
        Vector3 point = a + rng.uniform(0.0, 1.0) * (b - a);
        const Vector3 d = detail::random_horizontal_ish(rng, 45.0 * kDeg);
        // Not every object is on a collision course: it misses the aim point by up to crowd_miss.
        Vector3 miss = rng.unit_vector();
        miss -= miss.dot(d) * d;
        if (miss.norm() > 1e-9) point += rng.uniform(0.0, s.crowd_miss) * miss.normalized();
        const double speed = rng.uniform(s.min_speed, s.max_speed);
        MovingObject obj =
            rng.uniform() < 0.7 ? detail::ball(rng.uniform(0.03, 0.06)) : detail::stick(0.025, rng.unit_vector());
        obj = detail::passing_object(obj, point, d, speed, t_c, chain, scene, run, trial.duration);
        if (!valid(obj)) continue;
        trial.objects.push_back(obj);
        ++i;
      }
      trial.aim = std::to_string(count) + " objects at the arm's links";
    }
    // Redraw scripts that would hit the shoulder links or start inside the arm.
    bool ok = true;
    for (const auto& obj : trial.objects) ok = ok && valid(obj);
    if (ok) break;
    if (attempt > kMaxAttempts)
      throw std::runtime_error(std::string("pick_and_pour: ") + to_string(kind) + " trial " + std::to_string(index) +
                               ": no valid obstacle script in " + std::to_string(kMaxAttempts) + " draws");
  }
  for (const auto& obj : trial.objects) trial.max_speed = std::max(trial.max_speed, obj.path.max_speed());
  return trial;
}

}  // namespace pick_and_pour
