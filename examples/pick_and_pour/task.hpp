#pragma once
// The pick-and-pour task on the YuMi left arm: the scene (table, can, bucket), the task frames
// (base, can, bucket) and the poses that define the task in them, and a seeded random generator
// whose numbers are the same on every standard library.
//
// Frames and units: the robot base frame is yumi_body (z up, metres, seconds). The table top is the
// plane z = table_z. The can and the bucket are upright cylinders standing on the table; an object's
// frame has its origin at the centre of the object's bottom, z up, and x horizontal along the
// approach direction, `approach_yaw` from the base frame's x axis, the same wherever the object stands.
// (A cylinder looks the same from every side, so the yaw of its frame is a convention. One common
// approach direction also keeps the demonstrations' orientations comparable, which DTW relies on: with
// a yaw that followed each object's bearing, the orientation cost of Eq. (1) measured placements
// rather than phases, and misaligned the grasps by up to a second.)
//
// The grasp is a side grasp at grasp_height above the can's bottom: the tool's z axis (the approach
// axis of the gripper) along the frame's x, the tool's y axis up (the fingers close along the tool's
// x, horizontally), the TCP on the can's axis. The can's axis is then the tool's y axis, and a pour is
// a rotation of the tool about its z axis (horizontal): the can's mouth swings to the tool's −x side.

#include "ik.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace pick_and_pour {

using Vector2 = Eigen::Vector2d;
using Frame = rlfd::TaskFrame<double, 8>;

/// Number of task frames: base, can, bucket (in this order, the model's frame order).
constexpr int kNumFrames = 3;

/// Geometry of the scene [m].
struct Scene {
  double table_z = 0.0;       ///< height of the table top in the base frame
  double can_radius = 0.033;  ///< the can: an upright cylinder
  double can_height = 0.12;
  double grasp_height = 0.07;   ///< the TCP on the can's axis this far above its bottom
  double bucket_radius = 0.09;  ///< the bucket: an open upright cylinder
  double bucket_height = 0.10;
  /// The approach direction of every grasp and pour: the objects' frames have this yaw [rad].
  double approach_yaw = 10 * kDeg;

  /// The can's mouth (centre of its top) in the tool frame, while grasped: on the tool's +y axis.
  Vector3 mouth_in_tool() const { return Vector3(0.0, can_height - grasp_height, 0.0); }
  /// The can's bottom centre in the tool frame, while grasped.
  Vector3 bottom_in_tool() const { return Vector3(0.0, -grasp_height, 0.0); }
};

/// Where the can and the bucket stand (their bottom centres on the table, x and y).
struct Placement {
  Vector2 can = Vector2(0.45, 0.30);
  Vector2 bucket = Vector2(0.45, 0.02);
};

/// Rotation about z.
inline Matrix3 rot_z(double angle) { return Eigen::AngleAxisd(angle, Vector3::UnitZ()).toRotationMatrix(); }

/// The pose of an object's frame standing at xy on the table.
inline Pose object_pose(const Scene& scene, const Vector2& xy) {
  return Pose{Vector3(xy.x(), xy.y(), scene.table_z), rlfd::rotation_to_quat(rot_z(scene.approach_yaw))};
}

/// Composition a ∘ b of two poses (b expressed in a).
inline Pose compose(const Pose& a, const Pose& b) {
  return Pose{a.p + rlfd::quat_to_rotation(a.q) * b.p, rlfd::quat_multiply(a.q, b.q)};
}

/// The tool orientation of the side grasp in an object's frame: tool z = frame x, tool y = frame z,
/// tool x = frame y.
inline Matrix3 grasp_rotation_in_object() {
  Matrix3 R;
  R.col(0) = Vector3::UnitY();
  R.col(1) = Vector3::UnitZ();
  R.col(2) = Vector3::UnitX();
  return R;
}

/// The tool rotated by `angle` about its own z axis (the pour; positive angles swing the mouth to −x_tool).
inline Matrix3 tool_roll(double angle) { return rot_z(angle); }

/// The grasp pose of the TCP in the can's frame.
inline Pose grasp_in_can(const Scene& scene) {
  return Pose{Vector3(0.0, 0.0, scene.grasp_height), rlfd::rotation_to_quat(grasp_rotation_in_object())};
}

/// The grasp pose of the TCP in the base frame for a can standing at xy.
inline Pose grasp_pose(const Scene& scene, const Vector2& can_xy) {
  return compose(object_pose(scene, can_xy), grasp_in_can(scene));
}

/// The task frame of an object pose for the 8-D layout [t, x, y, z, qw, qx, qy, qz].
inline Frame frame_of(const Pose& pose) { return Frame::from_pose(pose.p, pose.q); }

/// The three task frames of a placement: base (identity), can, bucket.
inline std::array<Frame, kNumFrames> task_frames(const Scene& scene, const Vector2& can_xy, const Vector2& bucket_xy) {
  return {Frame::identity(8), frame_of(object_pose(scene, can_xy)), frame_of(object_pose(scene, bucket_xy))};
}

/// Tilt of the can's axis from the vertical [rad] for a TCP orientation (the can's axis is the tool's y).
inline double can_tilt(const Matrix3& R_tool) {
  const double c = std::clamp(R_tool.col(1).z(), -1.0, 1.0);
  return std::acos(c);
}

/// A seeded random generator (SplitMix64) with its own uniform and normal mappings, so that a seed
/// gives the same numbers with every compiler and standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  /// The next 64 random bits.
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [a, b).
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  /// Standard normal (Box–Muller).
  double normal() {
    double u = uniform();
    while (u <= 0.0) u = uniform();
    const double v = uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * v);
  }
  /// A uniformly distributed unit vector in 3-D.
  Vector3 unit_vector() {
    const double z = uniform(-1.0, 1.0);
    const double phi = uniform(0.0, 2.0 * kPi);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Vector3(r * std::cos(phi), r * std::sin(phi), z);
  }
  /// An independent generator for sub-stream `stream` of this seed (e.g. one per trial).
  static Rng stream(std::uint64_t seed, std::uint64_t stream_id) {
    Rng r(seed ^ (0xD1B54A32D192ED03ull * (stream_id + 1)));
    r.next();
    return r;
  }

 private:
  std::uint64_t state_;
};

/// Times of the task's events on a demonstration's clock [s].
struct DemoEvents {
  double approach_start = 0;  ///< leaves the pre-grasp pose toward the can
  double grasp_start = 0;     ///< at the can: the gripper starts closing
  double grasp = 0;           ///< the gripper holds the can (the grasp time)
  double lift_start = 0;      ///< starts lifting the can
  double carry_start = 0;     ///< leaves the lift pose toward the bucket
  double pour_start = 0;      ///< over the bucket: starts tilting
  double pour_full = 0;       ///< fully tilted
  double pour_back = 0;       ///< starts turning upright again
  double upright = 0;         ///< upright again
  double end = 0;             ///< the last sample
};

/// Ranges of the placements [m]: the can and the bucket stand in axis-aligned boxes of the table,
/// at least min_separation apart (centres).
struct PlacementRange {
  Vector2 can_min = Vector2(0.46, 0.24), can_max = Vector2(0.54, 0.38);
  Vector2 bucket_min = Vector2(0.44, -0.02), bucket_max = Vector2(0.54, 0.10);
  double min_separation = 0.22;

  /// The range grown by `margin` on every side.
  PlacementRange grown(double margin) const {
    PlacementRange r = *this;
    r.can_min.array() -= margin;
    r.can_max.array() += margin;
    r.bucket_min.array() -= margin;
    r.bucket_max.array() += margin;
    return r;
  }
  bool contains(const Placement& p) const {
    return (p.can.array() >= can_min.array()).all() && (p.can.array() <= can_max.array()).all() &&
           (p.bucket.array() >= bucket_min.array()).all() && (p.bucket.array() <= bucket_max.array()).all();
  }
};

/// A random placement from the range (uniform in the boxes, redrawn until the objects are apart).
inline Placement draw_placement(Rng& rng, const PlacementRange& range) {
  for (;;) {
    Placement p;
    p.can =
        Vector2(rng.uniform(range.can_min.x(), range.can_max.x()), rng.uniform(range.can_min.y(), range.can_max.y()));
    p.bucket = Vector2(rng.uniform(range.bucket_min.x(), range.bucket_max.x()),
                       rng.uniform(range.bucket_min.y(), range.bucket_max.y()));
    if ((p.can - p.bucket).norm() >= range.min_separation) return p;
  }
}

/// The scenarios, in the order `--scenario all` runs them.
enum class ScenarioKind { generalisation, moving_bucket, null_space, crossing, crowd };

inline const char* to_string(ScenarioKind k) {
  switch (k) {
    case ScenarioKind::generalisation: return "generalisation";
    case ScenarioKind::moving_bucket: return "moving-bucket";
    case ScenarioKind::null_space: return "null-space";
    case ScenarioKind::crossing: return "crossing";
    case ScenarioKind::crowd: return "crowd";
  }
  return "unknown";
}

inline const std::vector<ScenarioKind>& all_scenarios() {
  static const std::vector<ScenarioKind> k{ScenarioKind::generalisation, ScenarioKind::moving_bucket,
                                           ScenarioKind::null_space, ScenarioKind::crossing, ScenarioKind::crowd};
  return k;
}

}  // namespace pick_and_pour
