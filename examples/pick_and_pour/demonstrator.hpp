#pragma once
// The scripted demonstrator: human-like pick-and-pour demonstrations for the YuMi left arm.
//
// A demonstration is a chain of minimum-jerk segments between via poses (home → pre-grasp → grasp →
// dwell while the gripper closes → lift → pre-pour over the bucket → pour (roll about the tool's z
// axis) → dwell → upright again → rest). Per demonstration the via poses, the segment durations, the
// pour angle and a smooth non-linear time warp are drawn at random, and a smooth pose noise (a few
// low-frequency sines, smaller near the grasp) is added, as a person's demonstrations differ. The arm
// then follows the path by inverse kinematics (ik.hpp) at the sampling rate; a demonstration is
// rejected when a sample is out of reach, closer than the margin to a joint limit, or too fast for
// the joint speed limits. The recorded samples are the forward kinematics of the joint path, as in
// kinesthetic teaching: [t, x, y, z, qw, qx, qy, qz] of the TCP in the base frame.

#include "ik.hpp"
#include "task.hpp"

#include "rlfd/core/quaternion.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

namespace pick_and_pour {

/// The rest posture that the IK pulls the redundant joint toward [rad] (elbow out and up).
inline JointVector rest_posture() {
  JointVector q;
  q << -74.1, -128.8, 80.9, 27.0, -83.4, 49.4, -23.3;
  return q * kDeg;
}

/// The TCP's home pose, where every demonstration and every trial starts: in front of the arm, the
/// gripper horizontal along the approach direction, 0.24 m above the table.
inline Pose home_pose(const Scene& scene) {
  const Vector2 xy(0.36, 0.20);
  Pose frame = object_pose(scene, xy);
  frame.p.z() = scene.table_z + 0.24;
  return compose(frame, Pose{Vector3::Zero(), rlfd::rotation_to_quat(grasp_rotation_in_object())});
}

/// The home configuration (IK of home_pose from the rest posture). Throws if it is not reachable.
inline JointVector home_configuration(const Chain& chain, const Scene& scene) {
  const IkResult r = solve_ik(chain, home_pose(scene), rest_posture(), rest_posture());
  if (!r.converged) throw std::runtime_error("pick_and_pour: the home pose is out of reach");
  return r.q;
}

/// Settings of the demonstrator.
struct DemoSettings {
  double sample_period = 0.04;     ///< recording period [s] (25 Hz)
  double position_noise = 0.003;   ///< amplitude of the smooth position noise [m]
  double yaw_noise = 6.0 * kDeg;   ///< amplitude of the smooth noise about the vertical [rad]
  double tilt_noise = 1.5 * kDeg;  ///< amplitude of the smooth noise about horizontal axes [rad]
  double speed_fraction = 0.5;     ///< joint speeds stay below this fraction of the limits
  bool human = true;               ///< false: the nominal demonstration (no noise, no warp, mid durations)
  IkSettings ik;
};

/// One demonstration.
struct DemoResult {
  bool ok = false;
  std::string why;  ///< why it was rejected (empty when ok)
  Placement placement;
  Eigen::MatrixXd samples;          ///< 8×N: [t, x, y, z, qw, qx, qy, qz] of the TCP, base frame
  std::vector<JointVector> joints;  ///< the joint path, one per sample
  DemoEvents events;
  double pour_angle = 0;          ///< the roll of the pour [rad]
  double min_limit_margin = 0;    ///< smallest distance of the path to a joint limit [rad]
  double max_speed_fraction = 0;  ///< largest |q̇_i| / q̇_max,i on the path
};

namespace detail {

inline double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

/// q0 → q1 at fraction s (shortest arc).
inline Quat slerp(const Quat& q0, Quat q1, double s) {
  if (q0.dot(q1) < 0) q1 = -q1;
  return rlfd::quat_multiply(q0, rlfd::quat_exp(s * rlfd::quat_log(rlfd::quat_multiply(rlfd::quat_conjugate(q0), q1))));
}

/// A path of minimum-jerk segments between via poses. A segment moves along a straight line bulged by
/// `arc` at its middle, or, with a control point, along the quadratic Bézier curve through its ends
/// whose end tangents point at the control point (so a person's approach or lift blends into the next
/// motion without stopping). Its orientation turns with the first `turn` fraction of its time.
struct SegmentPath {
  struct Segment {
    double start = 0, duration = 0;
    Vector3 arc = Vector3::Zero();
    bool curved = false;
    Vector3 control = Vector3::Zero();
    double turn = 1.0;
  };
  std::vector<Pose> via{};  ///< via[0] the start, via[i + 1] the end of segment i
  std::vector<Segment> segments{};

  Segment& add(const Pose& to, double duration) {
    Segment g;
    g.start = segments.empty() ? 0.0 : segments.back().start + segments.back().duration;
    g.duration = duration;
    segments.push_back(g);
    via.push_back(to);
    return segments.back();
  }
  double start(std::size_t i) const { return segments[i].start; }
  double duration(std::size_t i) const { return segments[i].duration; }
  double total() const { return segments.back().start + segments.back().duration; }
  Pose at(double tau) const {
    std::size_t i = 0;
    while (i + 1 < segments.size() && tau >= segments[i + 1].start) ++i;
    const Segment& g = segments[i];
    const double u = g.duration > 0 ? (tau - g.start) / g.duration : 1.0;
    const double s = min_jerk(u);
    const Pose& a = via[i];
    const Pose& b = via[i + 1];
    Vector3 p = a.p + s * (b.p - a.p) + 4.0 * s * (1.0 - s) * g.arc;
    if (g.curved) p = (1.0 - s) * (1.0 - s) * a.p + 2.0 * s * (1.0 - s) * g.control + s * s * b.p;
    return Pose{p, slerp(a.q, b.q, min_jerk(g.turn > 0 ? u / g.turn : 1.0))};
  }
};

/// A smooth random signal: three sines per axis.
struct SmoothNoise {
  std::array<Vector3, 3> amplitude{}, frequency{}, phase{};
  SmoothNoise() = default;
  SmoothNoise(Rng& rng, double size) {
    for (std::size_t k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) {
        amplitude[k](a) = size / std::sqrt(3.0) * rng.uniform(0.5, 1.5);
        frequency[k](a) = rng.uniform(0.2, 1.2);
        phase[k](a) = rng.uniform(0.0, 2.0 * kPi);
      }
  }
  Vector3 at(double t) const {
    Vector3 v = Vector3::Zero();
    for (std::size_t k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) v(a) += amplitude[k](a) * std::sin(2.0 * kPi * frequency[k](a) * t + phase[k](a));
    return v;
  }
};

/// Smooth step from 0 (x ≤ a) to 1 (x ≥ b).
inline double smooth_step(double x, double a, double b) {
  return min_jerk(b > a ? (x - a) / (b - a) : (x >= b ? 1.0 : 0.0));
}

}  // namespace detail

/// Makes one demonstration for `placement`. With settings.human = false it is the nominal one (mid
/// durations, no noise, no warp), which the scenarios use to check that a placement is reachable.
inline DemoResult make_demonstration(const Chain& chain, const Scene& scene, const Placement& placement, Rng& rng,
                                     const DemoSettings& settings = {}) {
  DemoResult out;
  out.placement = placement;
  const bool human = settings.human;
  auto draw = [&](double lo, double hi) { return human ? rng.uniform(lo, hi) : 0.5 * (lo + hi); };

  // Via poses.
  const Pose can_frame = object_pose(scene, placement.can);
  const Pose bucket_frame = object_pose(scene, placement.bucket);
  const Pose grasp = grasp_pose(scene, placement.can);
  const Matrix3 R_grasp_local = grasp_rotation_in_object();
  // The approach comes in horizontally from behind the can: the reach curves through a point this far back.
  const Vector3 pre_grasp =
      (compose(can_frame,
               Pose{Vector3(-draw(0.06, 0.10), 0.0, scene.grasp_height + draw(0.0, 0.03)), Quat(1, 0, 0, 0)}))
          .p;
  const double pour_height = scene.bucket_height + draw(0.10, 0.13);  // TCP above the bucket's bottom
  const double pour_offset = draw(0.04, 0.05);                        // TCP beside the axis, opposite the mouth
  out.pour_angle = draw(100.0, 115.0) * kDeg;
  const Pose pre_pour =
      compose(bucket_frame, Pose{Vector3(0.0, pour_offset, pour_height), rlfd::rotation_to_quat(R_grasp_local)});
  const Pose poured = compose(bucket_frame, Pose{Vector3(0.0, pour_offset, pour_height),
                                                 rlfd::rotation_to_quat(R_grasp_local * tool_roll(out.pour_angle))});
  // The can is lifted straight up first: the carry curves through a point above the grasp, and a
  // person's carries differ (higher or lower, to either side).
  Vector3 side = Vector3::UnitZ().cross(pre_pour.p - grasp.p);
  side = side.norm() > 1e-9 ? side.normalized() : Vector3::UnitY();
  const Vector3 lift = grasp.p + Vector3(0, 0, draw(0.10, 0.20)) + draw(-0.06, 0.06) * side;

  detail::SegmentPath path;
  const Pose home = home_pose(scene);
  path.via.push_back(home);
  path.add(home, draw(0.3, 0.6));                 // 0: still at home
  auto& reach = path.add(grasp, draw(2.4, 3.4));  // 1: reach and approach
  reach.curved = true;
  reach.control = pre_grasp;
  reach.turn = 0.7;
  path.add(grasp, draw(0.5, 0.8));                   // 2: the gripper closes
  auto& carry = path.add(pre_pour, draw(2.4, 3.4));  // 3: lift and carry
  carry.curved = true;
  carry.control = lift;
  path.add(poured, draw(1.0, 1.4));    // 4: tilt
  path.add(poured, draw(0.6, 1.0));    // 5: pour
  path.add(pre_pour, draw(0.8, 1.2));  // 6: upright again
  path.add(pre_pour, draw(0.3, 0.5));  // 7: rest
  const double T_nominal = path.total();

  // Time warp t = scale · W(τ), W(τ) = τ + Σ_k a_k T/(πk) sin(πkτ/T): monotone for Σ|a_k| < 1, W(0) = 0, W(T) = T.
  const double scale = human ? rng.uniform(0.9, 1.15) : 1.0;
  const double a1 = human ? rng.uniform(-0.2, 0.2) : 0.0;
  const double a2 = human ? rng.uniform(-0.15, 0.15) : 0.0;
  auto warp = [&](double tau) {
    return scale * (tau + a1 * T_nominal / kPi * std::sin(kPi * tau / T_nominal) +
                    a2 * T_nominal / (2.0 * kPi) * std::sin(2.0 * kPi * tau / T_nominal));
  };
  auto unwarp = [&](double t) {  // bisection on the monotone warp
    double lo = 0.0, hi = T_nominal;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (warp(mid) < t ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  };
  const double T = warp(T_nominal);
  out.events.approach_start = warp(path.start(1) + 0.7 * path.duration(1));
  out.events.grasp_start = warp(path.start(2));
  out.events.grasp = warp(path.start(2) + 0.5 * path.duration(2));
  out.events.lift_start = warp(path.start(3));
  out.events.carry_start = warp(path.start(3) + 0.3 * path.duration(3));
  out.events.pour_start = warp(path.start(4));
  out.events.pour_full = warp(path.start(5));
  out.events.pour_back = warp(path.start(6));
  out.events.upright = warp(path.start(7));

  // Pose noise, quieter from the last part of the approach until the can is lifted.
  const detail::SmoothNoise pos_noise =
      human ? detail::SmoothNoise(rng, settings.position_noise) : detail::SmoothNoise();
  const detail::SmoothNoise tilt_noise = human ? detail::SmoothNoise(rng, settings.tilt_noise) : detail::SmoothNoise();
  const detail::SmoothNoise yaw_noise = human ? detail::SmoothNoise(rng, settings.yaw_noise) : detail::SmoothNoise();
  auto envelope = [&](double tau) {
    const double in =
        detail::smooth_step(tau, path.start(1) + 0.6 * path.duration(1), path.start(1) + 0.85 * path.duration(1));
    const double out_ = 1.0 - detail::smooth_step(tau, path.start(3), path.start(3) + 0.3 * path.duration(3));
    return 1.0 - 0.75 * std::min(in, out_);
  };

  const auto n = static_cast<Eigen::Index>(std::floor(T / settings.sample_period + 1e-9)) + 1;
  out.samples.resize(8, n);
  out.joints.resize(static_cast<std::size_t>(n));
  const JointVector rest = rest_posture();
  JointVector q = home_configuration(chain, scene);
  out.min_limit_margin = chain.limit_margin(q);
  Quat q_previous = Quat::Zero();
  for (Eigen::Index k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * settings.sample_period;
    const double tau = unwarp(std::min(t, T));
    Pose target = path.at(tau);
    if (human) {
      const double e = envelope(tau);
      target.p += e * pos_noise.at(t);
      Vector3 rotation = tilt_noise.at(t);  // about the base frame's axes: x, y tilt, z (yaw) larger
      rotation.z() = yaw_noise.at(t).z();
      target.q = rlfd::quat_multiply(rlfd::quat_exp(e * rotation), target.q);
    }
    const IkResult r = solve_ik(chain, target, q, rest, settings.ik);
    if (!r.converged) {
      out.why = "sample " + std::to_string(k) + " (t = " + std::to_string(t) + " s) is out of reach";
      return out;
    }
    if (k > 0) {
      const JointVector speed = (r.q - q).cwiseAbs() / settings.sample_period;
      const double fraction = speed.cwiseQuotient(chain.velocity_limit()).maxCoeff();
      out.max_speed_fraction = std::max(out.max_speed_fraction, fraction);
      if (fraction > settings.speed_fraction) {
        out.why = "sample " + std::to_string(k) + " (t = " + std::to_string(t) + " s) needs " +
                  std::to_string(fraction * 100.0) + " % of a joint's speed limit";
        return out;
      }
    }
    q = r.q;
    out.min_limit_margin = std::min(out.min_limit_margin, chain.limit_margin(q));
    out.joints[static_cast<std::size_t>(k)] = q;
    const Pose recorded = tcp_pose(chain, q);
    Quat qr = recorded.q;
    if (k > 0 && qr.dot(q_previous) < 0) qr = -qr;  // hemisphere-continuous
    q_previous = qr;
    out.samples(0, k) = t;
    out.samples.block<3, 1>(1, k) = recorded.p;
    out.samples.block<4, 1>(4, k) = qr;
  }
  out.events.end = out.samples(0, n - 1);
  out.ok = true;
  return out;
}

/// `count` accepted demonstrations at random placements; rejected ones are redrawn (their number is
/// returned in `rejected`). Throws after many rejections in a row.
inline std::vector<DemoResult> make_demonstrations(const Chain& chain, const Scene& scene, int count, Rng& rng,
                                                   const PlacementRange& range, const DemoSettings& settings,
                                                   int& rejected) {
  std::vector<DemoResult> demos;
  rejected = 0;
  int in_a_row = 0;
  while (static_cast<int>(demos.size()) < count) {
    const Placement p = draw_placement(rng, range);
    DemoResult d = make_demonstration(chain, scene, p, rng, settings);
    if (d.ok) {
      demos.push_back(std::move(d));
      in_a_row = 0;
    } else {
      ++rejected;
      if (++in_a_row > 200)
        throw std::runtime_error("pick_and_pour: 200 placements in a row were out of reach: " + d.why);
    }
  }
  return demos;
}

}  // namespace pick_and_pour
