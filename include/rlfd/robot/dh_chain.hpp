#pragma once
/// \file
/// Serial kinematic chains in standard Denavit–Hartenberg form.
///
/// A robot model is a type known at compile time (see robot/yumi.hpp for the YuMi):
///
///     struct MyArm {
///       static constexpr int dof = 3;
///       static constexpr std::array<DhRow, dof> dh{...};            // A_i = Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha)
///       static constexpr FixedTransform base = kIdentityTransform;  // root frame -> DH frame 0
///       static constexpr FixedTransform tool = kIdentityTransform;  // DH frame dof -> tool point
///       static constexpr std::array<double, dof> q_min{...}, q_max{...}, qd_max{...};  // rad, rad/s
///       static constexpr std::array<CapsuleSpec, N> capsules{...};  // link envelopes, gripper last
///     };
///
/// `SerialChain<Model, Scalar>` computes, without allocating and without throwing, the forward
/// kinematics of every frame (kept in a preallocated `Data`), the geometric tool Jacobian, the
/// linear Jacobian of any point attached to any link, and the frame velocities (v_B and omega of the
/// paper's Eq. 5). `DynamicSerialChain<Scalar>` does the same for a DH table given at run time.
///
/// Frames: "base frame" is the chain's root frame (yumi_body for the YuMi). DH frame 0 = base
/// transform applied; DH frame k = after joint k (joints 1..k move it); the tool point is
/// frame dof times the tool transform. Joint i turns about the z axis of frame i-1.

#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/robot/detail/dh_kernels.hpp"
#include "rlfd/robot/detail/sin_cos.hpp"
#include "rlfd/robot/link_geometry.hpp"

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace rlfd {

/// One row of a standard DH table: A_i = Rz(q_i + theta_offset) Tz(d) Tx(a) Rx(alpha).
/// Lengths in metres, angles in radians.
struct DhRow {
  double a;
  double alpha;
  double d;
  double theta_offset;
};

/// A constant rigid transform: rotation (row-major 3x3) and translation, metres.
struct FixedTransform {
  std::array<double, 9> rotation;
  std::array<double, 3> translation;
};

/// The identity transform.
constexpr FixedTransform kIdentityTransform{{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}, {0.0, 0.0, 0.0}};

/// A pure translation.
constexpr FixedTransform translation_transform(double x, double y, double z) noexcept {
  return FixedTransform{{1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}, {x, y, z}};
}

namespace detail {

template <typename Scalar>
Eigen::Matrix<Scalar, 3, 3> to_rotation(const FixedTransform& t) {
  Eigen::Matrix<Scalar, 3, 3> R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c)
      R(r, c) = Scalar(t.rotation[3 * static_cast<std::size_t>(r) + static_cast<std::size_t>(c)]);
  return R;
}

template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> to_vector(const std::array<double, 3>& v) {
  return Eigen::Matrix<Scalar, 3, 1>(Scalar(v[0]), Scalar(v[1]), Scalar(v[2]));
}

template <typename Scalar>
DhJoint<Scalar> to_joint(const DhRow& row) {
  using std::cos;
  using std::sin;
  return DhJoint<Scalar>{Scalar(row.a), Scalar(row.d), Scalar(cos(row.alpha)), Scalar(sin(row.alpha)),
                         Scalar(row.theta_offset)};
}

/// A capsule converted to the chain's scalar.
template <typename Scalar>
struct CapsuleData {
  int frame;
  Eigen::Matrix<Scalar, 3, 1> p0;
  Eigen::Matrix<Scalar, 3, 1> p1;
  Scalar radius;
};

template <typename Scalar>
CapsuleData<Scalar> to_capsule(const CapsuleSpec& c) {
  return CapsuleData<Scalar>{c.frame, to_vector<Scalar>(c.p0), to_vector<Scalar>(c.p1), Scalar(c.radius)};
}

template <std::size_t N>
constexpr bool capsule_frames_valid(const std::array<CapsuleSpec, N>& capsules, int dof) {
  for (std::size_t i = 0; i < N; ++i)
    if (capsules[i].frame < 0 || capsules[i].frame > dof || !(capsules[i].radius >= 0.0)) return false;
  return true;
}

template <std::size_t N>
constexpr bool limits_ordered(const std::array<double, N>& lo, const std::array<double, N>& hi,
                              const std::array<double, N>& vel) {
  for (std::size_t i = 0; i < N; ++i)
    if (!(lo[i] <= hi[i]) || !(vel[i] > 0.0)) return false;
  return true;
}

/// Twist angles the compile-time chain specialises on (exact double values only).
enum class AlphaKind { kZero, kPlusHalfPi, kMinusHalfPi, kGeneral };

constexpr AlphaKind alpha_kind(double alpha) {
  constexpr double kHalfPi = 1.5707963267948966;  // the double nearest pi/2
  if (alpha == 0.0) return AlphaKind::kZero;
  if (alpha == kHalfPi) return AlphaKind::kPlusHalfPi;
  if (alpha == -kHalfPi) return AlphaKind::kMinusHalfPi;
  return AlphaKind::kGeneral;
}

constexpr bool is_identity_rotation(const FixedTransform& t) {
  for (std::size_t i = 0; i < 9; ++i)
    if (t.rotation[i] != (i % 4 == 0 ? 1.0 : 0.0)) return false;
  return true;
}

template <typename Scalar>
Scalar quiet_nan() {
  return Eigen::NumTraits<Scalar>::quiet_NaN();
}

}  // namespace detail

/// A serial chain whose model (DH table, base, tool, limits, capsules) is the type `Model`.
/// All kinematic calls are `noexcept` and allocation-free. Out-of-limit q is accepted (it is
/// geometry); use within_limits() / clamp_position() where limits matter. Non-finite q yields
/// non-finite outputs (never a crash); callers on the online path check the result.
template <typename Model, typename Scalar = double>
class SerialChain {
 public:
  static constexpr int dof = Model::dof;
  static constexpr int num_capsules = static_cast<int>(std::tuple_size<decltype(Model::capsules)>::value);

  static_assert(dof > 0, "SerialChain: Model::dof must be positive");
  static_assert(std::tuple_size<decltype(Model::dh)>::value == static_cast<std::size_t>(dof),
                "SerialChain: Model::dh must have Model::dof rows");
  static_assert(std::tuple_size<decltype(Model::q_min)>::value == static_cast<std::size_t>(dof) &&
                    std::tuple_size<decltype(Model::q_max)>::value == static_cast<std::size_t>(dof) &&
                    std::tuple_size<decltype(Model::qd_max)>::value == static_cast<std::size_t>(dof),
                "SerialChain: Model::q_min, q_max and qd_max must have Model::dof entries");
  static_assert(detail::capsule_frames_valid(Model::capsules, Model::dof),
                "SerialChain: every capsule frame must be in 0..dof and every radius >= 0");
  static_assert(detail::limits_ordered(Model::q_min, Model::q_max, Model::qd_max),
                "SerialChain: need q_min <= q_max and qd_max > 0 for every joint");

  using JointVector = Eigen::Matrix<Scalar, dof, 1>;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Jacobian = Eigen::Matrix<Scalar, 6, dof>;  ///< rows vx vy vz wx wy wz
  using LinearJacobian = Eigen::Matrix<Scalar, 3, dof>;
  /// Number of DH frames kept in Data: 0..dof.
  static constexpr std::size_t kFrames = static_cast<std::size_t>(dof) + 1;

  /// Per-cycle results; allocate once, reuse every cycle.
  struct Data {
    std::array<Matrix3, kFrames> R;  ///< R[k]: orientation of DH frame k in the base frame
    std::array<Vector3, kFrames> p;  ///< p[k]: origin of DH frame k in the base frame
    Matrix3 R_tool;                  ///< tool-point orientation in the base frame
    Vector3 p_tool;                  ///< tool point in the base frame
    std::array<Vector3, kFrames> v;  ///< v[k]: linear velocity of origin k (after frame_velocities)
    std::array<Vector3, kFrames> w;  ///< w[k]: angular velocity of frame k (after frame_velocities)
  };

  /// Converts the model's constants to Scalar (cos/sin of alpha computed once).
  SerialChain() {
    for (std::size_t i = 0; i < static_cast<std::size_t>(dof); ++i) {
      joints_[i] = detail::to_joint<Scalar>(Model::dh[i]);
      q_min_(static_cast<Eigen::Index>(i)) = Scalar(Model::q_min[i]);
      q_max_(static_cast<Eigen::Index>(i)) = Scalar(Model::q_max[i]);
      qd_max_(static_cast<Eigen::Index>(i)) = Scalar(Model::qd_max[i]);
    }
    R_base_ = detail::to_rotation<Scalar>(Model::base);
    p_base_ = detail::to_vector<Scalar>(Model::base.translation);
    R_tool_ = detail::to_rotation<Scalar>(Model::tool);
    p_tool_ = detail::to_vector<Scalar>(Model::tool.translation);
    for (std::size_t c = 0; c < static_cast<std::size_t>(num_capsules); ++c)
      capsules_[c] = detail::to_capsule<Scalar>(Model::capsules[c]);
  }

  /// Forward kinematics: every DH frame and the tool point, in the base frame, one pass.
  /// T_k = T_base A_1(q_1) ... A_k(q_k); T_tool = T_dof T_tool_offset.
  void forward_kinematics(const JointVector& q, Data& data) const noexcept {
    // All sin/cos first, as one batch (vectorised for double and float), then the recursion.
    constexpr std::size_t kPadded = detail::padded_size(static_cast<std::size_t>(dof));
    std::array<Scalar, kPadded> theta, s, c;
    for (std::size_t k = 0; k < kPadded; ++k)
      theta[k] =
          k < static_cast<std::size_t>(dof) ? Scalar(q(static_cast<Eigen::Index>(k)) + joints_[k].offset) : Scalar(0);
    detail::SinCosArray<Scalar, kPadded>::run(theta, s, c);
    // Each joint's step is specialised at compile time on its row (alpha in {0, +-pi/2}, a = 0,
    // d = 0), which shortens the dependency chain from one frame to the next.
    data.R[0] = R_base_;
    data.p[0] = p_base_;
    fk_steps(s, c, data, std::make_index_sequence<static_cast<std::size_t>(dof)>{});
    const Matrix3& R_n = data.R[static_cast<std::size_t>(dof)];
    if constexpr (detail::is_identity_rotation(Model::tool)) {
      data.R_tool = R_n;
    } else {
      data.R_tool.noalias() = R_n * R_tool_;
    }
    data.p_tool = data.p[static_cast<std::size_t>(dof)];
    data.p_tool.noalias() += R_n * p_tool_;
  }

  /// Geometric Jacobian at the tool point, base frame: column i = [z_{i-1} × (p_tool − o_{i-1}); z_{i-1}].
  /// Needs forward_kinematics() on the same Data first.
  void tool_jacobian(const Data& data, Jacobian& J) const noexcept {
    for (int i = 0; i < dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const auto z = data.R[k].col(2);
      const Vector3 zv = z;
      detail::revolute_column(zv, data.p[k], data.p_tool, J.template block<3, 1>(0, i));
      J.template block<3, 1>(3, i) = zv;
    }
  }

  /// Linear Jacobian (3×dof, base frame) of a point rigidly attached to DH frame `frame` (0..dof),
  /// given by its current base-frame position: columns 0..frame-1 are z_j × (x − o_j), the rest 0.
  /// An invalid frame fills J with NaN.
  void point_jacobian(const Data& data, int frame, const Vector3& point_base, LinearJacobian& J) const noexcept {
    if (frame < 0 || frame > dof) {
      J.setConstant(detail::quiet_nan<Scalar>());
      return;
    }
    const Scalar x0 = point_base(0), x1 = point_base(1), x2 = point_base(2);  // locals: J may alias
    for (int i = 0; i < frame; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Matrix3& R = data.R[k];
      const Vector3& o = data.p[k];
      const Scalar dx = x0 - o(0), dy = x1 - o(1), dz = x2 - o(2);
      const Scalar zx = R(0, 2), zy = R(1, 2), zz = R(2, 2);
      J(0, i) = zy * dz - zz * dy;
      J(1, i) = zz * dx - zx * dz;
      J(2, i) = zx * dy - zy * dx;
    }
    for (int i = frame; i < dof; ++i) J.col(i).setZero();
  }

  /// Velocities of every DH frame for joint rates qdot (needs forward_kinematics first):
  /// w_k = w_{k-1} + z_{k-1} qdot_k, v_k = v_{k-1} + w_k × (o_k − o_{k-1}); v_0 = w_0 = 0.
  /// These are v_B and omega of Eq. (5): a point d away from origin k moves with v_k + w_k × d.
  void frame_velocities(const JointVector& qdot, Data& data) const noexcept {
    data.v[0].setZero();
    data.w[0].setZero();
    for (int i = 0; i < dof; ++i) {
      const auto k = static_cast<std::size_t>(i);
      data.w[k + 1] = data.w[k] + data.R[k].col(2) * qdot(i);
      const Vector3 r = data.p[k + 1] - data.p[k];
      data.v[k + 1] = data.v[k] + detail::cross3(data.w[k + 1], r);
    }
  }

  /// Velocity of a point rigidly attached to frame `frame`, at base-frame position point_base:
  /// v_frame + w_frame × (x − o_frame), Eq. (5). Needs frame_velocities first. NaN for a bad frame.
  Vector3 point_velocity(const Data& data, int frame, const Vector3& point_base) const noexcept {
    if (frame < 0 || frame > dof) return Vector3::Constant(detail::quiet_nan<Scalar>());
    const auto k = static_cast<std::size_t>(frame);
    const Vector3 r = point_base - data.p[k];
    return data.v[k] + detail::cross3(data.w[k], r);
  }

  /// End points of capsule `capsule` in the base frame (needs forward_kinematics). NaN for a bad index.
  void capsule_segment(const Data& data, int capsule, Vector3& a, Vector3& b) const noexcept {
    if (capsule < 0 || capsule >= num_capsules) {
      a.setConstant(detail::quiet_nan<Scalar>());
      b.setConstant(detail::quiet_nan<Scalar>());
      return;
    }
    const auto& c = capsules_[static_cast<std::size_t>(capsule)];
    const auto k = static_cast<std::size_t>(c.frame);
    const Matrix3& R = data.R[k];
    const Vector3& o = data.p[k];
    Scalar ra[3], rb[3];  // locals first: a and b may alias nothing, but the compiler cannot know
    for (int r = 0; r < 3; ++r) {
      ra[r] = o(r) + R(r, 0) * c.p0(0) + R(r, 1) * c.p0(1) + R(r, 2) * c.p0(2);
      rb[r] = o(r) + R(r, 0) * c.p1(0) + R(r, 1) * c.p1(1) + R(r, 2) * c.p1(2);
    }
    a = Vector3(ra[0], ra[1], ra[2]);
    b = Vector3(rb[0], rb[1], rb[2]);
  }

  /// Radius of capsule `capsule` (NaN for a bad index).
  Scalar capsule_radius(int capsule) const noexcept {
    if (capsule < 0 || capsule >= num_capsules) return detail::quiet_nan<Scalar>();
    return capsules_[static_cast<std::size_t>(capsule)].radius;
  }

  /// DH frame that carries capsule `capsule` (−1 for a bad index).
  int capsule_frame(int capsule) const noexcept {
    if (capsule < 0 || capsule >= num_capsules) return -1;
    return capsules_[static_cast<std::size_t>(capsule)].frame;
  }

  /// Lower joint position limits [rad].
  const JointVector& position_lower() const noexcept { return q_min_; }
  /// Upper joint position limits [rad].
  const JointVector& position_upper() const noexcept { return q_max_; }
  /// Joint speed limits [rad/s] (symmetric: |qdot_i| <= velocity_limit_i).
  const JointVector& velocity_limit() const noexcept { return qd_max_; }

  /// True when q_min <= q <= q_max for every joint (false for NaN).
  bool within_limits(const JointVector& q) const noexcept {
    for (int i = 0; i < dof; ++i)
      if (!(q(i) >= q_min_(i) && q(i) <= q_max_(i))) return false;
    return true;
  }

  /// True when |qdot_i| <= qd_max_i for every joint (false for NaN).
  bool within_velocity_limits(const JointVector& qdot) const noexcept {
    for (int i = 0; i < dof; ++i)
      if (!(qdot(i) >= -qd_max_(i) && qdot(i) <= qd_max_(i))) return false;
    return true;
  }

  /// q clamped into [q_min, q_max]; a NaN or infinite entry becomes the middle of its range.
  JointVector clamp_position(const JointVector& q) const noexcept {
    JointVector out;
    for (int i = 0; i < dof; ++i) {
      if (!detail::is_finite_value(q(i)))
        out(i) = Scalar(0.5) * (q_min_(i) + q_max_(i));
      else
        out(i) = q(i) < q_min_(i) ? q_min_(i) : (q(i) > q_max_(i) ? q_max_(i) : q(i));
    }
    return out;
  }

  /// qdot clamped per joint into [−qd_max, qd_max]; a NaN or infinite entry becomes 0.
  JointVector clamp_velocity(const JointVector& qdot) const noexcept {
    JointVector out;
    for (int i = 0; i < dof; ++i) {
      if (!detail::is_finite_value(qdot(i)))
        out(i) = Scalar(0);
      else
        out(i) = qdot(i) < -qd_max_(i) ? -qd_max_(i) : (qdot(i) > qd_max_(i) ? qd_max_(i) : qdot(i));
    }
    return out;
  }

  /// Smallest distance of q to a position limit over all joints [rad] (negative when outside).
  Scalar limit_margin(const JointVector& q) const noexcept {
    Scalar m = q(0) - q_min_(0);
    for (int i = 0; i < dof; ++i) {
      const Scalar lo = q(i) - q_min_(i);
      const Scalar hi = q_max_(i) - q(i);
      if (lo < m) m = lo;
      if (hi < m) m = hi;
    }
    return m;
  }

  /// Base transform (root frame -> DH frame 0).
  const Matrix3& base_rotation() const noexcept { return R_base_; }
  const Vector3& base_translation() const noexcept { return p_base_; }
  /// Tool transform (DH frame dof -> tool point).
  const Matrix3& tool_rotation() const noexcept { return R_tool_; }
  const Vector3& tool_translation() const noexcept { return p_tool_; }

 private:
  template <std::size_t K, std::size_t N>
  void fk_step(const std::array<Scalar, N>& s, const std::array<Scalar, N>& c, Data& data) const noexcept {
    constexpr DhRow row = Model::dh[K];
    constexpr detail::AlphaKind kind = detail::alpha_kind(row.alpha);
    const detail::DhJoint<Scalar>& j = joints_[K];
    const Matrix3& Rp = data.R[K];
    Matrix3& Rn = data.R[K + 1];
    const Vector3& pp = data.p[K];
    Vector3& pn = data.p[K + 1];
    for (int r = 0; r < 3; ++r) {
      const Scalar x = Rp(r, 0);
      const Scalar y = Rp(r, 1);
      const Scalar z = Rp(r, 2);
      const Scalar xn = c[K] * x + s[K] * y;  // Rz(theta): new x
      const Scalar yt = c[K] * y - s[K] * x;  // Rz(theta): new y before Rx(alpha)
      Rn(r, 0) = xn;
      if constexpr (kind == detail::AlphaKind::kZero) {
        Rn(r, 1) = yt;
        Rn(r, 2) = z;
      } else if constexpr (kind == detail::AlphaKind::kPlusHalfPi) {
        Rn(r, 1) = z;
        Rn(r, 2) = -yt;
      } else if constexpr (kind == detail::AlphaKind::kMinusHalfPi) {
        Rn(r, 1) = -z;
        Rn(r, 2) = yt;
      } else {
        Rn(r, 1) = j.cos_alpha * yt + j.sin_alpha * z;
        Rn(r, 2) = j.cos_alpha * z - j.sin_alpha * yt;
      }
      Scalar pr = pp(r);
      if constexpr (row.a != 0.0) pr += j.a * xn;
      if constexpr (row.d != 0.0) pr += j.d * z;
      pn(r) = pr;
    }
  }

  template <std::size_t N, std::size_t... K>
  void fk_steps(const std::array<Scalar, N>& s, const std::array<Scalar, N>& c, Data& data,
                std::index_sequence<K...>) const noexcept {
    (fk_step<K>(s, c, data), ...);
  }

  std::array<detail::DhJoint<Scalar>, static_cast<std::size_t>(dof)> joints_;
  std::array<detail::CapsuleData<Scalar>, static_cast<std::size_t>(num_capsules)> capsules_;
  JointVector q_min_, q_max_, qd_max_;
  Matrix3 R_base_, R_tool_;
  Vector3 p_base_, p_tool_;
};

// ------------------------------------------------------------------------------------------------

/// A DH chain described at run time (for robots not compiled in). Validated by DynamicSerialChain.
struct DynamicChainSpec {
  std::vector<DhRow> dh;                     ///< one row per joint
  FixedTransform base = kIdentityTransform;  ///< root frame -> DH frame 0
  FixedTransform tool = kIdentityTransform;  ///< DH frame dof -> tool point
  std::vector<double> q_min, q_max, qd_max;  ///< dof entries each, or empty (= unlimited)
  std::vector<CapsuleSpec> capsules;         ///< link envelopes (may be empty)
};

/// The same chain algorithms for a DH table given at run time (DoF = Eigen::Dynamic). The Data is
/// sized at setup by make_data(); the online calls then never allocate. They return false (and
/// leave outputs untouched, or NaN where a safe output is due) when the sizes do not match.
template <typename Scalar = double>
class DynamicSerialChain {
 public:
  using JointVector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  using Matrix3 = Eigen::Matrix<Scalar, 3, 3>;
  using Jacobian = Eigen::Matrix<Scalar, 6, Eigen::Dynamic>;
  using LinearJacobian = Eigen::Matrix<Scalar, 3, Eigen::Dynamic>;

  struct Data {
    std::vector<Matrix3> R;  ///< dof + 1 frames
    std::vector<Vector3> p;
    Matrix3 R_tool;
    Vector3 p_tool;
    std::vector<Vector3> v;
    std::vector<Vector3> w;
  };

  /// Validates and converts the spec; throws std::invalid_argument naming the offending entry.
  explicit DynamicSerialChain(const DynamicChainSpec& spec) {
    const std::size_t n = spec.dh.size();
    if (n == 0) throw std::invalid_argument("DynamicSerialChain: the DH table is empty");
    auto check_finite = [](double x, const std::string& what) {
      if (!detail::is_finite_value(x)) throw std::invalid_argument("DynamicSerialChain: " + what + " is not finite");
    };
    for (std::size_t i = 0; i < n; ++i) {
      const DhRow& r = spec.dh[i];
      const std::string row = "DH row " + std::to_string(i + 1);
      check_finite(r.a, row + " a");
      check_finite(r.alpha, row + " alpha");
      check_finite(r.d, row + " d");
      check_finite(r.theta_offset, row + " theta_offset");
      joints_.push_back(detail::to_joint<Scalar>(r));
    }
    for (std::size_t i = 0; i < 9; ++i) {
      check_finite(spec.base.rotation[i], "base rotation entry " + std::to_string(i));
      check_finite(spec.tool.rotation[i], "tool rotation entry " + std::to_string(i));
    }
    for (std::size_t i = 0; i < 3; ++i) {
      check_finite(spec.base.translation[i], "base translation entry " + std::to_string(i));
      check_finite(spec.tool.translation[i], "tool translation entry " + std::to_string(i));
    }
    const auto n_index = static_cast<Eigen::Index>(n);
    auto read_limits = [&](const std::vector<double>& values, double fallback, const char* name) {
      if (!values.empty() && values.size() != n)
        throw std::invalid_argument(std::string("DynamicSerialChain: ") + name + " has " +
                                    std::to_string(values.size()) + " entries, the DH table has " + std::to_string(n) +
                                    " joints");
      JointVector out(n_index);
      for (std::size_t i = 0; i < n; ++i) {
        const double x = values.empty() ? fallback : values[i];
        if (std::isnan(x))
          throw std::invalid_argument(std::string("DynamicSerialChain: ") + name + " of joint " +
                                      std::to_string(i + 1) + " is NaN");
        out(static_cast<Eigen::Index>(i)) = Scalar(x);
      }
      return out;
    };
    const double inf = std::numeric_limits<double>::infinity();
    q_min_ = read_limits(spec.q_min, -inf, "q_min");
    q_max_ = read_limits(spec.q_max, inf, "q_max");
    qd_max_ = read_limits(spec.qd_max, inf, "qd_max");
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<Eigen::Index>(i);
      if (!(spec.q_min.empty() || spec.q_max.empty()) && !(spec.q_min[i] <= spec.q_max[i]))
        throw std::invalid_argument("DynamicSerialChain: joint " + std::to_string(i + 1) + " has q_min > q_max");
      if (!(qd_max_(k) > Scalar(0)))
        throw std::invalid_argument("DynamicSerialChain: qd_max of joint " + std::to_string(i + 1) +
                                    " must be positive");
    }
    for (std::size_t c = 0; c < spec.capsules.size(); ++c) {
      const CapsuleSpec& cs = spec.capsules[c];
      if (cs.frame < 0 || static_cast<std::size_t>(cs.frame) > n)
        throw std::invalid_argument("DynamicSerialChain: capsule " + std::to_string(c) + " names frame " +
                                    std::to_string(cs.frame) + ", valid frames are 0.." + std::to_string(n));
      if (!(cs.radius >= 0.0) || !detail::is_finite_value(cs.radius))
        throw std::invalid_argument("DynamicSerialChain: capsule " + std::to_string(c) + " needs a finite radius >= 0");
      capsules_.push_back(detail::to_capsule<Scalar>(cs));
    }
    R_base_ = detail::to_rotation<Scalar>(spec.base);
    p_base_ = detail::to_vector<Scalar>(spec.base.translation);
    R_tool_ = detail::to_rotation<Scalar>(spec.tool);
    p_tool_ = detail::to_vector<Scalar>(spec.tool.translation);
  }

  /// Number of joints.
  int dof() const noexcept { return static_cast<int>(joints_.size()); }
  /// Number of capsules.
  int num_capsules() const noexcept { return static_cast<int>(capsules_.size()); }

  /// A Data sized for this chain (setup; allocates).
  Data make_data() const {
    Data d;
    const auto frames = joints_.size() + 1;
    d.R.assign(frames, Matrix3::Identity());
    d.p.assign(frames, Vector3::Zero());
    d.v.assign(frames, Vector3::Zero());
    d.w.assign(frames, Vector3::Zero());
    d.R_tool.setIdentity();
    d.p_tool.setZero();
    return d;
  }

  /// Forward kinematics of every frame and the tool (see SerialChain::forward_kinematics).
  bool forward_kinematics(const Eigen::Ref<const JointVector>& q, Data& data) const noexcept {
    if (!sized(data) || q.size() != dof()) return false;
    data.R[0] = R_base_;
    data.p[0] = p_base_;
    constexpr std::size_t kChunk = 8;  // sin/cos in batches of 8 joints, on the stack
    std::array<Scalar, kChunk> theta, s, c;
    const std::size_t n = joints_.size();
    for (std::size_t first = 0; first < n; first += kChunk) {
      for (std::size_t i = 0; i < kChunk; ++i) {
        const std::size_t k = first + i;
        theta[i] = k < n ? Scalar(q(static_cast<Eigen::Index>(k)) + joints_[k].offset) : Scalar(0);
      }
      detail::SinCosArray<Scalar, kChunk>::run(theta, s, c);
      for (std::size_t i = 0; i < kChunk && first + i < n; ++i) {
        const std::size_t k = first + i;
        detail::dh_step(joints_[k], s[i], c[i], data.R[k], data.p[k], data.R[k + 1], data.p[k + 1]);
      }
    }
    const Matrix3& R_n = data.R.back();
    data.R_tool.noalias() = R_n * R_tool_;
    data.p_tool = data.p.back();
    data.p_tool.noalias() += R_n * p_tool_;
    return true;
  }

  /// Geometric tool Jacobian (J must be 6 × dof).
  bool tool_jacobian(const Data& data, Jacobian& J) const noexcept {
    if (!sized(data) || J.cols() != dof()) return false;
    for (std::size_t k = 0; k < joints_.size(); ++k) {
      const auto i = static_cast<Eigen::Index>(k);
      const Vector3 z = data.R[k].col(2);
      detail::revolute_column(z, data.p[k], data.p_tool, J.template block<3, 1>(0, i));
      J.template block<3, 1>(3, i) = z;
    }
    return true;
  }

  /// Linear Jacobian of a point attached to frame `frame` (J must be 3 × dof). NaN for a bad frame.
  bool point_jacobian(const Data& data, int frame, const Vector3& point_base, LinearJacobian& J) const noexcept {
    if (!sized(data) || J.cols() != dof()) return false;
    if (frame < 0 || frame > dof()) {
      J.setConstant(detail::quiet_nan<Scalar>());
      return false;
    }
    for (int i = 0; i < dof(); ++i) {
      if (i < frame) {
        const auto k = static_cast<std::size_t>(i);
        const Vector3 z = data.R[k].col(2);
        detail::revolute_column(z, data.p[k], point_base, J.col(i));
      } else {
        J.col(i).setZero();
      }
    }
    return true;
  }

  /// Frame velocities v_k, w_k (Eq. 5), after forward_kinematics.
  bool frame_velocities(const Eigen::Ref<const JointVector>& qdot, Data& data) const noexcept {
    if (!sized(data) || qdot.size() != dof()) return false;
    data.v[0].setZero();
    data.w[0].setZero();
    for (std::size_t k = 0; k < joints_.size(); ++k) {
      data.w[k + 1] = data.w[k] + data.R[k].col(2) * qdot(static_cast<Eigen::Index>(k));
      const Vector3 r = data.p[k + 1] - data.p[k];
      data.v[k + 1] = data.v[k] + detail::cross3(data.w[k + 1], r);
    }
    return true;
  }

  /// Capsule end points in the base frame; NaN for a bad index or unsized data.
  void capsule_segment(const Data& data, int capsule, Vector3& a, Vector3& b) const noexcept {
    if (!sized(data) || capsule < 0 || capsule >= num_capsules()) {
      a.setConstant(detail::quiet_nan<Scalar>());
      b.setConstant(detail::quiet_nan<Scalar>());
      return;
    }
    const auto& c = capsules_[static_cast<std::size_t>(capsule)];
    const auto k = static_cast<std::size_t>(c.frame);
    a = data.p[k];
    a.noalias() += data.R[k] * c.p0;
    b = data.p[k];
    b.noalias() += data.R[k] * c.p1;
  }

  /// Capsule radius (NaN for a bad index).
  Scalar capsule_radius(int capsule) const noexcept {
    if (capsule < 0 || capsule >= num_capsules()) return detail::quiet_nan<Scalar>();
    return capsules_[static_cast<std::size_t>(capsule)].radius;
  }
  /// Frame of a capsule (−1 for a bad index).
  int capsule_frame(int capsule) const noexcept {
    if (capsule < 0 || capsule >= num_capsules()) return -1;
    return capsules_[static_cast<std::size_t>(capsule)].frame;
  }

  const JointVector& position_lower() const noexcept { return q_min_; }
  const JointVector& position_upper() const noexcept { return q_max_; }
  const JointVector& velocity_limit() const noexcept { return qd_max_; }

  /// True when q has dof entries and q_min <= q <= q_max (false for NaN).
  bool within_limits(const Eigen::Ref<const JointVector>& q) const noexcept {
    if (q.size() != dof()) return false;
    for (Eigen::Index i = 0; i < q.size(); ++i)
      if (!(q(i) >= q_min_(i) && q(i) <= q_max_(i))) return false;
    return true;
  }

 private:
  bool sized(const Data& data) const noexcept {
    const std::size_t frames = joints_.size() + 1;
    return data.R.size() == frames && data.p.size() == frames && data.v.size() == frames && data.w.size() == frames;
  }

  std::vector<detail::DhJoint<Scalar>> joints_;
  std::vector<detail::CapsuleData<Scalar>> capsules_;
  JointVector q_min_, q_max_, qd_max_;
  Matrix3 R_base_, R_tool_;
  Vector3 p_base_, p_tool_;
};

}  // namespace rlfd
