#pragma once
/// \file
/// The link ESF of several capsule–obstacle pairs at once, in SIMD lanes (Eqs. (8)–(11)): the same
/// exact minimum as link_esf(CapsuleAxis, ...) to rounding, computed branch-free in GCC/Clang vector
/// lanes so that random geometry costs no mispredicted branch. See docs/theory.md, section 5
/// ("Batched evaluation in SIMD lanes").
///
/// The fast path (link_esf_batch_lanes; the scalar kernel, safety/esf.hpp and
/// detail/esf_kernels.hpp, stays the reference and handles every other lane):
/// - p = h^2 + alpha m0 > 0 (nearly every pair; p <= 0 is a receding obstacle faster than
///   h^2/alpha): g(t) = t^3 + p t + q is strictly increasing, so f has exactly one local minimum
///   on [ta, tb] — ta if g(ta) >= 0, tb if g(tb) <= 0, else the single real root of g. One
///   candidate, one rho, one 1/rho (not the scalar kernel's up to four candidates);
/// - the root: three Newton steps from the right (x0 = |q|/p) on the scaled cubic, in homogeneous
///   form so that they cost ONE division, then a division-free certificate |G(x)| <= 32 eps |q|,
///   which bounds |x - root| by 40 eps |x| (G' >= x^2 + p);
/// - 1/rho^2 at the minimiser and at the segment point nearest to the centre from one division,
///   rho and rho_near by two square roots: 2 divisions and 2 square roots per pair in all;
/// - `special` lanes — invalid input, a degenerate segment, a centre on or near the axis segment
///   (4x the scalar coincidence threshold, so that the classification never hinges on rounding),
///   p <= 0, an uncertified root (kappa = q^2/p^3 >~ 0.3: a centre close to the axis line
///   approached fast along it), an out-of-range product — are recomputed by the scalar kernel
///   (measured: 1.2 % of the benchmark's random pairs, 0.15–0.75 % of the whole-arm scenes' pairs).
/// The results differ from the scalar kernel's by rounding only (tested against it to tolerances
/// derived from the scalar type, and against dense sampling of the segment).

#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <type_traits>
#include <utility>

#if defined(__SSE2__) || defined(__AVX__)
#include <immintrin.h>
#endif

namespace rlfd {
namespace detail {

/// The root certificate |G(x)| <= kEsfBatchCertificate eps Q (see link_esf_batch_lanes).
constexpr int kEsfBatchCertificate = 32;

/// SIMD lanes of the batched kernel: GCC/Clang vector extensions (one 256-bit vector: 4 doubles or
/// 8 floats; the compiler splits it into 128-bit halves without AVX). Only float and double have a
/// batched kernel; any other scalar (e.g. an autodiff type) runs the scalar kernel pair by pair.
template <typename Scalar>
struct EsfSimd {
  static constexpr bool kEnabled = false;
  static constexpr int kLanes = 1;
};

#if defined(__GNUC__) || defined(__clang__)
#if defined(__AVX__)
#define RLFD_ESF_SIMD_BYTES 32
#else
#define RLFD_ESF_SIMD_BYTES 16
#endif
template <>
struct EsfSimd<double> {
  static constexpr bool kEnabled = true;
  static constexpr int kLanes = RLFD_ESF_SIMD_BYTES / 8;
  typedef double V __attribute__((vector_size(RLFD_ESF_SIMD_BYTES)));
  typedef long long M __attribute__((vector_size(RLFD_ESF_SIMD_BYTES)));
};
template <>
struct EsfSimd<float> {
  static constexpr bool kEnabled = true;
  static constexpr int kLanes = RLFD_ESF_SIMD_BYTES / 4;
  typedef float V __attribute__((vector_size(RLFD_ESF_SIMD_BYTES)));
  typedef int M __attribute__((vector_size(RLFD_ESF_SIMD_BYTES)));
};

/// Lane-wise square root (vsqrtpd / vsqrtps; correctly rounded like std::sqrt).
RLFD_ESF_INLINE EsfSimd<double>::V esf_simd_sqrt(EsfSimd<double>::V x) noexcept {
#if defined(__AVX__)
  return _mm256_sqrt_pd(x);
#elif defined(__SSE2__)
  return _mm_sqrt_pd(x);
#else
  EsfSimd<double>::V r;
  for (int i = 0; i < EsfSimd<double>::kLanes; ++i) r[i] = std::sqrt(x[i]);
  return r;
#endif
}
RLFD_ESF_INLINE EsfSimd<float>::V esf_simd_sqrt(EsfSimd<float>::V x) noexcept {
#if defined(__AVX__)
  return _mm256_sqrt_ps(x);
#elif defined(__SSE__)
  return _mm_sqrt_ps(x);
#else
  EsfSimd<float>::V r;
  for (int i = 0; i < EsfSimd<float>::kLanes; ++i) r[i] = std::sqrt(x[i]);
  return r;
#endif
}

/// Lane-wise b < a ? b : a (esf_min) and a < b ? b : a (esf_max): vminpd/vmaxpd return their
/// second operand unless the first compares less/greater, which is exactly these selects.
RLFD_ESF_INLINE EsfSimd<double>::V esf_simd_min(EsfSimd<double>::V a, EsfSimd<double>::V b) noexcept {
#if defined(__AVX__)
  return _mm256_min_pd(b, a);
#elif defined(__SSE2__)
  return _mm_min_pd(b, a);
#else
  return (EsfSimd<double>::V)((((EsfSimd<double>::M)(b < a)) & (EsfSimd<double>::M)b) |
                              (~((EsfSimd<double>::M)(b < a)) & (EsfSimd<double>::M)a));
#endif
}
RLFD_ESF_INLINE EsfSimd<double>::V esf_simd_max(EsfSimd<double>::V a, EsfSimd<double>::V b) noexcept {
#if defined(__AVX__)
  return _mm256_max_pd(b, a);
#elif defined(__SSE2__)
  return _mm_max_pd(b, a);
#else
  return (EsfSimd<double>::V)((((EsfSimd<double>::M)(a < b)) & (EsfSimd<double>::M)b) |
                              (~((EsfSimd<double>::M)(a < b)) & (EsfSimd<double>::M)a));
#endif
}
RLFD_ESF_INLINE EsfSimd<float>::V esf_simd_min(EsfSimd<float>::V a, EsfSimd<float>::V b) noexcept {
#if defined(__AVX__)
  return _mm256_min_ps(b, a);
#elif defined(__SSE__)
  return _mm_min_ps(b, a);
#else
  return (EsfSimd<float>::V)((((EsfSimd<float>::M)(b < a)) & (EsfSimd<float>::M)b) |
                             (~((EsfSimd<float>::M)(b < a)) & (EsfSimd<float>::M)a));
#endif
}
RLFD_ESF_INLINE EsfSimd<float>::V esf_simd_max(EsfSimd<float>::V a, EsfSimd<float>::V b) noexcept {
#if defined(__AVX__)
  return _mm256_max_ps(b, a);
#elif defined(__SSE__)
  return _mm_max_ps(b, a);
#else
  return (EsfSimd<float>::V)((((EsfSimd<float>::M)(a < b)) & (EsfSimd<float>::M)b) |
                             (~((EsfSimd<float>::M)(a < b)) & (EsfSimd<float>::M)a));
#endif
}

/// Bit l set when lane l of the mask is set (its sign bit).
RLFD_ESF_INLINE int esf_simd_movemask(EsfSimd<double>::M m) noexcept {
#if defined(__AVX__)
  return _mm256_movemask_pd((__m256d)m);
#elif defined(__SSE2__)
  return _mm_movemask_pd((__m128d)m);
#else
  int r = 0;
  for (int i = 0; i < EsfSimd<double>::kLanes; ++i) r |= (m[i] != 0 ? 1 : 0) << i;
  return r;
#endif
}
RLFD_ESF_INLINE int esf_simd_movemask(EsfSimd<float>::M m) noexcept {
#if defined(__AVX__)
  return _mm256_movemask_ps((__m256)m);
#elif defined(__SSE__)
  return _mm_movemask_ps((__m128)m);
#else
  int r = 0;
  for (int i = 0; i < EsfSimd<float>::kLanes; ++i) r |= (m[i] != 0 ? 1 : 0) << i;
  return r;
#endif
}

#endif  // GCC / Clang vector extensions

/// The exponent field of Scalar (as the lane mask's integer type) and twice the exponent bias:
/// for x > 0 normal, bits(kTwiceBias - (bits(x) & kExponent)) is 2^-e with 2^e <= x < 2^(e+1).
template <typename Scalar>
struct EsfExponentBits;
template <>
struct EsfExponentBits<double> {
  static constexpr long long kExponent = 0x7FF0000000000000LL;
  static constexpr long long kTwiceBias = 0x7FE0000000000000LL;
};
template <>
struct EsfExponentBits<float> {
  static constexpr int kExponent = 0x7F800000;
  static constexpr int kTwiceBias = 0x7F000000;
};

/// Lane-wise helpers of the batched kernel on the native vector (masks: all-ones / all-zero lanes).
// (EsfLanes2 below runs two vectors side by side; link_esf_batch uses it only for double in 2 lanes,
// without AVX, where it is faster per pair on Zen 1. With AVX, and for float, single batches measure
// faster.)
template <typename Scalar>
struct EsfLanes {
  using Simd = EsfSimd<Scalar>;
  using V = typename Simd::V;
  using M = typename Simd::M;
  static constexpr int N = Simd::kLanes;
  static RLFD_ESF_INLINE V splat(Scalar s) noexcept {
    V v;
    for (int i = 0; i < N; ++i) v[i] = s;
    return v;
  }
  static RLFD_ESF_INLINE M mask(bool b) noexcept {
    M m;
    for (int i = 0; i < N; ++i) m[i] = b ? -1 : 0;
    return m;
  }
  static RLFD_ESF_INLINE M lt(V a, V b) noexcept { return (M)(a < b); }
  static RLFD_ESF_INLINE M gt(V a, V b) noexcept { return (M)(a > b); }
  static RLFD_ESF_INLINE M ge(V a, V b) noexcept { return (M)(a >= b); }
  static RLFD_ESF_INLINE M le(V a, V b) noexcept { return (M)(a <= b); }
  static RLFD_ESF_INLINE M eq(V a, V b) noexcept { return (M)(a == b); }
  /// m ? a : b, lane by lane.
  static RLFD_ESF_INLINE V sel(M m, V a, V b) noexcept { return (V)(((M)a & m) | ((M)b & ~m)); }
  static RLFD_ESF_INLINE V vmax(V a, V b) noexcept { return esf_simd_max(a, b); }  // esf_max
  static RLFD_ESF_INLINE V vmin(V a, V b) noexcept { return esf_simd_min(a, b); }  // esf_min
  /// 2^-e for x > 0 normal with 2^e <= x < 2^(e+1) (exponent bits; no division).
  static RLFD_ESF_INLINE V exp_scale(V x) noexcept {
    return (V)(EsfExponentBits<Scalar>::kTwiceBias - ((M)x & EsfExponentBits<Scalar>::kExponent));
  }
  /// |x| (the sign bit cleared).
  static RLFD_ESF_INLINE V vabs(V x) noexcept { return (V)((M)x & ~(M)splat(Scalar(-0.0))); }
  /// x with the sign of y, for x >= 0 (the sign bit of y or-ed in).
  static RLFD_ESF_INLINE V copysign(V x, V y) noexcept { return (V)((M)x | ((M)y & (M)splat(Scalar(-0.0)))); }
  static RLFD_ESF_INLINE V cubic(V t, V p, V q) noexcept { return t * (t * t + p) + q; }  // esf_cubic
  static RLFD_ESF_INLINE V vsqrt(V x) noexcept { return esf_simd_sqrt(x); }
  /// x itself, hidden from the compiler (no instruction): a product it must not contract into an FMA.
  static RLFD_ESF_INLINE V opaque(V x) noexcept {
#if defined(__SSE2__)
    __asm__("" : "+x"(x));
#endif
    return x;
  }
  /// The vector {f(0), ..., f(N-1)} (built in registers, not through memory).
  template <typename F, std::size_t... I>
  static RLFD_ESF_INLINE V gather_impl(const F& f, std::index_sequence<I...>) noexcept {
    return V{f(static_cast<int>(I))...};
  }
  template <typename F>
  static RLFD_ESF_INLINE V gather(const F& f) noexcept {
    return gather_impl(f, std::make_index_sequence<static_cast<std::size_t>(N)>());
  }
  /// The mask {b(0), ..., b(N-1)} of bools (integer negation, no branch).
  template <typename F, std::size_t... I>
  static RLFD_ESF_INLINE M gather_mask_impl(const F& b, std::index_sequence<I...>) noexcept {
    using E = typename std::remove_reference<decltype(std::declval<M>()[0])>::type;
    return M{static_cast<E>(-static_cast<E>(b(static_cast<int>(I))))...};
  }
  template <typename F>
  static RLFD_ESF_INLINE M gather_mask(const F& b) noexcept {
    return gather_mask_impl(b, std::make_index_sequence<static_cast<std::size_t>(N)>());
  }
  template <typename T>
  static RLFD_ESF_INLINE auto get(T v, int l) noexcept {
    return v[l];
  }
  /// f(0), ..., f(N-1) unrolled with constant lane indices, so that v[l] is a register extract
  /// (a variable index goes through memory: a vector store, then a scalar load that cannot be
  /// forwarded from it, which stalls).
  template <typename F, int... I>
  static RLFD_ESF_INLINE void each_impl(const F& f, std::integer_sequence<int, I...>) noexcept {
    (f(I), ...);
  }
  template <typename F>
  static RLFD_ESF_INLINE void each(const F& f) noexcept {
    each_impl(f, std::make_integer_sequence<int, N>());
  }
  /// True when some lane of m is set (vmovmskpd/ps: in registers; a lane-by-lane loop would
  /// go through memory, a vector store then scalar loads that cannot be forwarded from it).
  static RLFD_ESF_INLINE bool any(M m) noexcept { return esf_simd_movemask(m) != 0; }
  /// Bit l set when lane l of m is set.
  static RLFD_ESF_INLINE int bits(M m) noexcept { return esf_simd_movemask(m); }
};

/// One prepared capsule (CapsuleAxis) per lane, as vectors.
template <typename Scalar>
struct EsfBatchCapsules {
  using V = typename EsfLanes<Scalar>::V;
  using M = typename EsfLanes<Scalar>::M;
  V ax, ay, az, ux, uy, uz, cx, cy, cz, vax, vay, vaz, length, radius;
  M valid;
};

/// One obstacle per lane, as vectors (centre, velocity, radius).
template <typename Scalar>
struct EsfBatchObstacles {
  using V = typename EsfLanes<Scalar>::V;
  V cx, cy, cz, vx, vy, vz, radius;
};

/// The link ESF of one pair per lane, in registers: the fields of LinkEsf (point, point_velocity,
/// gradient by component) and two masks. `penetration`: the lane's status is kPenetration (else
/// kOk), meaningful where !special. `special`: lanes the caller must recompute with link_esf_into
/// (invalid input, a degenerate segment, a centre on or near the axis segment, or anything the fast
/// path does not certify); their values are unspecified.
template <typename Scalar>
struct EsfBatchResult {
  using V = typename EsfLanes<Scalar>::V;
  using M = typename EsfLanes<Scalar>::M;
  V esf, s, px, py, pz, pvx, pvy, pvz, gx, gy, gz, distance;
  M penetration;
  M special;
};

/// The batched kernel on the lanes of L (EsfLanes: one native vector; EsfLanes2: two side by side),
/// Caps/Obs/Res with members of L's vector and mask types (see link_esf_batch_lanes).
template <typename L, typename Scalar, typename Caps, typename Obs, typename Res>
RLFD_ESF_INLINE void esf_batch_kernel(const Caps& caps, const Obs& obs, const Scalar& alpha, Res& out) noexcept {
  using V = typename L::V;
  using M = typename L::M;
  const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
  const V zero = L::splat(Scalar(0)), one = L::splat(Scalar(1)), three = L::splat(Scalar(3));
  const V va = L::splat(alpha);
  // The pair's geometry along the axis: r0 = a - d_O, w0 = v_O - v_a, t = s + sigma (t = 0 at the
  // foot of the perpendicular from d_O), h^2 = |r0 x u|^2 the squared distance centre–axis line,
  // (r.v)(t) = m0 + n1 t.
  const V rx = caps.ax - obs.cx, ry = caps.ay - obs.cy, rz = caps.az - obs.cz;
  const V sigma = rx * caps.ux + ry * caps.uy + rz * caps.uz;
  const V h2 = [&]() RLFD_ESF_LAMBDA_INLINE {
    const V kx = ry * caps.uz - rz * caps.uy, ky = rz * caps.ux - rx * caps.uz, kz = rx * caps.uy - ry * caps.ux;
    return kx * kx + ky * ky + kz * kz;
  }();
  const V wx = obs.vx - caps.vax, wy = obs.vy - caps.vay, wz = obs.vz - caps.vaz;
  const V n1 = (caps.ux * wx + caps.uy * wy + caps.uz * wz) - (rx * caps.cx + ry * caps.cy + rz * caps.cz);
  const V m0 = (rx * wx + ry * wy + rz * wz) - n1 * sigma;
  // Special lanes (the mask `ok` is their complement, built as soon as its inputs exist, so that
  // they need not stay live): bad input, a degenerate segment, a centre on or near the axis segment
  // (4x the scalar kernel's threshold 256 eps^2 (1 + |r0|^2 + L^2 + |d_O|^2), |r0|^2 = sigma^2 + h^2,
  // so that every lane the scalar kernel calls kCoincident is special whatever the rounding; the
  // test is on rho_near^2 below), p <= 0, an interior root that is not certified, a product
  // rho^2 rho_near^2 out of range.
  // A centre that is not finite (or so huge that its square overflows) makes tiny2 inf or NaN, so
  // that the test rho_near^2 > tiny2 fails: special too.
  const V tiny2 = [&]() RLFD_ESF_LAMBDA_INLINE {
    const V o2 = obs.cx * obs.cx + (obs.cy * obs.cy + (obs.cz * obs.cz + one));  // 1 + |d_O|^2
    return L::splat(Scalar(1024) * eps * eps) * (o2 + (caps.length * caps.length + (sigma * sigma + h2)));
  }();
  // The other inputs in one test: chk - chk is 0 when the obstacle's velocity and radius and alpha
  // are finite (NaN otherwise), and min(radius, alpha) >= 0.
  M ok = [&]() RLFD_ESF_LAMBDA_INLINE {
    const V chk = ((obs.vx + obs.vy) + (obs.vz + obs.radius)) + va;
    return caps.valid & L::ge((chk - chk) + L::vmin(obs.radius, va), zero) & L::gt(caps.length, zero);
  }();
  // The cubic g(t) = t^3 + p t - qn (qn = -q = alpha n1 h^2). Fast path p > 0: g' = 3t^2 + p > 0,
  // g increases, and f has exactly one local minimum on [ta, tb]: ta if g(ta) >= 0, tb if
  // g(tb) <= 0, else the only real root of g. Lanes with p <= 0 (a fast receding obstacle) are special.
  const V p = h2 + va * m0;
  const V qn = va * n1 * h2;
  const V Q = L::vabs(qn);
  // The root t = sign(qn) r, r >= 0 the root of G(x) = x^3 + p x - Q (for qn < 0 the mirrored
  // cubic -g(-x)). With x = (Q/p) y it is the root y in (0, 1] of F(y) = kappa y^3 + y - 1,
  // kappa = Q^2/p^3: F is increasing and convex on y >= 0 and F(1) = kappa >= 0, so Newton's
  // method from y0 = 1 decreases monotonically onto it. Three Newton steps in homogeneous form
  // y = N/D, y' = (2 c1 N^3 + c2 D^3) / (D (3 c1 N^2 + c2 D^2)), c1 : c2 = Q^2 : p^3 scaled by the
  // power of two 2^-e, 2^e <= p^3 < 2^(e+1) (exact; c2 in [1, 2), so that N, D stay within
  // [1, 2^40] for kappa <= 1 in any units; a larger kappa is never certified, and an overflow there
  // only makes x NaN), and ONE division: x3 = Q N3 / (p D3).
  V x;
  {
    const V q2 = Q * Q, p3 = (p * p) * p;
    const V scale = L::exp_scale(p3);  // 2^-e
    const V c2 = p3 * scale;
    const V c1_2 = q2 * (scale + scale), c1_3 = q2 * (three * scale);  // 2 c1, 3 c1
    const auto step = [&](V& n, V& d) RLFD_ESF_LAMBDA_INLINE {
      // (the N^2 products added, not contracted into FMAs: c2 D^3 is two products deep, and an
      // add after it is ready 2 cycles before an FMA would be)
      const V n2 = n * n, d2 = d * d;
      const V c2d3 = d2 * (c2 * d);
      const V n_next = L::opaque(n2 * (c1_2 * n)) + c2d3;
      d = L::opaque(n2 * (c1_3 * d)) + c2d3;
      n = n_next;
    };
    V n = c1_2 + c2, d = c1_3 + c2;  // y1, Newton's step from y0 = 1
    step(n, d);
    // The third step with Q and p folded into its coefficients (off the chain): x3 = Q N3 / (p D3).
    const V n2 = n * n, d2 = d * d;
    x = (L::opaque(n2 * ((Q * c1_2) * n)) + d2 * ((Q * c2) * d)) /
        (L::opaque(n2 * ((p * c1_3) * d)) + d2 * ((p * c2) * d));
  }
  // Root certificate, no division: for x >= 0, G(x) = (x - r)(x^2 + x r + r^2 + p), so
  // |x - r| <= |G(x)| / (x^2 + p); G is computed to within ~8 eps Q (|x^3|, |p x| <= ~Q near the
  // root), so |G| <= kEsfBatchCertificate eps Q certifies |x - r| <= (kEsfBatchCertificate + 8) eps
  // Q / (x^2 + p) <= (kEsfBatchCertificate + 8) eps x: the root to a few dozen ulps of t.
  const M certified = L::le(L::vabs(x * (x * x + p) - Q), L::splat(Scalar(kEsfBatchCertificate) * eps) * Q);
  const V ta = sigma, tb = sigma + caps.length;
  const M at_a = L::ge(ta * (ta * ta + p) - qn, zero), at_b = L::le(tb * (tb * tb + p) - qn, zero);
  // t_best = ta if at_a, else tb if at_b, else the root sign(qn) x clamped to [ta, tb]: one clamp to
  // [lo, hi], lo = hi = the end point when at_a or at_b decides (the end point also for a NaN root),
  // so that the root's chain ends in a max and a min.
  const V lo = L::sel(at_b, tb, ta), hi = L::sel(at_a, ta, tb);
  const V t_best = L::vmin(hi, L::vmax(lo, L::copysign(x, qn)));
  const V t_near = L::vmin(L::vmax(ta, zero), tb);  // the segment point nearest to the centre
  const V rho_near2 = t_near * t_near + h2;
  ok = ok & L::gt(rho_near2, tiny2) & L::gt(p, zero) & (at_a | at_b | certified);
  // f at the minimiser and the geometric distance: two square roots, and one division for both
  // 1/rho^2 (1/(rho^2 rho_near^2) times the other factor; one rounding more, < 2 ulp).
  const V rho2 = t_best * t_best + h2;
  const V prod = rho2 * rho_near2;
  const V inv_prod = one / prod;
  ok = ok & L::lt(prod, L::splat(Eigen::NumTraits<Scalar>::highest()));
  const V rho = L::vsqrt(rho2), rho_near = L::vsqrt(rho_near2);
  const V radii = caps.radius + obs.radius;
  const V inv_rho2 = rho_near2 * inv_prod, inv_rho2_near = rho2 * inv_prod;  // 1/rho^2, 1/rho_near^2
  const V inv_rho = rho * inv_rho2;
  const V vmv = va * (m0 + n1 * t_best);  // alpha (r.v) at the minimiser
  const V f_best = (rho - radii) - vmv * inv_rho;
  const V distance = rho_near - radii;
  // A penetrating obstacle whose field minimum lies elsewhere: report the penetration itself (the
  // nearest point and esf = distance), as link_esf_into does (selects: a branch on "any lane"
  // mispredicts on random batches and was measured slower).
  const M pen = L::lt(distance, zero);
  const M below = pen & L::lt(distance, f_best);
  const M at_near = below;  // (where t_best == t_near, both candidates give the same bits)
  // The point S, its velocity, and dESF/dx at S: e - k (v - (e.v) e) = r coef - k v with e = r/|r|,
  // k = alpha/|r|, coef = (1 + alpha (r.v)/|r|^2)/|r|, r = S - d_O, v = v_O - v_S, and
  // r.v = m0 + n1 t (linear along the axis); coef for both candidates (the minimiser, the nearest
  // point) before the select, which keeps it off the chain of at_near.
  const V inv_rho_near = rho_near * inv_rho2_near;
  const V coef = L::sel(at_near, inv_rho_near * (one + (va * (m0 + n1 * t_near)) * inv_rho2_near),
                        inv_rho * (one + vmv * inv_rho2));
  const V k = va * L::sel(at_near, inv_rho_near, inv_rho);
  const V s = L::vmin(L::vmax(L::sel(at_near, t_near, t_best) - sigma, zero), caps.length);
  out.s = s;
  out.px = caps.ax + s * caps.ux, out.py = caps.ay + s * caps.uy, out.pz = caps.az + s * caps.uz;
  out.pvx = caps.vax + s * caps.cx, out.pvy = caps.vay + s * caps.cy, out.pvz = caps.vaz + s * caps.cz;
  // r = S - d_O, v = v_O - v_S from the point and its velocity (r0, w0 need not stay live).
  out.gx = (out.px - obs.cx) * coef - k * (obs.vx - out.pvx);
  out.gy = (out.py - obs.cy) * coef - k * (obs.vy - out.pvy);
  out.gz = (out.pz - obs.cz) * coef - k * (obs.vz - out.pvz);
  out.esf = L::sel(below, distance, f_best);
  out.distance = distance;
  out.penetration = pen;
  out.special = ~ok;
}

/// Link ESF, Eqs. (8)–(11), of the N pairs (capsule lane l, obstacle lane l), all in registers; no
/// memory written. Every lane that is not `special` is a correct link ESF result, the same
/// quantities as link_esf_into() to rounding; `penetration` == (distance < 0) there.
template <typename Scalar>
RLFD_ESF_INLINE void link_esf_batch_lanes(const EsfBatchCapsules<Scalar>& caps, const EsfBatchObstacles<Scalar>& obs,
                                          const Scalar& alpha, EsfBatchResult<Scalar>& out) noexcept {
  esf_batch_kernel<EsfLanes<Scalar>>(caps, obs, alpha, out);
}

/// Two native vectors side by side (EsfLanes2): the same operations on both halves, interleaved
/// instruction by instruction, so that two independent dependency chains are in flight (the
/// kernel's chain — root, division, square root, gradient — is long for one vector alone).
template <typename Scalar>
struct EsfPackV {
  typename EsfSimd<Scalar>::V a, b;
};
template <typename Scalar>
struct EsfPackM {
  typename EsfSimd<Scalar>::M a, b;
};
template <typename Scalar>
RLFD_ESF_INLINE EsfPackV<Scalar> operator+(EsfPackV<Scalar> x, EsfPackV<Scalar> y) noexcept {
  return {x.a + y.a, x.b + y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackV<Scalar> operator-(EsfPackV<Scalar> x, EsfPackV<Scalar> y) noexcept {
  return {x.a - y.a, x.b - y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackV<Scalar> operator*(EsfPackV<Scalar> x, EsfPackV<Scalar> y) noexcept {
  return {x.a * y.a, x.b * y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackV<Scalar> operator/(EsfPackV<Scalar> x, EsfPackV<Scalar> y) noexcept {
  return {x.a / y.a, x.b / y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackV<Scalar> operator-(EsfPackV<Scalar> x) noexcept {
  return {-x.a, -x.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackM<Scalar> operator&(EsfPackM<Scalar> x, EsfPackM<Scalar> y) noexcept {
  return {x.a & y.a, x.b & y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackM<Scalar> operator|(EsfPackM<Scalar> x, EsfPackM<Scalar> y) noexcept {
  return {x.a | y.a, x.b | y.b};
}
template <typename Scalar>
RLFD_ESF_INLINE EsfPackM<Scalar> operator~(EsfPackM<Scalar> x) noexcept {
  return {~x.a, ~x.b};
}

/// The lane helpers of EsfLanes on two vectors (lanes 0..N1-1 in .a, N1..2 N1-1 in .b).
template <typename Scalar>
struct EsfLanes2 {
  using L1 = EsfLanes<Scalar>;
  using V = EsfPackV<Scalar>;
  using M = EsfPackM<Scalar>;
  static constexpr int N = 2 * L1::N;
  static RLFD_ESF_INLINE V splat(Scalar s) noexcept {
    const typename L1::V v = L1::splat(s);
    return {v, v};
  }
  static RLFD_ESF_INLINE M mask(bool b) noexcept {
    const typename L1::M m = L1::mask(b);
    return {m, m};
  }
  static RLFD_ESF_INLINE M lt(V x, V y) noexcept { return {L1::lt(x.a, y.a), L1::lt(x.b, y.b)}; }
  static RLFD_ESF_INLINE M gt(V x, V y) noexcept { return {L1::gt(x.a, y.a), L1::gt(x.b, y.b)}; }
  static RLFD_ESF_INLINE M ge(V x, V y) noexcept { return {L1::ge(x.a, y.a), L1::ge(x.b, y.b)}; }
  static RLFD_ESF_INLINE M le(V x, V y) noexcept { return {L1::le(x.a, y.a), L1::le(x.b, y.b)}; }
  static RLFD_ESF_INLINE M eq(V x, V y) noexcept { return {L1::eq(x.a, y.a), L1::eq(x.b, y.b)}; }
  static RLFD_ESF_INLINE V sel(M m, V x, V y) noexcept { return {L1::sel(m.a, x.a, y.a), L1::sel(m.b, x.b, y.b)}; }
  static RLFD_ESF_INLINE V vmax(V x, V y) noexcept { return {L1::vmax(x.a, y.a), L1::vmax(x.b, y.b)}; }
  static RLFD_ESF_INLINE V vmin(V x, V y) noexcept { return {L1::vmin(x.a, y.a), L1::vmin(x.b, y.b)}; }
  static RLFD_ESF_INLINE V vabs(V x) noexcept { return {L1::vabs(x.a), L1::vabs(x.b)}; }
  static RLFD_ESF_INLINE V copysign(V x, V y) noexcept { return {L1::copysign(x.a, y.a), L1::copysign(x.b, y.b)}; }
  static RLFD_ESF_INLINE V vsqrt(V x) noexcept { return {L1::vsqrt(x.a), L1::vsqrt(x.b)}; }
  static RLFD_ESF_INLINE V exp_scale(V x) noexcept { return {L1::exp_scale(x.a), L1::exp_scale(x.b)}; }
  static RLFD_ESF_INLINE V opaque(V x) noexcept { return {L1::opaque(x.a), L1::opaque(x.b)}; }
  static RLFD_ESF_INLINE bool any(M m) noexcept { return L1::any(m.a | m.b); }
};

/// Two batches' inputs and results as pairs of vectors (the kernel's Caps/Obs/Res on EsfLanes2).
template <typename Scalar>
struct EsfBatchCapsules2 {
  using V = EsfPackV<Scalar>;
  using M = EsfPackM<Scalar>;
  V ax, ay, az, ux, uy, uz, cx, cy, cz, vax, vay, vaz, length, radius;
  M valid;
};
template <typename Scalar>
struct EsfBatchObstacles2 {
  using V = EsfPackV<Scalar>;
  V cx, cy, cz, vx, vy, vz, radius;
};
template <typename Scalar>
struct EsfBatchResult2 {
  using V = EsfPackV<Scalar>;
  using M = EsfPackM<Scalar>;
  V esf, s, px, py, pz, pvx, pvy, pvz, gx, gy, gz, distance;
  M penetration, special;
};

/// link_esf_batch_lanes on two batches at once (2 N pairs), interleaved: the same results as two
/// calls, faster where the kernel's latency rather than its throughput bounds one vector.
template <typename Scalar>
RLFD_ESF_INLINE void link_esf_batch_lanes2(const EsfBatchCapsules<Scalar>& caps0, const EsfBatchObstacles<Scalar>& obs0,
                                           const EsfBatchCapsules<Scalar>& caps1, const EsfBatchObstacles<Scalar>& obs1,
                                           const Scalar& alpha, EsfBatchResult<Scalar>& out0,
                                           EsfBatchResult<Scalar>& out1) noexcept {
  EsfBatchCapsules2<Scalar> c;
  c.ax = {caps0.ax, caps1.ax}, c.ay = {caps0.ay, caps1.ay}, c.az = {caps0.az, caps1.az};
  c.ux = {caps0.ux, caps1.ux}, c.uy = {caps0.uy, caps1.uy}, c.uz = {caps0.uz, caps1.uz};
  c.cx = {caps0.cx, caps1.cx}, c.cy = {caps0.cy, caps1.cy}, c.cz = {caps0.cz, caps1.cz};
  c.vax = {caps0.vax, caps1.vax}, c.vay = {caps0.vay, caps1.vay}, c.vaz = {caps0.vaz, caps1.vaz};
  c.length = {caps0.length, caps1.length}, c.radius = {caps0.radius, caps1.radius};
  c.valid = {caps0.valid, caps1.valid};
  EsfBatchObstacles2<Scalar> o;
  o.cx = {obs0.cx, obs1.cx}, o.cy = {obs0.cy, obs1.cy}, o.cz = {obs0.cz, obs1.cz};
  o.vx = {obs0.vx, obs1.vx}, o.vy = {obs0.vy, obs1.vy}, o.vz = {obs0.vz, obs1.vz};
  o.radius = {obs0.radius, obs1.radius};
  EsfBatchResult2<Scalar> r;
  esf_batch_kernel<EsfLanes2<Scalar>>(c, o, alpha, r);
  out0.esf = r.esf.a, out1.esf = r.esf.b, out0.s = r.s.a, out1.s = r.s.b;
  out0.px = r.px.a, out1.px = r.px.b, out0.py = r.py.a, out1.py = r.py.b, out0.pz = r.pz.a, out1.pz = r.pz.b;
  out0.pvx = r.pvx.a, out1.pvx = r.pvx.b, out0.pvy = r.pvy.a, out1.pvy = r.pvy.b;
  out0.pvz = r.pvz.a, out1.pvz = r.pvz.b;
  out0.gx = r.gx.a, out1.gx = r.gx.b, out0.gy = r.gy.a, out1.gy = r.gy.b, out0.gz = r.gz.a, out1.gz = r.gz.b;
  out0.distance = r.distance.a, out1.distance = r.distance.b;
  out0.penetration = r.penetration.a, out1.penetration = r.penetration.b;
  out0.special = r.special.a, out1.special = r.special.b;
}

/// Lane `lane` of a batched result into a LinkEsf (scalar stores; every field written). Meaningful
/// for lanes that are not `special`. Call it with a constant lane index (EsfLanes::each) so that
/// each extract stays in registers.
template <typename Scalar>
RLFD_ESF_INLINE void esf_batch_store(const EsfBatchResult<Scalar>& r, int lane, LinkEsf<Scalar>& out) noexcept {
  using L = EsfLanes<Scalar>;
  out.esf = L::get(r.esf, lane);
  out.s = L::get(r.s, lane);
  out.point.x() = L::get(r.px, lane);
  out.point.y() = L::get(r.py, lane);
  out.point.z() = L::get(r.pz, lane);
  out.point_velocity.x() = L::get(r.pvx, lane);
  out.point_velocity.y() = L::get(r.pvy, lane);
  out.point_velocity.z() = L::get(r.pvz, lane);
  out.gradient.x() = L::get(r.gx, lane);
  out.gradient.y() = L::get(r.gy, lane);
  out.gradient.z() = L::get(r.gz, lane);
  out.distance = L::get(r.distance, lane);
  out.status = L::get(r.penetration, lane) != 0 ? EsfStatus::kPenetration : EsfStatus::kOk;
}

#if defined(__AVX__) && (defined(__GNUC__) || defined(__clang__))
#define RLFD_ESF_BATCH_TRANSPOSE 1
/// Byte offset of a member within its object (constant-folded; the structs are not standard
/// layout, so offsetof is not available).
template <typename T, typename F>
RLFD_ESF_INLINE std::ptrdiff_t esf_byte_offset(const T& object, const F& field) noexcept {
  return reinterpret_cast<const char*>(&field) - reinterpret_cast<const char*>(&object);
}
/// True when CapsuleAxis<double>, Obstacle<double> and LinkEsf<double> keep their scalars packed in
/// declaration order (Eigen's fixed-size 3-vectors are three contiguous doubles), which the
/// transposes below read and write 16 bytes at a time. Folded to a constant by the compiler.
RLFD_ESF_INLINE bool esf_batch_layout_packed() noexcept {
  const CapsuleAxis<double> k;
  const Obstacle<double> o;
  const LinkEsf<double> e;
  bool packed = true;
  for (int i = 0; i < 3; ++i) {
    packed = packed && esf_byte_offset(k, k.a(i)) == 8 * i && esf_byte_offset(k, k.u(i)) == 24 + 8 * i &&
             esf_byte_offset(k, k.c(i)) == 48 + 8 * i && esf_byte_offset(k, k.velocity_a(i)) == 72 + 8 * i &&
             esf_byte_offset(o, o.center(i)) == 8 * i && esf_byte_offset(o, o.velocity(i)) == 32 + 8 * i &&
             esf_byte_offset(e, e.point(i)) == 16 + 8 * i && esf_byte_offset(e, e.point_velocity(i)) == 40 + 8 * i &&
             esf_byte_offset(e, e.gradient(i)) == 64 + 8 * i;
  }
  return packed && esf_byte_offset(k, k.length) == 96 && esf_byte_offset(k, k.radius) == 104 &&
         esf_byte_offset(o, o.radius) == 24 && esf_byte_offset(e, e.esf) == 0 && esf_byte_offset(e, e.s) == 8 &&
         esf_byte_offset(e, e.distance) == 88;
}
/// Fields (f, f + 1) at byte offset `off` of four objects as two lane vectors: two 128-bit loads
/// per half, vinsertf128 and unpcklpd/unpckhpd (a 4 x 2 transpose; no element inserts).
RLFD_ESF_INLINE void esf_gather2(const char* p0, const char* p1, const char* p2, const char* p3, std::ptrdiff_t off,
                                 EsfSimd<double>::V& f0, EsfSimd<double>::V& f1) noexcept {
  const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(reinterpret_cast<const double*>(p0 + off))),
                                         _mm_loadu_pd(reinterpret_cast<const double*>(p2 + off)), 1);
  const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(reinterpret_cast<const double*>(p1 + off))),
                                         _mm_loadu_pd(reinterpret_cast<const double*>(p3 + off)), 1);
  f0 = _mm256_unpacklo_pd(a, b);
  f1 = _mm256_unpackhi_pd(a, b);
}
/// The inverse: lane l of (f0, f1) to the 16 bytes at offset `off` of object l.
RLFD_ESF_INLINE void esf_scatter2(char* p0, char* p1, char* p2, char* p3, std::ptrdiff_t off, EsfSimd<double>::V f0,
                                  EsfSimd<double>::V f1) noexcept {
  const __m256d lo = _mm256_unpacklo_pd(f0, f1), hi = _mm256_unpackhi_pd(f0, f1);
  _mm_storeu_pd(reinterpret_cast<double*>(p0 + off), _mm256_castpd256_pd128(lo));
  _mm_storeu_pd(reinterpret_cast<double*>(p2 + off), _mm256_extractf128_pd(lo, 1));
  _mm_storeu_pd(reinterpret_cast<double*>(p1 + off), _mm256_castpd256_pd128(hi));
  _mm_storeu_pd(reinterpret_cast<double*>(p3 + off), _mm256_extractf128_pd(hi, 1));
}
/// The same for CapsuleAxis<float>, Obstacle<float>, LinkEsf<float> (floats packed in order).
RLFD_ESF_INLINE bool esf_batch_layout_packed_float() noexcept {
  const CapsuleAxis<float> k;
  const Obstacle<float> o;
  const LinkEsf<float> e;
  bool packed = true;
  for (int i = 0; i < 3; ++i) {
    packed = packed && esf_byte_offset(k, k.a(i)) == 4 * i && esf_byte_offset(k, k.u(i)) == 12 + 4 * i &&
             esf_byte_offset(k, k.c(i)) == 24 + 4 * i && esf_byte_offset(k, k.velocity_a(i)) == 36 + 4 * i &&
             esf_byte_offset(o, o.center(i)) == 4 * i && esf_byte_offset(o, o.velocity(i)) == 16 + 4 * i &&
             esf_byte_offset(e, e.point(i)) == 8 + 4 * i && esf_byte_offset(e, e.point_velocity(i)) == 20 + 4 * i &&
             esf_byte_offset(e, e.gradient(i)) == 32 + 4 * i;
  }
  return packed && esf_byte_offset(k, k.length) == 48 && esf_byte_offset(k, k.radius) == 52 &&
         sizeof(CapsuleAxis<float>) >= 60 && esf_byte_offset(o, o.radius) == 12 && sizeof(Obstacle<float>) >= 28 &&
         esf_byte_offset(e, e.esf) == 0 && esf_byte_offset(e, e.s) == 4 && esf_byte_offset(e, e.distance) == 44;
}
/// Fields (f, ..., f + 3) at byte offset `off` of eight objects as four lane vectors: one 128-bit
/// load per object, vinsertf128 (objects l and l + 4 share a register), and a 4 x 4 transpose
/// within the 128-bit halves (unpcklps/unpckhps, unpcklpd/unpckhpd).
RLFD_ESF_INLINE void esf_gather4(const char* const* p, std::ptrdiff_t off, EsfSimd<float>::V& f0, EsfSimd<float>::V& f1,
                                 EsfSimd<float>::V& f2, EsfSimd<float>::V& f3) noexcept {
  const auto row = [&](int l) {
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(reinterpret_cast<const float*>(p[l] + off))),
                                _mm_loadu_ps(reinterpret_cast<const float*>(p[l + 4] + off)), 1);
  };
  const __m256 r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
  const __m256d t0 = _mm256_castps_pd(_mm256_unpacklo_ps(r0, r1)), t1 = _mm256_castps_pd(_mm256_unpackhi_ps(r0, r1));
  const __m256d t2 = _mm256_castps_pd(_mm256_unpacklo_ps(r2, r3)), t3 = _mm256_castps_pd(_mm256_unpackhi_ps(r2, r3));
  f0 = _mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2));
  f1 = _mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2));
  f2 = _mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3));
  f3 = _mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3));
}
/// The inverse: lane l of (f0, ..., f3) to the 16 bytes at offset `off` of object l.
RLFD_ESF_INLINE void esf_scatter4(char* const* p, std::ptrdiff_t off, EsfSimd<float>::V f0, EsfSimd<float>::V f1,
                                  EsfSimd<float>::V f2, EsfSimd<float>::V f3) noexcept {
  const __m256d t0 = _mm256_castps_pd(_mm256_unpacklo_ps(f0, f1)), t1 = _mm256_castps_pd(_mm256_unpackhi_ps(f0, f1));
  const __m256d t2 = _mm256_castps_pd(_mm256_unpacklo_ps(f2, f3)), t3 = _mm256_castps_pd(_mm256_unpackhi_ps(f2, f3));
  const __m256 r[4] = {_mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2)), _mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2)),
                       _mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3)), _mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3))};
  for (int l = 0; l < 4; ++l) {
    _mm_storeu_ps(reinterpret_cast<float*>(p[l] + off), _mm256_castps256_ps128(r[l]));
    _mm_storeu_ps(reinterpret_cast<float*>(p[l + 4] + off), _mm256_extractf128_ps(r[l], 1));
  }
}
#endif

/// The obstacles *obstacles[l] gathered into lanes (l = 0..N-1): 4 x 2 transposes for double and
/// 8 x 4 for float with AVX (packed layouts), element inserts otherwise.
template <typename Scalar>
RLFD_ESF_INLINE EsfBatchObstacles<Scalar> esf_batch_gather_obstacles(const Obstacle<Scalar>* const* obstacles) noexcept {
  using L = EsfLanes<Scalar>;
  using O = Obstacle<Scalar>;
  EsfBatchObstacles<Scalar> obs;
#if defined(RLFD_ESF_BATCH_TRANSPOSE)
  if constexpr (std::is_same<Scalar, double>::value) {
    if (esf_batch_layout_packed()) {
      const auto o = [&](int l) { return reinterpret_cast<const char*>(obstacles[l]); };
      typename L::V unused;
      esf_gather2(o(0), o(1), o(2), o(3), 0, obs.cx, obs.cy);
      esf_gather2(o(0), o(1), o(2), o(3), 16, obs.cz, obs.radius);
      esf_gather2(o(0), o(1), o(2), o(3), 32, obs.vx, obs.vy);
      esf_gather2(o(0), o(1), o(2), o(3), 40, unused, obs.vz);
      return obs;
    }
  } else if constexpr (std::is_same<Scalar, float>::value) {
    if (esf_batch_layout_packed_float()) {
      const char* o[8];
      for (int l = 0; l < 8; ++l) o[l] = reinterpret_cast<const char*>(obstacles[l]);
      typename L::V unused;
      esf_gather4(o, 0, obs.cx, obs.cy, obs.cz, obs.radius);
      esf_gather4(o, 12, unused, obs.vx, obs.vy, obs.vz);
      return obs;
    }
  }
#endif
  const auto lane = [&](auto field) { return L::gather([&](int l) { return field(*obstacles[l]); }); };
  obs.cx = lane([](const O& x) { return x.center.x(); });
  obs.cy = lane([](const O& x) { return x.center.y(); });
  obs.cz = lane([](const O& x) { return x.center.z(); });
  obs.vx = lane([](const O& x) { return x.velocity.x(); });
  obs.vy = lane([](const O& x) { return x.velocity.y(); });
  obs.vz = lane([](const O& x) { return x.velocity.z(); });
  obs.radius = lane([](const O& x) { return x.radius; });
  return obs;
}

/// The capsules *links[l] and obstacles *obstacles[l] into lanes (l = 0..N-1): 4 x 2 transposes for
/// double and 8 x 4 for float with AVX (packed layouts), element inserts otherwise.
template <typename Scalar>
RLFD_ESF_INLINE void esf_batch_gather(const CapsuleAxis<Scalar>* const* links, const Obstacle<Scalar>* const* obstacles,
                                      EsfBatchCapsules<Scalar>& caps, EsfBatchObstacles<Scalar>& obs) noexcept {
  using L = EsfLanes<Scalar>;
  using K = CapsuleAxis<Scalar>;
  const auto lane = [&](auto field) { return L::gather([&](int l) { return field(*links[l]); }); };
  caps.valid = L::gather_mask([&](int l) { return links[l]->valid; });
#if defined(RLFD_ESF_BATCH_TRANSPOSE)
  if constexpr (std::is_same<Scalar, double>::value) {
    if (esf_batch_layout_packed()) {
      const auto c = [&](int l) { return reinterpret_cast<const char*>(links[l]); };
      esf_gather2(c(0), c(1), c(2), c(3), 0, caps.ax, caps.ay);
      esf_gather2(c(0), c(1), c(2), c(3), 16, caps.az, caps.ux);
      esf_gather2(c(0), c(1), c(2), c(3), 32, caps.uy, caps.uz);
      esf_gather2(c(0), c(1), c(2), c(3), 48, caps.cx, caps.cy);
      esf_gather2(c(0), c(1), c(2), c(3), 64, caps.cz, caps.vax);
      esf_gather2(c(0), c(1), c(2), c(3), 80, caps.vay, caps.vaz);
      esf_gather2(c(0), c(1), c(2), c(3), 96, caps.length, caps.radius);
      obs = esf_batch_gather_obstacles<Scalar>(obstacles);
      return;
    }
  } else if constexpr (std::is_same<Scalar, float>::value) {
    if (esf_batch_layout_packed_float()) {
      const char* c[8];
      for (int l = 0; l < 8; ++l) c[l] = reinterpret_cast<const char*>(links[l]);
      typename L::V unused;
      esf_gather4(c, 0, caps.ax, caps.ay, caps.az, caps.ux);
      esf_gather4(c, 16, caps.uy, caps.uz, caps.cx, caps.cy);
      esf_gather4(c, 32, caps.cz, caps.vax, caps.vay, caps.vaz);
      esf_gather4(c, 44, unused, caps.length, caps.radius, unused);  // 44..60: within the object
      obs = esf_batch_gather_obstacles<Scalar>(obstacles);
      return;
    }
  }
#endif
  caps.ax = lane([](const K& k) { return k.a.x(); });
  caps.ay = lane([](const K& k) { return k.a.y(); });
  caps.az = lane([](const K& k) { return k.a.z(); });
  caps.ux = lane([](const K& k) { return k.u.x(); });
  caps.uy = lane([](const K& k) { return k.u.y(); });
  caps.uz = lane([](const K& k) { return k.u.z(); });
  caps.cx = lane([](const K& k) { return k.c.x(); });
  caps.cy = lane([](const K& k) { return k.c.y(); });
  caps.cz = lane([](const K& k) { return k.c.z(); });
  caps.vax = lane([](const K& k) { return k.velocity_a.x(); });
  caps.vay = lane([](const K& k) { return k.velocity_a.y(); });
  caps.vaz = lane([](const K& k) { return k.velocity_a.z(); });
  caps.length = lane([](const K& k) { return k.length; });
  caps.radius = lane([](const K& k) { return k.radius; });
  obs = esf_batch_gather_obstacles<Scalar>(obstacles);
}

/// A batched result into *outs[l] (4 x 2 transposes for double with AVX, scalar stores otherwise),
/// then the special lanes by link_esf_into() itself.
template <typename Scalar>
RLFD_ESF_INLINE void esf_batch_scatter(const EsfBatchResult<Scalar>& r, const CapsuleAxis<Scalar>* const* links,
                                       const Obstacle<Scalar>* const* obstacles, const Scalar& alpha,
                                       LinkEsf<Scalar>* const* outs) noexcept {
  using L = EsfLanes<Scalar>;
  bool stored = false;
#if defined(RLFD_ESF_BATCH_TRANSPOSE)
  if constexpr (std::is_same<Scalar, double>::value) {
    if (esf_batch_layout_packed()) {
      const auto e = [&](int l) { return reinterpret_cast<char*>(outs[l]); };
      esf_scatter2(e(0), e(1), e(2), e(3), 0, r.esf, r.s);
      esf_scatter2(e(0), e(1), e(2), e(3), 16, r.px, r.py);
      esf_scatter2(e(0), e(1), e(2), e(3), 32, r.pz, r.pvx);
      esf_scatter2(e(0), e(1), e(2), e(3), 48, r.pvy, r.pvz);
      esf_scatter2(e(0), e(1), e(2), e(3), 64, r.gx, r.gy);
      esf_scatter2(e(0), e(1), e(2), e(3), 80, r.gz, r.distance);
      const int pen = L::bits(r.penetration);
      for (int l = 0; l < L::N; ++l) outs[l]->status = (pen >> l) & 1 ? EsfStatus::kPenetration : EsfStatus::kOk;
      stored = true;
    }
  } else if constexpr (std::is_same<Scalar, float>::value) {
    if (esf_batch_layout_packed_float()) {
      char* e[8];
      for (int l = 0; l < 8; ++l) e[l] = reinterpret_cast<char*>(outs[l]);
      esf_scatter4(e, 0, r.esf, r.s, r.px, r.py);
      esf_scatter4(e, 16, r.pz, r.pvx, r.pvy, r.pvz);
      esf_scatter4(e, 32, r.gx, r.gy, r.gz, r.distance);
      const int pen = L::bits(r.penetration);
      for (int l = 0; l < L::N; ++l) outs[l]->status = (pen >> l) & 1 ? EsfStatus::kPenetration : EsfStatus::kOk;
      stored = true;
    }
  }
#endif
  if (!stored) L::each([&](int l) RLFD_ESF_LAMBDA_INLINE { esf_batch_store<Scalar>(r, l, *outs[l]); });
  const int special = L::bits(r.special);
  if (special != 0)
    for (int l = 0; l < L::N; ++l)
      if ((special >> l) & 1) link_esf_into(*links[l], *obstacles[l], alpha, *outs[l]);
}

/// N pairs (*links[l], *obstacles[l]) -> *outs[l] (N = EsfLanes<Scalar>::N): gather, the lanes,
/// scatter, the special lanes by link_esf_into(). Lanes may repeat a pair (padding).
template <typename Scalar>
RLFD_ESF_INLINE void link_esf_batch_into(const CapsuleAxis<Scalar>* const* links, const Obstacle<Scalar>* const* obstacles,
                                         const Scalar& alpha, LinkEsf<Scalar>* const* outs) noexcept {
  EsfBatchCapsules<Scalar> caps;
  EsfBatchObstacles<Scalar> obs;
  esf_batch_gather<Scalar>(links, obstacles, caps, obs);
  EsfBatchResult<Scalar> r;
  link_esf_batch_lanes<Scalar>(caps, obs, alpha, r);
  esf_batch_scatter<Scalar>(r, links, obstacles, alpha, outs);
}

/// 2 N consecutive pairs links[i], obstacles[i] -> out[i] (two batches interleaved, lanes2).
template <typename Scalar>
RLFD_ESF_INLINE void link_esf_batch_into2(const CapsuleAxis<Scalar>* links, const Obstacle<Scalar>* obstacles,
                                          const Scalar& alpha, LinkEsf<Scalar>* out) noexcept {
  constexpr int kLanes = EsfLanes<Scalar>::N;
  const CapsuleAxis<Scalar>* lk[2 * kLanes];
  const Obstacle<Scalar>* ob[2 * kLanes];
  LinkEsf<Scalar>* res[2 * kLanes];
  for (int l = 0; l < 2 * kLanes; ++l) lk[l] = links + l, ob[l] = obstacles + l, res[l] = out + l;
  EsfBatchCapsules<Scalar> caps0, caps1;
  EsfBatchObstacles<Scalar> obs0, obs1;
  esf_batch_gather<Scalar>(lk, ob, caps0, obs0);
  esf_batch_gather<Scalar>(lk + kLanes, ob + kLanes, caps1, obs1);
  EsfBatchResult<Scalar> r0, r1;
  link_esf_batch_lanes2<Scalar>(caps0, obs0, caps1, obs1, alpha, r0, r1);
  esf_batch_scatter<Scalar>(r0, lk, ob, alpha, res);
  esf_batch_scatter<Scalar>(r1, lk + kLanes, ob + kLanes, alpha, res + kLanes);
}

}  // namespace detail

/// Link ESF, Eqs. (8)–(11), of `count` independent pairs (links[i], obstacles[i]) -> out[i],
/// evaluated in SIMD lanes, N at a time (N = 4 doubles / 8 floats with AVX, 2 / 4 without; other
/// scalars pair by pair; for double without AVX two batches interleaved, 2 N pairs, while they
/// last). Each result is link_esf(links[i], obstacles[i], alpha) to rounding (the same status;
/// lanes the fast path does not certify are the scalar kernel's own result), and the same bits
/// whatever the pair's position in the arrays and the count. noexcept, allocation-free; count <= 0
/// does nothing.
template <typename Scalar>
void link_esf_batch(const CapsuleAxis<Scalar>* links, const Obstacle<Scalar>* obstacles, int count,
                    const Scalar& alpha, LinkEsf<Scalar>* out) noexcept {
  using Simd = detail::EsfSimd<Scalar>;
  if constexpr (Simd::kEnabled) {
    constexpr int kLanes = detail::EsfLanes<Scalar>::N;
    int base = 0;
    // Two batches interleaved (lanes2) pay only for double in 2 lanes (SSE2, no FMA: every pair then
    // gets the same bits in either path): 30.6–34.5 instead of 40 ns per pair on Zen 1. For double in
    // 4 lanes (AVX) and for float, single batches measure faster (AVX float 13.3 instead of 14.5 ns,
    // SSE2 float 22.0 instead of 22.3 ns): lanes2's spills cost more than its second chain gains. A
    // pair's result then does not depend on its position in the array.
    constexpr bool kInterleave = std::is_same<Scalar, double>::value && kLanes == 2;
    for (; kInterleave && base + 2 * kLanes <= count; base += 2 * kLanes)  // two batches interleaved
      detail::link_esf_batch_into2<Scalar>(links + base, obstacles + base, alpha, out + base);
    for (; base + kLanes <= count; base += kLanes) {  // whole batches
      const CapsuleAxis<Scalar>* lk[kLanes];
      const Obstacle<Scalar>* ob[kLanes];
      LinkEsf<Scalar>* res[kLanes];
      for (int l = 0; l < kLanes; ++l) lk[l] = links + base + l, ob[l] = obstacles + base + l, res[l] = out + base + l;
      detail::link_esf_batch_into<Scalar>(lk, ob, alpha, res);
    }
    for (; base < count; base += kLanes) {
      const CapsuleAxis<Scalar>* lk[kLanes];
      const Obstacle<Scalar>* ob[kLanes];
      LinkEsf<Scalar>* res[kLanes];
      for (int l = 0; l < kLanes; ++l) {
        const int i = base + l < count ? base + l : count - 1;  // pad with the last pair
        lk[l] = links + i;
        ob[l] = obstacles + i;
        res[l] = out + i;
      }
      detail::link_esf_batch_into<Scalar>(lk, ob, alpha, res);
    }
  } else {
    for (int i = 0; i < count; ++i) detail::link_esf_into(links[i], obstacles[i], alpha, out[i]);
  }
}

}  // namespace rlfd
