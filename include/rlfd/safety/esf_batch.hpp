#pragma once
/// \file
/// The link ESF of several capsule–obstacle pairs at once, in SIMD lanes (Eqs. (8)–(11)): the same
/// exact minimum as link_esf(CapsuleAxis, ...), bit for bit (to a few ulps where a compiler fuses
/// multiply-adds differently in the two kernels), computed branch-free in GCC/Clang vector lanes so
/// that random geometry costs no mispredicted branch. See docs/theory.md, section 5 ("Batched
/// evaluation in SIMD lanes").
///
/// How it stays identical to the scalar kernel (safety/esf.hpp, detail/esf_kernels.hpp):
/// - every lane performs the scalar kernel's floating-point operations in the same order; the
///   scalar branches become selects, and a quantity the scalar code computes only on one side of a
///   branch is computed in every lane and selected;
/// - the candidates: at most two local minima of f exist on [ta, tb], because the end point ta and
///   the root of the negative piece exclude each other (one needs g(ta) >= 0, the other g(ta) < 0), and
///   so do tb and the root of the positive piece; slot A holds ta or the negative root, slot B tb or
///   the positive root, and the scalar kernel's candidate order (ta, tb, positive, negative root)
///   and strict "<" decide ties exactly as there;
/// - the certified Newton iteration of esf_convex_cubic_root runs a fixed number of masked steps in
///   every lane (a lane that has stopped keeps its iterate): the sequence of iterates is the scalar
///   one; one iteration per lane serves the piece in use. A lane whose iteration has not stopped
///   after kEsfBatchNewtonSteps, a lane that needs both pieces (two interior minima), and every lane
///   with an exceptional input (invalid input, degenerate segment, obstacle centre near the axis
///   segment) is recomputed by the scalar kernel itself — rare on real scenes (1.3 % of random
///   pairs), and never a different answer.

#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <utility>

#if defined(__SSE2__) || defined(__AVX__)
#include <immintrin.h>
#endif

namespace rlfd {
namespace detail {

/// Masked Newton steps run in every lane before a lane that has not stopped falls back to the
/// scalar kernel (the iteration after the closed-form start x1 typically stops after 1–2 steps;
/// measured on the benchmark's random pairs: 21 % of the lanes need the scalar kernel after 1 step,
/// 1.3 % after 2, 0.7 % after 3; 2 is the fastest).
constexpr int kEsfBatchNewtonSteps = 2;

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

#endif  // GCC / Clang vector extensions

/// Lane-wise helpers of the batched kernel on the native vector (masks: all-ones / all-zero lanes).
// (Two vectors interleaved per batch were measured too: no faster on Zen 1, the kernel is
// throughput-bound, and padding a short list of pairs wastes twice as many lanes.)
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
  static RLFD_ESF_INLINE M eq(V a, V b) noexcept { return (M)(a == b); }
  /// m ? a : b, lane by lane.
  static RLFD_ESF_INLINE V sel(M m, V a, V b) noexcept { return (V)(((M)a & m) | ((M)b & ~m)); }
  static RLFD_ESF_INLINE V vmax(V a, V b) noexcept { return sel(lt(a, b), b, a); }  // esf_max
  static RLFD_ESF_INLINE V vmin(V a, V b) noexcept { return sel(lt(b, a), b, a); }  // esf_min
  static RLFD_ESF_INLINE V cubic(V t, V p, V q) noexcept { return t * (t * t + p) + q; }  // esf_cubic
  static RLFD_ESF_INLINE V vsqrt(V x) noexcept { return esf_simd_sqrt(x); }
  /// The vector {f(0), ..., f(N-1)} (built in registers, not through memory).
  template <typename F, std::size_t... I>
  static RLFD_ESF_INLINE V gather_impl(const F& f, std::index_sequence<I...>) noexcept {
    return V{f(static_cast<int>(I))...};
  }
  template <typename F>
  static RLFD_ESF_INLINE V gather(const F& f) noexcept {
    return gather_impl(f, std::make_index_sequence<static_cast<std::size_t>(N)>());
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
  static RLFD_ESF_INLINE bool any(M m) noexcept {
    bool r = false;
    for (int i = 0; i < N; ++i) r = r || m[i] != 0;
    return r;
  }
};

/// The masked (fixed-step) form of esf_convex_cubic_root's loop in every lane: a lane keeps its
/// iterate once it has stopped (done); the update rules are those of the scalar loop, step by step.
template <typename Scalar>
RLFD_ESF_INLINE void esf_batch_newton(typename EsfLanes<Scalar>::V& x, typename EsfLanes<Scalar>::M& done,
                                      typename EsfLanes<Scalar>::V p, typename EsfLanes<Scalar>::V q,
                                      typename EsfLanes<Scalar>::V tol2) noexcept {
  using L = EsfLanes<Scalar>;
  using V = typename L::V;
  using M = typename L::M;
  const V zero = L::splat(Scalar(0)), three = L::splat(Scalar(3));
  for (int it = 0; it < kEsfBatchNewtonSteps; ++it) {
    const V gx = L::cubic(x, p, q);
    const V slope = three * x * x + p;
    const V step = gx / slope;
    const V next = x - step;
    const M go = ~done & L::gt(gx, zero) & L::gt(slope, zero) & L::lt(next, x);
    x = L::sel(go, next, x);
    // Stopped: a break condition of the scalar loop before the update, or the step criterion after it.
    done = done | ~go | ~L::gt(step * step, tol2);
  }
}

/// One prepared capsule (CapsuleAxis) per lane, as vectors.
template <typename Scalar>
struct EsfBatchCapsules {
  using V = typename EsfLanes<Scalar>::V;
  using M = typename EsfLanes<Scalar>::M;
  V ax, ay, az, ux, uy, uz, cx, cy, cz, vax, vay, vaz, length, radius;
  M valid;
};

/// The batched kernel on gathered capsules: lane l is the pair (capsule lane l, *obstacles[l]) ->
/// *outs[l], what link_esf_into() writes (bit for bit when the compiler contracts no a*b+c into an
/// FMA, as in the tests; see docs/theory.md §5). Lanes that need the scalar kernel (exceptional
/// input, an iteration not yet stopped, two interior roots) are handed to fallback(l), which must
/// run link_esf_into() on that lane's pair. Lanes may repeat a pair (padding).
template <typename Scalar, typename Fallback>
RLFD_ESF_INLINE void link_esf_batch_core(const EsfBatchCapsules<Scalar>& caps, const Obstacle<Scalar>* const* obstacles,
                                const Scalar& alpha, LinkEsf<Scalar>* const* outs, const Fallback& fallback) noexcept {
  using L = EsfLanes<Scalar>;
  using V = typename L::V;
  using M = typename L::M;
  const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
  const V zero = L::splat(Scalar(0)), one = L::splat(Scalar(1)), two = L::splat(Scalar(2)),
          three = L::splat(Scalar(3)), four = L::splat(Scalar(4));
  const V va_alpha = L::splat(alpha), v_eps = L::splat(eps), v_tiny = L::splat(Scalar(256) * eps * eps);
  // Gather the obstacles (structure of arrays, built in registers).
  using O = Obstacle<Scalar>;
  const auto lane = [&](auto field) { return L::gather([&](int l) { return field(*obstacles[l]); }); };
  const V ax = caps.ax, ay = caps.ay, az = caps.az, ux = caps.ux, uy = caps.uy, uz = caps.uz;
  const V cx = caps.cx, cy = caps.cy, cz = caps.cz, vax = caps.vax, vay = caps.vay, vaz = caps.vaz;
  const V length = caps.length, crad = caps.radius;
  const M ok_in = caps.valid;
  const V ocx = lane([](const O& o) { return o.center.x(); });
  const V ocy = lane([](const O& o) { return o.center.y(); });
  const V ocz = lane([](const O& o) { return o.center.z(); });
  const V ovx = lane([](const O& o) { return o.velocity.x(); });
  const V ovy = lane([](const O& o) { return o.velocity.y(); });
  const V ovz = lane([](const O& o) { return o.velocity.z(); });
  const V orad = lane([](const O& o) { return o.radius; });
  const V radii = crad + orad;
  const V rx = ax - ocx, ry = ay - ocy, rz = az - ocz;
  const V wx = ovx - vax, wy = ovy - vay, wz = ovz - vaz;
  const V o2 = (ocx * ocx + ocy * ocy) + ocz * ocz;
  const V check = (((ocx + ocy) + ocz) + orad) + ((ovx + ovy) + ovz) + va_alpha;
  // The pair's geometry along the axis (link_esf_into).
  const V r02 = rx * rx + ry * ry + rz * rz;
  const V tiny2 = v_tiny * (one + r02 + length * length + o2);
  const V sigma = rx * ux + ry * uy + rz * uz;
  const V px = rx - sigma * ux, py = ry - sigma * uy, pz = rz - sigma * uz;
  const V h2 = px * px + py * py + pz * pz;
  const V n0 = rx * wx + ry * wy + rz * wz;
  const V n1 = (ux * wx + uy * wy + uz * wz) - (rx * cx + ry * cy + rz * cz);
  const V m0 = n0 - n1 * sigma;
  const V ta = sigma;
  const V tb = sigma + length;
  const V t_near = L::sel(L::gt(ta, zero), ta, L::sel(L::lt(tb, zero), tb, zero));
  const V rho_near2 = t_near * t_near + h2;
  // Exceptional lanes go to the scalar kernel: bad input, a degenerate segment, a centre on or near
  // the axis segment (4x the scalar threshold, so that the classification never depends on how the
  // threshold itself was rounded).
  const M fine = ok_in & ~L::lt(orad, zero) & L::eq(check - check, zero) & L::gt(length, zero) &
                 L::gt(rho_near2, four * tiny2) & L::mask(alpha >= Scalar(0));
  // esf_axis_minimum: the cubic, its pieces and the candidate roots.
  const V p = h2 + va_alpha * m0;
  const V q = -va_alpha * n1 * h2;
  const V qm = -q;
  // e = sqrt(-p/3) where p < 0 (a receding obstacle faster than h^2/alpha; rare), else 0.
  V e = zero;
  const M p_negative = L::lt(p, zero);
  if (L::any(p_negative)) e = L::sel(p_negative, L::vsqrt(L::vmax(-p / three, zero)), zero);
  const V ga = L::cubic(ta, p, q);
  const V gb = L::cubic(tb, p, q);
  const V abs_p = L::sel(L::lt(p, zero), -p, p);
  const V p3 = p * p * p;
  const V q2 = q * q;
  // The pieces where g may have a root: the positive piece [max(e, ta), tb] of g, and the negative
  // piece mirrored, [max(e, -tb), -ta] of x^3 + p x - q. A lane needs at most one of them in
  // practice (both: two interior minima, a fast receding obstacle, < 0.1 % of random pairs; such a
  // lane goes to the scalar kernel), so one masked Newton iteration serves both.
  const V lo_pos = L::vmax(e, ta);
  const M use_pos = L::lt(lo_pos, tb) & ~L::gt(L::sel(L::eq(lo_pos, ta), ga, L::cubic(lo_pos, p, q)), zero) &
                    L::gt(gb, zero);
  const V lo_neg = L::vmax(e, -tb);
  const M use_neg = L::lt(lo_neg, -ta) &
                    ~L::lt(L::sel(L::eq(lo_neg, -tb), gb, L::cubic(-lo_neg, p, q)), zero) & L::lt(ga, zero);
  const V qq = L::sel(use_neg, qm, q);
  const V lo = L::sel(use_neg, lo_neg, lo_pos);
  const V hi = L::sel(use_neg, -ta, tb);
  // esf_convex_cubic_root(p, qq, lo, hi): the start (x1, Newton's step from x0 = -qq/p, in closed
  // form, or hi), then the masked Newton steps. (-q)^2 = q^2, so num and den serve both pieces.
  const V x1 = -qq * (two * q2 + p3) / (p * (three * q2 + p3));
  const M start_x1 = L::gt(p, zero) & L::lt(-qq, hi * p);
  const V x_start = L::sel(start_x1, L::sel(L::lt(x1, lo), lo, x1), hi);
  const M at_lo = ~L::gt(x_start, lo);
  V x_root = L::sel(at_lo, lo, x_start);
  M done = at_lo | ~(use_pos | use_neg);
  esf_batch_newton<Scalar>(x_root, done, p, qq, v_eps * (x_start * x_start + abs_p));
  const M special = ~fine | ~done | (use_pos & use_neg);  // exceptional, not yet certified, two roots
  const V root = L::vmax(x_root, lo);
  const V root_pos = root;
  const V root_neg = -root;
  // The two candidate slots (slot A: ta or the negative root, slot B: tb or the positive root;
  // each pair excludes itself), f there, the best one in the scalar kernel's order and ties.
  const M cand_a = ~L::lt(ga, zero);
  const M cand_b = ~L::gt(gb, zero);
  const M none = ~(cand_a | cand_b | use_pos | use_neg);  // the scalar fallback: ta, tb
  const M slot_a = cand_a | use_neg | none;
  const M slot_b = cand_b | use_pos | none;
  const M a_is_ta = cand_a | none;
  const V t_a = L::sel(a_is_ta, ta, root_neg);
  const V t_b = L::sel(cand_b | none, tb, root_pos);
  const V rho2_a = t_a * t_a + h2, rho2_b = t_b * t_b + h2;
  const V rho_a = L::vsqrt(rho2_a), rho_b = L::vsqrt(rho2_b);
  const V inv_a = rho_a * (one / rho2_a), inv_b = rho_b * (one / rho2_b);
  const V f_a = rho_a - radii - va_alpha * (m0 + n1 * t_a) * inv_a;
  const V f_b = rho_b - radii - va_alpha * (m0 + n1 * t_b) * inv_b;
  // Scalar order: ta, tb, positive root, negative root; a later candidate wins only on "<".
  const M take_b = ~slot_a | (slot_b & ((a_is_ta & L::lt(f_b, f_a)) | (~a_is_ta & ~L::lt(f_a, f_b))));
  const V t_best = L::sel(take_b, t_b, t_a);
  const V f_best = L::sel(take_b, f_b, f_a);
  const V inv_rho_best = L::sel(take_b, inv_b, inv_a);
  // The minimiser, the distance, the gradient (link_esf_into after esf_axis_minimum).
  const V s_raw = L::vmin(L::vmax(t_best - sigma, zero), length);
  const M at_near = L::eq(t_best, t_near);
  const V rho_near = L::vsqrt(rho_near2);
  const V dist_other = rho_near - radii;
  const V distance = L::sel(at_near, rho_near2 * inv_rho_best - radii, dist_other);
  const M report_pen = ~at_near & L::lt(dist_other, zero) & L::lt(dist_other, f_best);
  const V s = L::sel(report_pen, t_near - sigma, s_raw);
  const V esf0 = L::sel(report_pen, dist_other, f_best);
  V inv_rho = inv_rho_best;
  if (L::any(report_pen)) inv_rho = L::sel(report_pen, one / rho_near, inv_rho_best);  // penetration: rare
  const V dx = s * ux, dy = s * uy, dz = s * uz;
  const V hx = (rx + dx) * inv_rho, hy = (ry + dy) * inv_rho, hz = (rz + dz) * inv_rho;
  const V vx = wx - s * cx, vy = wy - s * cy, vz = wz - s * cz;
  const V hv = hx * vx + hy * vy + hz * vz;
  const V k = va_alpha * inv_rho;
  const M pen = L::lt(distance, zero);
  const V esf = L::sel(pen & L::lt(distance, esf0), distance, esf0);
  const V pxs = ax + dx, pys = ay + dy, pzs = az + dz;
  const V vxs = vax + s * cx, vys = vay + s * cy, vzs = vaz + s * cz;
  const V gxs = hx - k * (vx - hv * hx), gys = hy - k * (vy - hv * hy), gzs = hz - k * (vz - hv * hz);
  // Scatter (scalar stores into the results, as link_esf_into does).
  L::each([&](int l) RLFD_ESF_LAMBDA_INLINE {
    LinkEsf<Scalar>& out = *outs[l];
    out.esf = L::get(esf, l);
    out.s = L::get(s, l);
    out.point.x() = L::get(pxs, l);
    out.point.y() = L::get(pys, l);
    out.point.z() = L::get(pzs, l);
    out.point_velocity.x() = L::get(vxs, l);
    out.point_velocity.y() = L::get(vys, l);
    out.point_velocity.z() = L::get(vzs, l);
    out.gradient.x() = L::get(gxs, l);
    out.gradient.y() = L::get(gys, l);
    out.gradient.z() = L::get(gzs, l);
    out.distance = L::get(distance, l);
    out.status = L::get(pen, l) != 0 ? EsfStatus::kPenetration : EsfStatus::kOk;
  });
  // Exceptional or not yet certified lanes: the scalar kernel (the same answer by construction).
  if (L::any(special))
    for (int l = 0; l < L::N; ++l)
      if (L::get(special, l) != 0) fallback(l);
}

/// N pairs (*links[l], *obstacles[l]) -> *outs[l] (N = EsfLanes<Scalar>::N), each what
/// link_esf_into() writes (see link_esf_batch_core).
template <typename Scalar>
RLFD_ESF_INLINE void link_esf_batch_into(const CapsuleAxis<Scalar>* const* links, const Obstacle<Scalar>* const* obstacles,
                                const Scalar& alpha, LinkEsf<Scalar>* const* outs) noexcept {
  using L = EsfLanes<Scalar>;
  using K = CapsuleAxis<Scalar>;
  const auto lane = [&](auto field) { return L::gather([&](int l) { return field(*links[l]); }); };
  EsfBatchCapsules<Scalar> caps;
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
  caps.valid = L::gt(lane([](const K& k) { return k.valid ? Scalar(1) : Scalar(0); }), L::splat(Scalar(0)));
  link_esf_batch_core<Scalar>(caps, obstacles, alpha, outs,
                              [&](int l) { link_esf_into(*links[l], *obstacles[l], alpha, *outs[l]); });
}

}  // namespace detail

/// Link ESF, Eqs. (8)–(11), of `count` independent pairs (links[i], obstacles[i]) -> out[i],
/// evaluated detail::EsfLanes<Scalar>::N at a time in SIMD lanes (4 doubles / 8 floats with AVX,
/// 2 / 4 without; other scalars pair by pair). Each result equals link_esf(links[i], obstacles[i], alpha) (bit for bit
/// unless the compiler fuses multiply-adds differently in the two kernels, then to the last ulp).
/// noexcept, allocation-free; count <= 0 does nothing.
template <typename Scalar>
void link_esf_batch(const CapsuleAxis<Scalar>* links, const Obstacle<Scalar>* obstacles, int count,
                    const Scalar& alpha, LinkEsf<Scalar>* out) noexcept {
  using Simd = detail::EsfSimd<Scalar>;
  if constexpr (Simd::kEnabled) {
    constexpr int kLanes = detail::EsfLanes<Scalar>::N;
    for (int base = 0; base < count; base += kLanes) {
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
