#pragma once
/// \file
/// Unit quaternions as plain 4-vectors.
///
/// Convention (used everywhere in rlfd):
/// - storage order (w, x, y, z): element 0 is the scalar part, elements 1..3 the vector part;
///   this is NOT Eigen::Quaternion's internal (x, y, z, w) order, and rlfd never uses that class;
/// - Hamilton product, i*j = k, so q_a ⊗ q_b rotates first by q_b, then by q_a, and
///   quat_to_rotation(q_a ⊗ q_b) = quat_to_rotation(q_a) * quat_to_rotation(q_b);
/// - q and -q are the same rotation; functions that compare or log rotations are sign-invariant.
///
/// Every function here is noexcept and allocation-free except quat_normalized, which throws on a
/// zero or non-finite input. Inputs may be any Eigen 4-vector expression (e.g. `x.segment<4>(4)`).

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"

namespace rlfd {

/// A quaternion in (w, x, y, z) order.
template <typename Scalar>
using Quaternion = Eigen::Matrix<Scalar, 4, 1>;

namespace detail {

/// Compile-time check that an expression is a column vector of length N (or of dynamic size).
template <typename Derived, int N>
constexpr void static_check_vector_size() {
  static_assert(Derived::ColsAtCompileTime == 1 || Derived::ColsAtCompileTime == Eigen::Dynamic,
                "rlfd: expected a column vector");
  static_assert(Derived::RowsAtCompileTime == N || Derived::RowsAtCompileTime == Eigen::Dynamic,
                "rlfd: vector has the wrong compile-time size");
}

/// Copies a 4-vector expression into a Quaternion (checks the size at compile time when known).
template <typename Derived>
Quaternion<typename Derived::Scalar> to_quaternion(const Eigen::MatrixBase<Derived>& q) noexcept {
  static_check_vector_size<Derived, 4>();
  eigen_assert(q.size() == 4);
  return Quaternion<typename Derived::Scalar>(q(0), q(1), q(2), q(3));
}

/// Copies a 3-vector expression into a fixed 3-vector.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> to_vector3(const Eigen::MatrixBase<Derived>& v) noexcept {
  static_check_vector_size<Derived, 3>();
  eigen_assert(v.size() == 3);
  return Eigen::Matrix<typename Derived::Scalar, 3, 1>(v(0), v(1), v(2));
}

/// q divided by its largest |entry| (unchanged if that is 0 or not finite), so that norms of very large
/// or very small quaternions neither overflow nor underflow. The rotation is unchanged.
template <typename Scalar>
Quaternion<Scalar> balanced(const Quaternion<Scalar>& q) noexcept {
  using std::abs;
  Scalar m = abs(q(0));
  for (int i = 1; i < 4; ++i) {
    const Scalar a = abs(q(i));
    if (a > m) m = a;
  }
  if (m > Scalar(0) && m <= Eigen::NumTraits<Scalar>::highest()) return q / m;
  return q;
}

/// Below this |v|, sin(|v|/2)/|v| and atan(s)/s use their Taylor series (error < eps).
template <typename Scalar>
Scalar quat_series_threshold() noexcept {
  using std::sqrt;
  return sqrt(sqrt(Eigen::NumTraits<Scalar>::epsilon()));
}

}  // namespace detail

/// The identity rotation (1, 0, 0, 0).
template <typename Scalar>
Quaternion<Scalar> quat_identity() noexcept {
  return Quaternion<Scalar>(Scalar(1), Scalar(0), Scalar(0), Scalar(0));
}

/// Hamilton product a ⊗ b in (w, x, y, z) order: [aw bw − av·bv, aw bv + bw av + av × bv].
template <typename DerivedA, typename DerivedB>
Quaternion<typename DerivedA::Scalar> quat_multiply(const Eigen::MatrixBase<DerivedA>& a_in,
                                                    const Eigen::MatrixBase<DerivedB>& b_in) noexcept {
  using Scalar = typename DerivedA::Scalar;
  const Quaternion<Scalar> a = detail::to_quaternion(a_in);
  const Quaternion<Scalar> b = detail::to_quaternion(b_in);
  return Quaternion<Scalar>(
      a(0) * b(0) - a(1) * b(1) - a(2) * b(2) - a(3) * b(3), a(0) * b(1) + a(1) * b(0) + a(2) * b(3) - a(3) * b(2),
      a(0) * b(2) - a(1) * b(3) + a(2) * b(0) + a(3) * b(1), a(0) * b(3) + a(1) * b(2) - a(2) * b(1) + a(3) * b(0));
}

/// Conjugate (w, −x, −y, −z); the inverse rotation of a unit quaternion.
template <typename Derived>
Quaternion<typename Derived::Scalar> quat_conjugate(const Eigen::MatrixBase<Derived>& q_in) noexcept {
  const auto q = detail::to_quaternion(q_in);
  return Quaternion<typename Derived::Scalar>(q(0), -q(1), -q(2), -q(3));
}

/// Left-multiplication matrix: quat_left_matrix(q) * p = q ⊗ p.
/// For a unit q it is orthogonal; it is the quaternion block of a task frame's A (see task_frame.hpp).
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 4> quat_left_matrix(const Eigen::MatrixBase<Derived>& q_in) noexcept {
  const auto q = detail::to_quaternion(q_in);
  Eigen::Matrix<typename Derived::Scalar, 4, 4> m;
  m << q(0), -q(1), -q(2), -q(3), q(1), q(0), -q(3), q(2), q(2), q(3), q(0), -q(1), q(3), -q(2), q(1), q(0);
  return m;
}

/// Right-multiplication matrix: quat_right_matrix(q) * p = p ⊗ q.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 4, 4> quat_right_matrix(const Eigen::MatrixBase<Derived>& q_in) noexcept {
  const auto q = detail::to_quaternion(q_in);
  Eigen::Matrix<typename Derived::Scalar, 4, 4> m;
  m << q(0), -q(1), -q(2), -q(3), q(1), q(0), q(3), -q(2), q(2), -q(3), q(0), q(1), q(3), q(2), -q(1), q(0);
  return m;
}

/// Sign-invariant angle in [0, π] of the rotation that takes a to b (the geodesic distance on SO(3)):
/// θ = 2·atan2(‖vec(a* ⊗ b)‖, |a·b|). The atan2 form stays accurate near 0 and near π (an acos of the
/// dot product loses half the digits there), and the inputs need not be normalised.
/// NaN in, NaN out; a zero quaternion gives 0.
template <typename DerivedA, typename DerivedB>
typename DerivedA::Scalar quat_angle(const Eigen::MatrixBase<DerivedA>& a_in,
                                     const Eigen::MatrixBase<DerivedB>& b_in) noexcept {
  using Scalar = typename DerivedA::Scalar;
  using std::abs;
  using std::atan2;
  const Quaternion<Scalar> a = detail::balanced(detail::to_quaternion(a_in));
  const Quaternion<Scalar> b = detail::balanced(detail::to_quaternion(b_in));
  // a* ⊗ b = [a·b, a_w b_v − b_w a_v − a_v × b_v], grouped so that b = ±a gives exactly zero.
  const Eigen::Matrix<Scalar, 3, 1> r((a(0) * b(1) - b(0) * a(1)) - (a(2) * b(3) - a(3) * b(2)),
                                      (a(0) * b(2) - b(0) * a(2)) - (a(3) * b(1) - a(1) * b(3)),
                                      (a(0) * b(3) - b(0) * a(3)) - (a(1) * b(2) - a(2) * b(1)));
  const Scalar dot = a(0) * b(0) + a(1) * b(1) + a(2) * b(2) + a(3) * b(3);
  return Scalar(2) * atan2(r.norm(), abs(dot));
}

/// Logarithm map: the rotation vector (angle · axis, full angle, ‖v‖ ≤ π) of the rotation q.
/// Sign-invariant: quat_log(q) = quat_log(−q) (the representative with w ≥ 0 is used), and scale-
/// invariant (q need not be unit). Uses a series below |vec| ≈ eps^(1/4)·|w| so it is exact and
/// smooth at the identity. A zero quaternion or NaN gives NaN.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 1> quat_log(const Eigen::MatrixBase<Derived>& q_in) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  using std::atan2;
  using std::sqrt;
  Quaternion<Scalar> q = detail::balanced(detail::to_quaternion(q_in));
  if (q(0) < Scalar(0)) q = -q;
  const Eigen::Matrix<Scalar, 3, 1> v = q.template tail<3>();
  const Scalar n2 = v.squaredNorm();  // no overflow: q is balanced, its entries are at most 1
  const Scalar w = q(0);
  const Scalar threshold = detail::quat_series_threshold<Scalar>();
  Scalar factor;  // angle / n = 2 atan2(n, w) / n
  if (n2 < threshold * threshold * w * w) {
    // Series in n² only (no square root), so the result is also smooth for autodiff at the identity.
    factor = (Scalar(2) / w) * (Scalar(1) - n2 / (Scalar(3) * w * w));
  } else if (n2 > Scalar(0)) {
    const Scalar n = sqrt(n2);
    factor = Scalar(2) * atan2(n, w) / n;
  } else {
    factor = Eigen::NumTraits<Scalar>::quiet_NaN();  // zero quaternion: no rotation defined
  }
  return factor * v;
}

/// Exponential map: the unit quaternion [cos(‖v‖/2), sin(‖v‖/2)·v/‖v‖] of the rotation vector v.
/// Inverse of quat_log for ‖v‖ < π; uses a series near 0. Any v (huge included) gives a unit quaternion.
template <typename Derived>
Quaternion<typename Derived::Scalar> quat_exp(const Eigen::MatrixBase<Derived>& v_in) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  using std::cos;
  using std::sin;
  const Eigen::Matrix<Scalar, 3, 1> v = detail::to_vector3(v_in);
  Scalar largest = abs(v(0));
  if (abs(v(1)) > largest) largest = abs(v(1));
  if (abs(v(2)) > largest) largest = abs(v(2));
  Quaternion<Scalar> q;
  if (largest < Scalar(0.5) * detail::quat_series_threshold<Scalar>()) {
    // ‖v‖ < threshold: series in θ² only (error below eps, and smooth for autodiff at v = 0).
    const Scalar theta2 = v.squaredNorm();
    q(0) = Scalar(1) - theta2 / Scalar(8);
    q.template tail<3>() = (Scalar(0.5) - theta2 / Scalar(48)) * v;
    return q;
  }
  // ‖v‖ without overflow of the squares: scale by the largest |v_i| first.
  const Scalar theta = largest <= Eigen::NumTraits<Scalar>::highest() ? largest * (v / largest).norm() : v.norm();
  const Scalar half = Scalar(0.5) * theta;
  const Scalar s = sin(half) / theta;  // sin(θ/2) / θ
  q(0) = cos(half);
  q.template tail<3>() = s * v;
  return q;
}

/// The unit quaternion q/‖q‖. Throws std::invalid_argument if q is zero or not finite, since no rotation
/// is defined then. The input is first divided by its largest |entry|, so tiny and huge quaternions
/// normalise without underflow or overflow. For setup code; not noexcept.
template <typename Derived>
Quaternion<typename Derived::Scalar> quat_normalized(const Eigen::MatrixBase<Derived>& q_in) {
  using Scalar = typename Derived::Scalar;
  const Quaternion<Scalar> q = detail::balanced(detail::to_quaternion(q_in));
  check_argument(detail::all_finite_values(q), "quat_normalized: quaternion (", q(0), ", ", q(1), ", ", q(2), ", ",
                 q(3), ") is not finite");
  const Scalar n = q.norm();
  check_argument(n > Scalar(0), "quat_normalized: cannot normalise the zero quaternion");
  return q / n;
}

/// Rotation matrix of q (w, x, y, z); q need not be unit (it is divided by ‖q‖²). Zero gives NaN.
template <typename Derived>
Eigen::Matrix<typename Derived::Scalar, 3, 3> quat_to_rotation(const Eigen::MatrixBase<Derived>& q_in) noexcept {
  using Scalar = typename Derived::Scalar;
  const Quaternion<Scalar> q = detail::balanced(detail::to_quaternion(q_in));
  const Scalar s = Scalar(2) / q.squaredNorm();
  const Scalar w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix<Scalar, 3, 3> r;
  r(0, 0) = Scalar(1) - s * (y * y + z * z);
  r(0, 1) = s * (x * y - w * z);
  r(0, 2) = s * (x * z + w * y);
  r(1, 0) = s * (x * y + w * z);
  r(1, 1) = Scalar(1) - s * (x * x + z * z);
  r(1, 2) = s * (y * z - w * x);
  r(2, 0) = s * (x * z - w * y);
  r(2, 1) = s * (y * z + w * x);
  r(2, 2) = Scalar(1) - s * (x * x + y * y);
  return r;
}

/// Unit quaternion (w ≥ 0) of a rotation matrix, by Shepperd's method (the largest of w², x², y², z²
/// is computed first, so it is accurate for every rotation, including angles near π).
template <typename Derived>
Quaternion<typename Derived::Scalar> rotation_to_quat(const Eigen::MatrixBase<Derived>& r) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::sqrt;
  static_assert((Derived::RowsAtCompileTime == 3 || Derived::RowsAtCompileTime == Eigen::Dynamic) &&
                    (Derived::ColsAtCompileTime == 3 || Derived::ColsAtCompileTime == Eigen::Dynamic),
                "rotation_to_quat: expected a 3x3 matrix");
  eigen_assert(r.rows() == 3 && r.cols() == 3);
  const Scalar trace = r(0, 0) + r(1, 1) + r(2, 2);
  Quaternion<Scalar> q;
  if (trace >= r(0, 0) && trace >= r(1, 1) && trace >= r(2, 2)) {
    const Scalar t = sqrt(Scalar(1) + trace) * Scalar(2);  // 4w
    q(0) = Scalar(0.25) * t;
    q(1) = (r(2, 1) - r(1, 2)) / t;
    q(2) = (r(0, 2) - r(2, 0)) / t;
    q(3) = (r(1, 0) - r(0, 1)) / t;
  } else if (r(0, 0) >= r(1, 1) && r(0, 0) >= r(2, 2)) {
    const Scalar t = sqrt(Scalar(1) + r(0, 0) - r(1, 1) - r(2, 2)) * Scalar(2);  // 4x
    q(0) = (r(2, 1) - r(1, 2)) / t;
    q(1) = Scalar(0.25) * t;
    q(2) = (r(0, 1) + r(1, 0)) / t;
    q(3) = (r(0, 2) + r(2, 0)) / t;
  } else if (r(1, 1) >= r(2, 2)) {
    const Scalar t = sqrt(Scalar(1) - r(0, 0) + r(1, 1) - r(2, 2)) * Scalar(2);  // 4y
    q(0) = (r(0, 2) - r(2, 0)) / t;
    q(1) = (r(0, 1) + r(1, 0)) / t;
    q(2) = Scalar(0.25) * t;
    q(3) = (r(1, 2) + r(2, 1)) / t;
  } else {
    const Scalar t = sqrt(Scalar(1) - r(0, 0) - r(1, 1) + r(2, 2)) * Scalar(2);  // 4z
    q(0) = (r(1, 0) - r(0, 1)) / t;
    q(1) = (r(0, 2) + r(2, 0)) / t;
    q(2) = (r(1, 2) + r(2, 1)) / t;
    q(3) = Scalar(0.25) * t;
  }
  if (q(0) < Scalar(0)) q = -q;
  return q / q.norm();
}

namespace detail {

template <typename Derived>
void make_hemisphere_continuous_impl(Eigen::MatrixBase<Derived>& qs,
                                     const Quaternion<typename Derived::Scalar>* reference) noexcept {
  using Scalar = typename Derived::Scalar;
  static_assert(Derived::RowsAtCompileTime == 4 || Derived::RowsAtCompileTime == Eigen::Dynamic,
                "make_hemisphere_continuous: expected 4 rows (w, x, y, z)");
  eigen_assert(qs.rows() == 4);
  if (qs.rows() != 4) return;
  for (Eigen::Index n = 0; n < qs.cols(); ++n) {
    Scalar d;
    if (n == 0) {
      if (reference == nullptr) continue;
      d = qs.col(0).dot(*reference);
    } else {
      d = qs.col(n).dot(qs.col(n - 1));
    }
    if (d < Scalar(0)) qs.col(n) = -qs.col(n);
  }
}

}  // namespace detail

/// Makes a 4×N sequence of quaternions (one per column) hemisphere-continuous in place: column n is
/// negated when its dot product with column n−1 (already processed) is negative, so consecutive
/// quaternions never jump between q and −q. The rotations are unchanged. Accepts matrices, blocks
/// (e.g. `samples.middleRows<4>(4)`) and Eigen::Ref.
template <typename Derived>
void make_hemisphere_continuous(Eigen::MatrixBase<Derived>& qs) noexcept {
  detail::make_hemisphere_continuous_impl(qs, nullptr);
}

/// Overload for temporaries such as `samples.middleRows<4>(4)`.
template <typename Derived>
void make_hemisphere_continuous(Eigen::MatrixBase<Derived>&& qs) noexcept {
  detail::make_hemisphere_continuous_impl(qs, nullptr);
}

/// As above, but the first column is first put in the hemisphere of `reference` (q·reference ≥ 0), so
/// several sequences (e.g. all demonstrations of a task) end up mutually consistent.
template <typename Derived, typename DerivedRef>
void make_hemisphere_continuous(Eigen::MatrixBase<Derived>& qs,
                                const Eigen::MatrixBase<DerivedRef>& reference) noexcept {
  const auto ref = detail::to_quaternion(reference);
  detail::make_hemisphere_continuous_impl(qs, &ref);
}

/// Overload for temporaries.
template <typename Derived, typename DerivedRef>
void make_hemisphere_continuous(Eigen::MatrixBase<Derived>&& qs,
                                const Eigen::MatrixBase<DerivedRef>& reference) noexcept {
  const auto ref = detail::to_quaternion(reference);
  detail::make_hemisphere_continuous_impl(qs, &ref);
}

}  // namespace rlfd
