#pragma once
/// \file
/// Internals of robot/dh_chain.hpp: the per-joint constants and the recursions shared by the
/// compile-time chain and the run-time (dynamic) chain. Not public API.

#include <Eigen/Core>

#include <cmath>

namespace rlfd {
namespace detail {

/// One DH row, converted to the chain's scalar once at construction: cos/sin of alpha precomputed.
template <typename Scalar>
struct DhJoint {
  Scalar a;
  Scalar d;
  Scalar cos_alpha;
  Scalar sin_alpha;
  Scalar offset;
};

/// One DH step, A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha), given s = sin(theta), c = cos(theta)
/// (theta = q + offset), applied to the parent frame (R_prev, p_prev) as column operations on the
/// 3x3 rotation: no 4x4 product, no temporaries.
template <typename Scalar>
inline void dh_step(const DhJoint<Scalar>& j, const Scalar& s, const Scalar& c,
                    const Eigen::Matrix<Scalar, 3, 3>& R_prev, const Eigen::Matrix<Scalar, 3, 1>& p_prev,
                    Eigen::Matrix<Scalar, 3, 3>& R, Eigen::Matrix<Scalar, 3, 1>& p) noexcept {
  for (int r = 0; r < 3; ++r) {
    const Scalar x = R_prev(r, 0);
    const Scalar y = R_prev(r, 1);
    const Scalar z = R_prev(r, 2);
    const Scalar xn = c * x + s * y;  // Rz(theta): new x
    const Scalar yt = c * y - s * x;  // Rz(theta): new y before Rx(alpha)
    R(r, 0) = xn;
    R(r, 1) = j.cos_alpha * yt + j.sin_alpha * z;
    R(r, 2) = j.cos_alpha * z - j.sin_alpha * yt;
    p(r) = p_prev(r) + j.a * xn + j.d * z;
  }
}

/// Linear Jacobian column of a revolute joint about axis z through origin o, at point x: z × (x − o).
template <typename Scalar, typename Out>
inline void revolute_column(const Eigen::Matrix<Scalar, 3, 1>& z, const Eigen::Matrix<Scalar, 3, 1>& o,
                            const Eigen::Matrix<Scalar, 3, 1>& x, Out&& col) noexcept {
  const Scalar dx = x(0) - o(0);
  const Scalar dy = x(1) - o(1);
  const Scalar dz = x(2) - o(2);
  col(0) = z(1) * dz - z(2) * dy;
  col(1) = z(2) * dx - z(0) * dz;
  col(2) = z(0) * dy - z(1) * dx;
}

/// a × b for fixed 3-vectors (kept here so that the robot headers need only Eigen/Core).
template <typename Scalar>
inline Eigen::Matrix<Scalar, 3, 1> cross3(const Eigen::Matrix<Scalar, 3, 1>& a,
                                          const Eigen::Matrix<Scalar, 3, 1>& b) noexcept {
  return Eigen::Matrix<Scalar, 3, 1>(a(1) * b(2) - a(2) * b(1), a(2) * b(0) - a(0) * b(2), a(0) * b(1) - a(1) * b(0));
}

}  // namespace detail
}  // namespace rlfd
