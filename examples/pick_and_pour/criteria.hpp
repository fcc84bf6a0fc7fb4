#pragma once
// Success of a pick-and-pour trial, as the paper defines it, and the geometry it needs.
//
// A trial succeeds when all four criteria hold:
//  1. grasp:     at the grasp time the TCP is within grasp_position of the can's grasp pose and its
//                orientation within grasp_angle of the grasp orientation (then the can is attached);
//  2. upright:   while the can is carried it never tilts more than `tilt` from the vertical unless its
//                mouth is over the bucket (no spill);
//  3. pour:      the can, carried, reaches pour_tilt with its mouth over the bucket's current position,
//                and never reaches pour_tilt elsewhere;
//  4. clearance: no link capsule of the arm, and no part of the carried can (the cylinder itself), ever
//                comes closer to an obstacle than `clearance` (default 0: never touches it).
// "Over the bucket": the mouth's horizontal distance to the bucket's axis is at most pour_radius.
// CriteriaMonitor takes one CycleState per control cycle and the grasp check, and says which criteria
// held; the geometry functions give the clearances it is fed.

#include "ik.hpp"
#include "task.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace pick_and_pour {

/// The tolerances of the success criteria (each is a flag of rlfd_pick_and_pour).
struct Tolerances {
  double grasp_position = 0.01;    ///< [m] --grasp-tol
  double grasp_angle = 10 * kDeg;  ///< [rad] --grasp-angle-tol (flag in degrees)
  /// [rad] --tilt-tol: the largest tilt away from the bucket (flag in degrees). A 12 cm can (radius
  /// 3.3 cm) filled to 10 cm spills beyond atan(2 / 3.3) ≈ 31°.
  double tilt = 30 * kDeg;
  double pour_tilt = 60 * kDeg;  ///< [rad] --pour-tilt: a tilt this large pours (flag in degrees)
  double pour_radius = 0.07;     ///< [m] --pour-radius: "over the bucket"
  double clearance = 0.0;        ///< [m] --clearance-tol: the clearance must stay above this
};

// ------------------------------------------------------------------------------------------ geometry

/// Distance from point p to the segment a–b.
inline double segment_point_distance(const Vector3& a, const Vector3& b, const Vector3& p) {
  const Vector3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

/// Clearance between a capsule (segment a–b, radius rc) and a sphere (centre c, radius rs): the
/// distance between their surfaces, negative when they overlap.
inline double capsule_sphere_clearance(const Vector3& a, const Vector3& b, double rc, const Vector3& c, double rs) {
  return segment_point_distance(a, b, c) - rc - rs;
}

/// Signed distance from point p to a solid cylinder (bottom centre, unit axis, height, radius):
/// positive outside, negative inside.
inline double cylinder_point_distance(const Vector3& bottom, const Vector3& axis, double height, double radius,
                                      const Vector3& p) {
  const Vector3 d = p - bottom;
  const double along = d.dot(axis);
  const double radial = (d - along * axis).norm();
  const double dz = std::max(-along, along - height);  // > 0 beyond an end cap
  const double dr = radial - radius;                   // > 0 outside the mantle
  if (dz <= 0 && dr <= 0) return std::max(dz, dr);
  return std::sqrt(std::max(dz, 0.0) * std::max(dz, 0.0) + std::max(dr, 0.0) * std::max(dr, 0.0));
}

/// The can as a cylinder in the base frame while it is grasped (tool pose p_tool, R_tool).
struct CanPose {
  Vector3 bottom = Vector3::Zero();  ///< centre of the bottom
  Vector3 axis = Vector3::UnitZ();   ///< unit axis, bottom to mouth
  Vector3 mouth = Vector3::Zero();   ///< centre of the top
};

/// The grasped can's pose for a TCP pose.
inline CanPose grasped_can(const Scene& scene, const Vector3& p_tool, const Matrix3& R_tool) {
  CanPose c;
  c.bottom = p_tool + R_tool * scene.bottom_in_tool();
  c.mouth = p_tool + R_tool * scene.mouth_in_tool();
  c.axis = R_tool.col(1);
  return c;
}

/// The can standing on the table at xy.
inline CanPose standing_can(const Scene& scene, const Vector2& xy) {
  CanPose c;
  c.bottom = Vector3(xy.x(), xy.y(), scene.table_z);
  c.axis = Vector3::UnitZ();
  c.mouth = c.bottom + scene.can_height * c.axis;
  return c;
}

/// Smallest clearance between the arm's link capsules (after forward kinematics into `data`), the
/// carried can (when `can` is given) and the obstacles; +inf without obstacles. `which` (optional)
/// receives the capsule (0..num_capsules-1, num_capsules for the can) and the obstacle of the minimum.
inline double arm_clearance(const Chain& chain, const Chain::Data& data, const Scene& scene, const CanPose* can,
                            const rlfd::Obstacle<double>* obstacles, int count, std::array<int, 2>* which = nullptr) {
  double best = std::numeric_limits<double>::infinity();
  if (which) *which = {-1, -1};
  for (int c = 0; c < Chain::num_capsules; ++c) {
    Vector3 a, b;
    chain.capsule_segment(data, c, a, b);
    const double r = chain.capsule_radius(c);
    for (int o = 0; o < count; ++o) {
      const double d = capsule_sphere_clearance(a, b, r, obstacles[o].center, obstacles[o].radius);
      if (d < best) {
        best = d;
        if (which) *which = {c, o};
      }
    }
  }
  if (can) {
    for (int o = 0; o < count; ++o) {
      const double d =
          cylinder_point_distance(can->bottom, can->axis, scene.can_height, scene.can_radius, obstacles[o].center) -
          obstacles[o].radius;
      if (d < best) {
        best = d;
        if (which) *which = {Chain::num_capsules, o};
      }
    }
  }
  return best;
}

// ------------------------------------------------------------------------------------------ criteria

/// The grasp check of criterion 1: position and orientation errors of the TCP against the grasp pose.
struct GraspCheck {
  double position_error = 0;  ///< [m]
  double angle_error = 0;     ///< [rad]
  bool ok = false;
};

/// Criterion 1 for a TCP pose and a can standing at can_xy.
inline GraspCheck check_grasp(const Scene& scene, const Tolerances& tol, const Vector3& p_tool, const Quat& q_tool,
                              const Vector2& can_xy) {
  const Pose target = grasp_pose(scene, can_xy);
  GraspCheck g;
  g.position_error = (p_tool - target.p).norm();
  g.angle_error = rlfd::quat_angle(q_tool, target.q);
  g.ok = g.position_error <= tol.grasp_position && g.angle_error <= tol.grasp_angle;
  return g;
}

/// What the monitor needs of one control cycle.
struct CycleState {
  double t = 0;                                                ///< [s]
  double dt = 0;                                               ///< the cycle's length [s]
  Vector3 p_tool = Vector3::Zero();                            ///< TCP position
  Matrix3 R_tool = Matrix3::Identity();                        ///< TCP orientation
  bool carried = false;                                        ///< the can is in the gripper
  Vector2 bucket = Vector2::Zero();                            ///< the bucket's current position (x, y)
  double clearance = std::numeric_limits<double>::infinity();  ///< arm_clearance of this cycle
  int mode = 0;               ///< row of the k table (0 task, 1 null space, 2 variant, 3 stop)
  bool outside_tube = false;  ///< the TCP is outside the ±λσ tube
};

/// The outcome of a trial.
struct TrialOutcome {
  bool grasp_ok = false;
  bool upright_ok = false;
  bool pour_ok = false;
  bool clearance_ok = true;
  bool success() const { return grasp_ok && upright_ok && pour_ok && clearance_ok; }

  GraspCheck grasp;  ///< the check at the grasp time
  bool grasp_checked = false;
  double max_tilt_carried = 0;  ///< largest tilt while carried [rad]
  double max_spill_tilt = 0;    ///< largest tilt while carried and not over the bucket [rad]
  double max_pour_tilt = 0;     ///< largest tilt while carried and over the bucket [rad]
  double pour_distance = std::numeric_limits<double>::quiet_NaN();  ///< mouth–bucket axis at the largest pour tilt [m]
  double min_clearance = std::numeric_limits<double>::infinity();   ///< over the trial [m]
  double first_contact_time = std::numeric_limits<double>::quiet_NaN();
  double time_outside_tube = 0;       ///< [s]
  std::array<double, 4> mode_time{};  ///< [s] per row of the k table
  double duration = 0;                ///< [s]
};

/// Watches a trial cycle by cycle and decides the criteria.
class CriteriaMonitor {
 public:
  CriteriaMonitor(const Scene& scene, const Tolerances& tol) : scene_(scene), tol_(tol) {}

  /// The grasp check at the grasp time (criterion 1).
  void on_grasp(const GraspCheck& g) {
    out_.grasp = g;
    out_.grasp_checked = true;
    out_.grasp_ok = g.ok;
  }

  /// One control cycle.
  void observe(const CycleState& s) {
    out_.duration += s.dt;
    if (s.outside_tube) out_.time_outside_tube += s.dt;
    if (s.mode >= 0 && s.mode < 4) out_.mode_time[static_cast<std::size_t>(s.mode)] += s.dt;
    if (s.clearance < out_.min_clearance) out_.min_clearance = s.clearance;
    if (!(s.clearance > tol_.clearance)) {
      if (out_.clearance_ok) out_.first_contact_time = s.t;
      out_.clearance_ok = false;
    }
    if (!s.carried) return;
    carried_ = true;
    const double tilt = can_tilt(s.R_tool);
    const CanPose can = grasped_can(scene_, s.p_tool, s.R_tool);
    const double distance = (can.mouth.head<2>() - s.bucket).norm();
    const bool over = distance <= tol_.pour_radius;
    out_.max_tilt_carried = std::max(out_.max_tilt_carried, tilt);
    if (over) {
      if (tilt > out_.max_pour_tilt) {
        out_.max_pour_tilt = tilt;
        out_.pour_distance = distance;
      }
      if (tilt >= tol_.pour_tilt) poured_over_ = true;
    } else {
      out_.max_spill_tilt = std::max(out_.max_spill_tilt, tilt);
      if (tilt > tol_.tilt) spilled_ = true;
      if (tilt >= tol_.pour_tilt) poured_elsewhere_ = true;
    }
  }

  /// The outcome after the last cycle.
  TrialOutcome finish() const {
    TrialOutcome o = out_;
    o.grasp_ok = out_.grasp_checked && out_.grasp.ok;
    o.upright_ok = o.grasp_ok && carried_ && !spilled_;
    o.pour_ok = o.grasp_ok && carried_ && poured_over_ && !poured_elsewhere_;
    return o;
  }

 private:
  Scene scene_;
  Tolerances tol_;
  TrialOutcome out_;
  bool carried_ = false, spilled_ = false, poured_over_ = false, poured_elsewhere_ = false;
};

// ------------------------------------------------------------------------------- physical criteria

/// The physical criteria of the MuJoCo backend (mujoco_simulation.hpp): the can held from the grasp to
/// the end of the pour, the water spilled before the pour and in the bucket at the end, contacts.
struct PhysicalTolerances {
  double max_spilled = 0.05;    ///< fraction of the water outside the can and the bucket before the pour
  double min_in_bucket = 0.90;  ///< fraction of the water in the bucket at the end
  double max_slip = 0.01;       ///< [m] held: the can stays this close to where the grasp holds it
};

/// What the physics says of one control cycle.
struct PhysicalState {
  double t = 0;
  bool grasped = false;      ///< the grasp is engaged
  bool before_pour = true;   ///< the model time is before the pour's start
  bool during_hold = false;  ///< between the grasp time and the end of the pour (model time)
  double slip = 0;           ///< [m] the can from where the grasp holds it
  int water = 0, in_can = 0, in_bucket = 0, outside = 0;
  double mesh_clearance = std::numeric_limits<double>::infinity();     ///< meshes (and the carried can) to obstacles
  double capsule_clearance = std::numeric_limits<double>::infinity();  ///< rlfd's capsules (and the can's) to obstacles
  /// The arm's and gripper's mesh clearance minus the arm's capsule clearance (+inf when no mesh is
  /// within the obstacles' margin): ≥ 0 when the capsules contain the meshes.
  double mesh_minus_capsule = std::numeric_limits<double>::infinity();
  /// The same with MuJoCo's own (MPR) mesh distances throughout.
  double mpr_minus_capsule = std::numeric_limits<double>::infinity();
  int contacts = 0;  ///< arm, gripper or can geoms touching an obstacle
};

/// The physical outcome of a trial.
struct PhysicalOutcome {
  bool grasped = false, held = false, spill_ok = false, bucket_ok = false, contact_free = true;
  bool success() const { return grasped && held && spill_ok && bucket_ok && contact_free; }
  double max_slip = 0;      ///< [m] from the grasp to the end of the pour
  double spilled = 0;       ///< largest fraction outside the can and the bucket before the pour
  double in_bucket = 0;     ///< fraction in the bucket at the end
  long contact_cycles = 0;  ///< cycles with a contact
  double first_contact_time = std::numeric_limits<double>::quiet_NaN();
  double min_mesh_clearance = std::numeric_limits<double>::infinity();
  double min_capsule_clearance = std::numeric_limits<double>::infinity();
  /// The smallest PhysicalState::mesh_minus_capsule over the trial.
  double min_mesh_minus_capsule = std::numeric_limits<double>::infinity();
  double worst_time = std::numeric_limits<double>::quiet_NaN();            ///< when that minimum occurred
  double min_mpr_minus_capsule = std::numeric_limits<double>::infinity();  ///< PhysicalState::mpr_minus_capsule
};

/// Watches a MuJoCo trial cycle by cycle and decides the physical criteria.
class PhysicalMonitor {
 public:
  explicit PhysicalMonitor(const PhysicalTolerances& tol) : tol_(tol) {}
  void observe(const PhysicalState& s) {
    out_.grasped = out_.grasped || s.grasped;
    if (s.grasped && s.during_hold) out_.max_slip = std::max(out_.max_slip, s.slip);
    if (s.before_pour && s.water > 0)
      out_.spilled = std::max(out_.spilled, static_cast<double>(s.outside) / static_cast<double>(s.water));
    if (s.water > 0) out_.in_bucket = static_cast<double>(s.in_bucket) / static_cast<double>(s.water);
    if (s.contacts > 0) {
      if (out_.contact_free) out_.first_contact_time = s.t;
      out_.contact_free = false;
      ++out_.contact_cycles;
    }
    out_.min_mesh_clearance = std::min(out_.min_mesh_clearance, s.mesh_clearance);
    out_.min_capsule_clearance = std::min(out_.min_capsule_clearance, s.capsule_clearance);
    out_.min_mpr_minus_capsule = std::min(out_.min_mpr_minus_capsule, s.mpr_minus_capsule);
    if (s.mesh_minus_capsule < out_.min_mesh_minus_capsule) {
      out_.min_mesh_minus_capsule = s.mesh_minus_capsule;
      out_.worst_time = s.t;
    }
  }
  PhysicalOutcome finish() const {
    PhysicalOutcome o = out_;
    o.held = o.grasped && o.max_slip <= tol_.max_slip;
    o.spill_ok = o.grasped && o.spilled <= tol_.max_spilled;
    o.bucket_ok = o.in_bucket >= tol_.min_in_bucket;
    return o;
  }

 private:
  PhysicalTolerances tol_;
  PhysicalOutcome out_;
};

}  // namespace pick_and_pour
