#pragma once
/// \file
/// Internals of learn/dtw.hpp: a branch-free arcsine for the quaternion angle in the DTW local cost,
/// and the strip loops of the local costs. The loops take restrict-qualified pointer parameters
/// (GCC 12 does not vectorise the same loop over restrict-qualified local pointers).

#include "rlfd/core/detail/numeric.hpp"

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

/// P(q) = asin(√q / 2) / (√q / 2) on the squared chord q ∈ [0, 2], so that θ = 4·asin(√q / 2) = 2·√q·P(q):
/// the polynomial of the double kernel. Degree 17, a near-minimax Chebyshev fit of P itself
/// in q (mpmath chebyfit, 50 digits; fit error 1.4e-16), one coefficient fewer than the degree-18
/// arcsine polynomial of dtw_asin_small. Evaluated by Estrin's scheme (depth 5). Worst relative error of 2·√q·P(q) against
/// 4·asin(√q / 2) over q ∈ (0, 2], dense check against long double: 7e-16 (tested).
inline double dtw_angle_poly17(double q) noexcept {
  const double q2 = q * q;
  const double q4 = q2 * q2;
  const double q8 = q4 * q4;
  const double q16 = q8 * q8;
  const double a0 = 0.9999999999999999264 + 0.041666666666690496363 * q;
  const double a1 = 0.004687499998721848727 + 0.00069754466994301443085 * q;
  const double a2 = 0.00011867916876357144126 + 0.000021849849329665281196 * q;
  const double a3 = 4.2274412949990676248e-6 + 8.804442467699239721e-7 * q;
  const double a4 = 1.1359601624050652551e-7 + 1.4022223722216146027e-7 * q;
  const double a5 = -1.1833411411621524814e-7 + 1.1801876731441421658e-7 * q;
  const double a6 = -7.9640031908680930378e-8 + 4.07297606574819886e-8 * q;
  const double a7 = -1.480516793811899115e-8 + 3.6928486309749432752e-9 * q;
  const double a8 = -5.6376087286010047714e-10 + 4.1052321165594074006e-11 * q;
  const double b0 = a0 + a1 * q2;
  const double b1 = a2 + a3 * q2;
  const double b2 = a4 + a5 * q2;
  const double b3 = a6 + a7 * q2;
  const double d0 = b0 + b1 * q4;
  const double d1 = b2 + b3 * q4;
  return (d0 + d1 * q8) + a8 * q16;
}

/// The float counterpart of dtw_angle_poly17: P(q) of degree 6 in q ∈ [0, 2] (mpmath chebyfit; fit error
/// 1.4e-7, about one float ulp), Horner (depth 6 is short enough in float). Worst relative error of
/// 2·√q·P(q) in float against 4·asin(√q / 2): 3e-7 (tested).
inline float dtw_angle_poly_float(float q) noexcept {
  float r = 0.000024391383f;
  r = r * q - 0.000052287582f;
  r = r * q + 0.00023486046f;
  r = r * q + 0.00060959050f;
  r = r * q + 0.0047181714f;
  r = r * q + 0.041662745f;
  r = r * q + 1.0000000804f;
  return r;
}

/// Strip length of the two-pass pose kernel: its scratch array lives on the stack (2 KiB for double).
constexpr Eigen::Index kDtwPoseChunk = 256;

/// Pass 1 of the pose cost: chord2[t] = ‖q_a − s q_b‖², s = sign(q_a·q_b), computed as
/// min(‖q_a − q_b‖², ‖q_a + q_b‖²). Why this is the same chord: ‖q_a ∓ q_b‖² = 2 ∓ 2 q_a·q_b for unit
/// quaternions, so the smaller of the two is the one with s = sign(q_a·q_b) (either when the dot is 0).
/// Both are sums of squares of differences/sums of the inputs, so the small one keeps full relative
/// accuracy (no 2 − 2|dot| cancellation). No dot product and no select: 8 adds, 8 multiply-adds and a
/// min per cell, with short dependency chains. Layout as in dtw_pose_strip.
template <typename Scalar>
void dtw_pose_chords(const Scalar* RLFD_DTW_RESTRICT a, Eigen::Index na, const Scalar* RLFD_DTW_RESTRICT b,
                     Eigen::Index nb, Scalar* RLFD_DTW_RESTRICT chord2, Eigen::Index count) noexcept {
  for (Eigen::Index t = 0; t < count; ++t) {
    const Scalar aw = a[3 * na + t], ax = a[4 * na + t], ay = a[5 * na + t], az = a[6 * na + t];
    const Scalar bw = b[3 * nb + t], bx = b[4 * nb + t], by = b[5 * nb + t], bz = b[6 * nb + t];
    const Scalar mw = aw - bw, mx = ax - bx, my = ay - by, mz = az - bz;
    const Scalar pw = aw + bw, px = ax + bx, py = ay + by, pz = az + bz;
    const Scalar minus = mw * mw + mx * mx + my * my + mz * mz;
    const Scalar plus = pw * pw + px * px + py * py + pz * pz;
    chord2[t] = plus < minus ? plus : minus;
  }
}

/// Pass 2 of the pose cost, Eq. (1): out[t] = alpha·‖p_a − p_b‖ + beta·θ with θ = 2·√q·P(q) from the
/// squared chord q of pass 1. `beta2` holds 2·beta (exact), so beta·θ = beta2·(√q·P(q)).
/// double: P = dtw_angle_poly17; float: dtw_angle_poly_float. The two square roots per cell are in this
/// loop, the polynomial keeps the multiply-add units busy meanwhile.
template <typename Scalar>
void dtw_pose_position_angle(const Scalar* RLFD_DTW_RESTRICT a, Eigen::Index na, const Scalar* RLFD_DTW_RESTRICT b,
                             Eigen::Index nb, const Scalar* RLFD_DTW_RESTRICT chord2, Scalar* RLFD_DTW_RESTRICT out,
                             Eigen::Index count) noexcept {
  using std::sqrt;
  const Scalar* RLFD_DTW_RESTRICT alpha = a + 7 * na;
  const Scalar* RLFD_DTW_RESTRICT beta2 = a + 9 * na;
  for (Eigen::Index t = 0; t < count; ++t) {
    const Scalar dx = a[t] - b[t];
    const Scalar dy = a[na + t] - b[nb + t];
    const Scalar dz = a[2 * na + t] - b[2 * nb + t];
    const Scalar q = chord2[t];
    Scalar poly;
    if constexpr (std::is_same<Scalar, double>::value) {
      poly = dtw_angle_poly17(q);
    } else {
      poly = dtw_angle_poly_float(q);
    }
    out[t] = alpha[t] * sqrt(dx * dx + dy * dy + dz * dz) + beta2[t] * (sqrt(q) * poly);
  }
}

/// Pose local cost, Eq. (1), along a strip. `a` points at reference sample i_begin of a 10-row
/// structure of arrays with row stride na (x, y, z, qw, qx, qy, qz unit, alpha, beta, 2·beta); `b` at the
/// matching query sample of a 7-row reversed structure of arrays with row stride nb.
/// θ = 4·asin(‖q_a − s q_b‖ / 2), s = sign(q_a·q_b), is the rotation angle of Eq. (1).
/// For float and double the strip runs in chunks of kDtwPoseChunk cells and two passes (the chords;
/// then positions, square roots and the arcsine polynomial), each a loop GCC and Clang vectorise.
/// Worst relative error of a cell against the exact cost: ≈ 1e-15 (double), ≈ 4e-7 (float).
template <typename Scalar>
void dtw_pose_strip(const Scalar* RLFD_DTW_RESTRICT a, Eigen::Index na, const Scalar* RLFD_DTW_RESTRICT b,
                    Eigen::Index nb, Scalar* RLFD_DTW_RESTRICT out, Eigen::Index count) noexcept {
  using std::sqrt;
  if constexpr (std::is_floating_point<Scalar>::value &&
                (std::is_same<Scalar, double>::value || std::is_same<Scalar, float>::value)) {
    Scalar chord2[kDtwPoseChunk];
    for (Eigen::Index t0 = 0; t0 < count; t0 += kDtwPoseChunk) {
      const Eigen::Index len = count - t0 < kDtwPoseChunk ? count - t0 : kDtwPoseChunk;
      dtw_pose_chords(a + t0, na, b + t0, nb, chord2, len);
      dtw_pose_position_angle(a + t0, na, b + t0, nb, chord2, out + t0, len);
    }
  } else {
    // Generic (e.g. autodiff, long double) scalars: one fused loop, no scratch array of Scalar, the
    // degree-18 arcsine of dtw_asin_small.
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
