#pragma once
/// \file
/// Internals of learn/dtw.hpp: a branch-free arcsine for the quaternion angle in the DTW local cost,
/// and the strip loops of the local costs. The loops take restrict-qualified pointer parameters
/// (GCC 12 does not vectorise the same loop over restrict-qualified local pointers).

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <type_traits>

#if defined(__GNUC__) || defined(__clang__)
#define RLFD_DTW_RESTRICT __restrict__
#else
#define RLFD_DTW_RESTRICT
#endif

namespace rlfd {
namespace detail {

/// isfinite for float/double and for autodiff-like scalars (compared against the value limits; NaN fails).
template <typename Scalar>
inline bool dtw_is_finite(const Scalar& x) noexcept {
  if constexpr (std::is_arithmetic<Scalar>::value) {
    return std::isfinite(x);
  } else {
    return x <= std::numeric_limits<Scalar>::max() && x >= std::numeric_limits<Scalar>::lowest();
  }
}

/// asin(x) for 0 <= x <= 0.7072, as x * p(x^2) with p a degree-18 polynomial (Chebyshev fit of
/// asin(sqrt(z))/sqrt(z) on z in [0, 0.5002], fitted for this library with mpmath at 40 digits).
/// Worst relative error in double with the even/odd evaluation below: 3.1e-16 (dense check against mpmath).
/// Branch-free and division-free so the DTW cost loop vectorises. `z` must equal x*x (passed in
/// because callers have it exactly).
/// For float a degree-8 fit (error 3e-9, below float's epsilon) is used instead.
template <typename Scalar>
inline Scalar dtw_asin_small(Scalar x, Scalar z) noexcept {
  if constexpr (std::is_same<Scalar, float>::value) {
    float q = 0.12406470636078001f;
    q = q * z - 0.13619706308046992f;
    q = q * z + 0.10761063445760564f;
    q = q * z - 0.00710229167624546f;
    q = q * z + 0.03583166480858418f;
    q = q * z + 0.04408961748811548f;
    q = q * z + 0.07502768454501518f;
    q = q * z + 0.1666661400467301f;
    q = q * z + 1.000000001630493f;
    return x * q;
  }
  // p(z) = E(z²) + z·O(z²): two independent Horner chains (half the dependency depth of one).
  const Scalar w = z * z;
  Scalar e = Scalar(0.89183951706264319);
  e = e * w + Scalar(5.7800858272069497);
  e = e * w + Scalar(4.6640272633227848);
  e = e * w + Scalar(1.0138034222522634);
  e = e * w + Scalar(0.079168459763407792);
  e = e * w + Scalar(0.013202906833121586);
  e = e * w + Scalar(0.017364374557432543);
  e = e * w + Scalar(0.030381963565484827);
  e = e * w + Scalar(0.075000000004057196);
  e = e * w + Scalar(1);
  Scalar o = Scalar(-3.2900368993903819);
  o = o * w + Scalar(-6.2560905273032983);
  o = o * w + Scalar(-2.503779241424219);
  o = o * w + Scalar(-0.29869977683041082);
  o = o * w + Scalar(-0.0026862034129028472);
  o = o * w + Scalar(0.013802207247292439);
  o = o * w + Scalar(0.02237157990068922);
  o = o * w + Scalar(0.04464285675907486);
  o = o * w + Scalar(0.1666666666666497);
  return x * (e + z * o);
}

/// Pose local cost, Eq. (1), along a strip. `a` points at reference sample i_begin of a 9-row
/// structure of arrays with row stride na (x, y, z, qw, qx, qy, qz unit, alpha, beta); `b` at the
/// matching query sample of a 7-row reversed structure of arrays with row stride nb.
/// θ = 4·asin(‖q_a − s q_b‖ / 2), s = sign(q_a·q_b), is the rotation angle of Eq. (1).
template <typename Scalar>
void dtw_pose_strip(const Scalar* RLFD_DTW_RESTRICT a, Eigen::Index na, const Scalar* RLFD_DTW_RESTRICT b,
                    Eigen::Index nb, Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  using std::sqrt;
  for (Eigen::Index t = 0; t < count; ++t) {
    const Scalar dx = a[t] - b[t];
    const Scalar dy = a[na + t] - b[nb + t];
    const Scalar dz = a[2 * na + t] - b[2 * nb + t];
    const Scalar dp = sqrt(dx * dx + dy * dy + dz * dz);
    const Scalar aw = a[3 * na + t], ax = a[4 * na + t], ay = a[5 * na + t], az = a[6 * na + t];
    const Scalar bw = b[3 * nb + t], bx = b[4 * nb + t], by = b[5 * nb + t], bz = b[6 * nb + t];
    const Scalar dot = aw * bw + ax * bx + ay * by + az * bz;
    const Scalar s = dot < Scalar(0) ? Scalar(-1) : Scalar(1);
    const Scalar ew = aw - s * bw, ex = ax - s * bx, ey = ay - s * by, ez = az - s * bz;
    const Scalar q2 = ew * ew + ex * ex + ey * ey + ez * ez;  // ‖q_a − s q_b‖² = 4 sin²(θ/4)
    const Scalar theta = Scalar(4) * dtw_asin_small<Scalar>(Scalar(0.5) * sqrt(q2), Scalar(0.25) * q2);
    out[t] = a[7 * na + t] * dp + a[8 * na + t] * theta;
  }
}

template <typename Scalar>
void dtw_fill_zero(Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  for (Eigen::Index t = 0; t < count; ++t) out[t] = Scalar(0);
}

/// out[t] += w (a[t] − b[t])².
template <typename Scalar>
void dtw_add_weighted_square(const Scalar* RLFD_DTW_RESTRICT a, const Scalar* RLFD_DTW_RESTRICT b, Scalar w,
                             Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  for (Eigen::Index t = 0; t < count; ++t) {
    const Scalar diff = a[t] - b[t];
    out[t] += w * (diff * diff);
  }
}

template <typename Scalar>
void dtw_sqrt_in_place(Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  using std::sqrt;
  for (Eigen::Index t = 0; t < count; ++t) out[t] = sqrt(out[t]);
}

}  // namespace detail
}  // namespace rlfd
