#pragma once
/// \file
/// Internals of the elementary safety field (safety/esf.hpp): the scalar kernels behind the exact
/// minimum of the ESF along a link axis. Not public API.
///
/// Along the axis, in the coordinate t (signed distance from the foot of the perpendicular dropped
/// from the obstacle centre onto the axis line), the ESF of a link point is
///
///     f(t) = rho(t) - R - alpha * (m0 + n1 t) / rho(t),     rho(t) = sqrt(t^2 + h^2),
///
/// and f'(t) = g(t) / rho(t)^3 with the depressed cubic g(t) = t^3 + p t + q,
/// p = h^2 + alpha m0, q = -alpha n1 h^2 (derivation in docs/theory.md, section 5).

#include "rlfd/core/detail/numeric.hpp"

#include <Eigen/Core>

#include <cmath>

#if defined(__GNUC__) || defined(__clang__)
#define RLFD_ESF_INLINE inline __attribute__((always_inline))
#define RLFD_ESF_LAMBDA_INLINE __attribute__((always_inline))  // after a lambda's parameter list
#else
#define RLFD_ESF_INLINE inline
#define RLFD_ESF_LAMBDA_INLINE
#endif

namespace rlfd {
namespace detail {

/// Smaller of two scalars (no std::min, so that expression-template scalars work too).
template <typename Scalar>
inline Scalar esf_min(const Scalar& a, const Scalar& b) noexcept {
  return b < a ? b : a;
}

/// Larger of two scalars.
template <typename Scalar>
inline Scalar esf_max(const Scalar& a, const Scalar& b) noexcept {
  return a < b ? b : a;
}

/// The cubic g(t) = t^3 + p t + q.
template <typename Scalar>
inline Scalar esf_cubic(const Scalar& t, const Scalar& p, const Scalar& q) noexcept {
  return t * (t * t + p) + q;
}

/// Root of g(x) = x^3 + p x + q in [lo, hi], where g is increasing and convex on [lo, hi]
/// (lo >= 0 and 3 lo^2 + p >= 0) and g(lo) <= 0 < g(hi).
///
/// Newton's method started at a point to the right of the root of a convex increasing function
/// produces a strictly decreasing sequence that stays to the right of the root and converges to it
/// (quadratically near it). So the iteration is certified without a bracket: it stops when the
/// step falls below sqrt(eps) of the scale (the next error is then ~eps, the quadratic regime), when
/// the iterate no longer decreases, or when g is no longer positive (the root to rounding).
/// Start: when p > 0, x0 = -q/p lies right of the root (g(x0) = x0^3 > 0) and is already close to it
/// when alpha is small; its Newton step is taken in closed form, x1 = -q (2q^2 + p^3) / (p (3q^2 + p^3)),
/// one division for both. Otherwise the start is hi.
template <typename Scalar>
RLFD_ESF_INLINE Scalar esf_convex_cubic_root(const Scalar& p, const Scalar& q, const Scalar& lo,
                                             const Scalar& hi) noexcept {
  using std::sqrt;
  Scalar x = hi;
  if (p > Scalar(0) && -q < hi * p) {  // x0 = -q/p < hi: start at x1, Newton's step from x0
    const Scalar p3 = p * p * p;
    const Scalar q2 = q * q;
    const Scalar x1 = -q * (Scalar(2) * q2 + p3) / (p * (Scalar(3) * q2 + p3));
    x = x1 < lo ? lo : x1;
  }
  if (!(x > lo)) return lo;
  const Scalar tol2 = Eigen::NumTraits<Scalar>::epsilon() * (x * x + (p < Scalar(0) ? -p : p));
  constexpr int kMaxIterations = 200;  // never reached: the iteration decreases monotonically
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const Scalar gx = esf_cubic(x, p, q);
    if (!(gx > Scalar(0))) break;
    const Scalar slope = Scalar(3) * x * x + p;
    if (!(slope > Scalar(0))) break;
    const Scalar step = gx / slope;
    const Scalar next = x - step;
    if (!(next < x)) break;
    x = next;
    if (step * step <= tol2) break;  // quadratic regime: the remaining error is ~ eps * scale
  }
  return esf_max(x, lo);
}

/// f(t) = rho - radii - alpha (m0 + n1 t) / rho, rho = sqrt(t^2 + h2) > 0; also returns 1/rho.
/// 1/rho = rho * (1/rho^2): the square root and the division both start from rho^2 and run side
/// by side, instead of the division waiting for the square root (one rounding more, < 2 ulp).
template <typename Scalar>
RLFD_ESF_INLINE Scalar esf_axis_value(const Scalar& t, const Scalar& h2, const Scalar& m0, const Scalar& n1,
                                      const Scalar& alpha, const Scalar& radii, Scalar& inv_rho) noexcept {
  using std::sqrt;
  const Scalar rho2 = t * t + h2;
  const Scalar rho = sqrt(rho2);
  const Scalar inv_rho2 = Scalar(1) / rho2;
  inv_rho = rho * inv_rho2;
  return rho - radii - alpha * (m0 + n1 * t) * inv_rho;
}

/// Minimiser of f over t in [ta, tb] (f as above, rho > 0 on the interval). Exact: f' has the sign
/// of the cubic g, so the local minima of f on [ta, tb] are ta when g(ta) >= 0, tb when g(tb) <= 0,
/// and the roots where g crosses from negative to positive. g increases on (-inf, -e] (concave
/// there) and on [e, inf) (convex there), e = sqrt(max(-p, 0) / 3), and decreases between, so
/// there is at most one such root in each of the two pieces; the negative piece is solved as the
/// convex root of the mirrored cubic -g(-x) = x^3 + p x - q. Returns the best t; writes f and
/// 1/rho there.
template <typename Scalar>
RLFD_ESF_INLINE Scalar esf_axis_minimum(const Scalar& ta, const Scalar& tb, const Scalar& h2, const Scalar& m0,
                                        const Scalar& n1, const Scalar& alpha, const Scalar& radii, Scalar& f_best,
                                        Scalar& inv_rho_best) noexcept {
  using std::sqrt;
  const Scalar p = h2 + alpha * m0;
  const Scalar q = -alpha * n1 * h2;
  const Scalar e = p < Scalar(0) ? sqrt(-p / Scalar(3)) : Scalar(0);

  // Candidates: the end points where f is locally minimal there, and the roots.
  Scalar cand[4];
  int n = 0;
  const Scalar ga = esf_cubic(ta, p, q);
  const Scalar gb = esf_cubic(tb, p, q);
  if (!(ga < Scalar(0))) cand[n++] = ta;
  if (!(gb > Scalar(0))) cand[n++] = tb;
  // Convex increasing piece [max(e, ta), tb] (only where it lies right of e).
  {
    const Scalar lo = esf_max(e, ta);
    if (lo < tb) {
      const Scalar g_lo = lo == ta ? ga : esf_cubic(lo, p, q);
      if (!(g_lo > Scalar(0)) && gb > Scalar(0)) cand[n++] = esf_convex_cubic_root(p, q, lo, tb);
    }
  }
  // Concave increasing piece [ta, min(-e, tb)], mirrored to x = -t in [max(e, -tb), -ta].
  {
    const Scalar lo = esf_max(e, Scalar(-tb));
    if (lo < -ta) {
      const Scalar g_hi = lo == -tb ? gb : esf_cubic(Scalar(-lo), p, q);  // g at the piece's right end
      if (!(g_hi < Scalar(0)) && ga < Scalar(0)) cand[n++] = -esf_convex_cubic_root(p, Scalar(-q), lo, Scalar(-ta));
    }
  }
  if (n == 0) {  // unreachable in exact arithmetic; a safe fallback under rounding
    cand[n++] = ta;
    cand[n++] = tb;
  }
  Scalar t_best = cand[0];
  f_best = esf_axis_value(t_best, h2, m0, n1, alpha, radii, inv_rho_best);
  for (int i = 1; i < n; ++i) {
    Scalar inv_rho;
    const Scalar f = esf_axis_value(cand[i], h2, m0, n1, alpha, radii, inv_rho);
    if (f < f_best) {
      f_best = f;
      t_best = cand[i];
      inv_rho_best = inv_rho;
    }
  }
  return t_best;
}

}  // namespace detail
}  // namespace rlfd
