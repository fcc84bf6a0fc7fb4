#pragma once
/// \file
/// The link ESF of several capsule–obstacle pairs at once, in SIMD lanes (Eqs. (8)–(11)): the same
/// exact minimum as link_esf(CapsuleAxis, ...) to rounding, computed branch-free in the lanes of
/// core/detail/simd.hpp so that random geometry costs no mispredicted branch. See docs/theory.md,
/// section 5 ("Batched evaluation in SIMD lanes").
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
///   (1–2 % of random pairs, below 1 % of the whole-arm scenes' pairs: docs/benchmarks.md).
/// The results differ from the scalar kernel's by rounding only (tested against it to tolerances
/// derived from the scalar type, and against dense sampling of the segment). With RLFD_DISABLE_SIMD
/// the same code runs in one lane.

#include "rlfd/core/detail/simd.hpp"
#include "rlfd/safety/esf.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <type_traits>

namespace rlfd {
namespace detail {

/// The root certificate |G(x)| <= kEsfBatchCertificate eps Q (see link_esf_batch_lanes).
constexpr int kEsfBatchCertificate = 32;

inline namespace RLFD_SIMD_ISA {

/// The batched kernel's lanes: the native width of float and double (one lane with
/// RLFD_DISABLE_SIMD); any other scalar (long double, an autodiff type) has no batched kernel and
/// runs the scalar kernel pair by pair.
template <typename Scalar>
struct EsfSimd {
  static constexpr bool kEnabled = simd::kVectorScalar<Scalar>;
  static constexpr int kLanes = simd::kNativeLanes<Scalar>;
};
template <typename Scalar>
using EsfLanes = simd::Lanes<Scalar>;

/// Three lane vectors: the x, y, z of one 3-vector per lane.
template <typename Scalar>
struct LaneVector3 {
  typename EsfLanes<Scalar>::V x, y, z;
};

/// One prepared capsule (CapsuleAxis) per lane.
template <typename Scalar>
struct EsfBatchCapsules {
  using V = typename EsfLanes<Scalar>::V;
  LaneVector3<Scalar> a, u, c, velocity_a;  ///< end a, axis direction, omega x u, velocity of a
  V length, radius;
  typename EsfLanes<Scalar>::M valid;
};

/// One obstacle per lane.
template <typename Scalar>
struct EsfBatchObstacles {
  LaneVector3<Scalar> center, velocity;
  typename EsfLanes<Scalar>::V radius;
};

/// The link ESF of one pair per lane, in registers: the fields of LinkEsf and two masks.
/// `penetration`: the lane's status is kPenetration (else kOk), meaningful where !special.
/// `special`: lanes the caller must recompute with link_esf_into (invalid input, a degenerate
/// segment, a centre on or near the axis segment, or anything the fast path does not certify);
/// their values are unspecified.
template <typename Scalar>
struct EsfBatchResult {
  using V = typename EsfLanes<Scalar>::V;
  using M = typename EsfLanes<Scalar>::M;
  V esf, s;
  LaneVector3<Scalar> point, point_velocity, gradient;
  V distance;
  M penetration, special;
};

/// Link ESF, Eqs. (8)–(11), of the N pairs (capsule lane l, obstacle lane l), all in registers; no
/// memory written. Every lane that is not `special` is a correct link ESF result, the same
/// quantities as link_esf_into() to rounding; `penetration` == (distance < 0) there.
template <typename Scalar>
RLFD_SIMD_INLINE void link_esf_batch_lanes(const EsfBatchCapsules<Scalar>& caps, const EsfBatchObstacles<Scalar>& obs,
                                           const Scalar& alpha, EsfBatchResult<Scalar>& out) noexcept {
  using L = EsfLanes<Scalar>;
  using V = typename L::V;
  using M = typename L::M;
  const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
  const V zero = L::splat(Scalar(0)), one = L::splat(Scalar(1)), three = L::splat(Scalar(3));
  const V va = L::splat(alpha);
  // The pair's geometry along the axis: r0 = a - d_O, w0 = v_O - v_a, t = s + sigma (t = 0 at the
  // foot of the perpendicular from d_O), h^2 = |r0 x u|^2 the squared distance centre–axis line,
  // (r.v)(t) = m0 + n1 t.
  const V rx = caps.a.x - obs.center.x, ry = caps.a.y - obs.center.y, rz = caps.a.z - obs.center.z;
  const V sigma = rx * caps.u.x + ry * caps.u.y + rz * caps.u.z;
  const V h2 = [&]() RLFD_SIMD_LAMBDA_INLINE {
    const V kx = ry * caps.u.z - rz * caps.u.y, ky = rz * caps.u.x - rx * caps.u.z, kz = rx * caps.u.y - ry * caps.u.x;
    return kx * kx + ky * ky + kz * kz;
  }();
  const V wx = obs.velocity.x - caps.velocity_a.x, wy = obs.velocity.y - caps.velocity_a.y,
          wz = obs.velocity.z - caps.velocity_a.z;
  const V n1 = (caps.u.x * wx + caps.u.y * wy + caps.u.z * wz) - (rx * caps.c.x + ry * caps.c.y + rz * caps.c.z);
  const V m0 = (rx * wx + ry * wy + rz * wz) - n1 * sigma;
  // Special lanes (the mask `ok` is their complement, built as soon as its inputs exist, so that
  // they need not stay live): bad input, a degenerate segment, a centre on or near the axis segment
  // (4x the scalar kernel's threshold 256 eps^2 (1 + |r0|^2 + L^2 + |d_O|^2), |r0|^2 = sigma^2 + h^2,
  // so that every lane the scalar kernel calls kCoincident is special whatever the rounding; the
  // test is on rho_near^2 below), p <= 0, an interior root that is not certified, a product
  // rho^2 rho_near^2 out of range.
  // A centre that is not finite (or so huge that its square overflows) makes tiny2 inf or NaN, so
  // that the test rho_near^2 > tiny2 fails: special too.
  const V tiny2 = [&]() RLFD_SIMD_LAMBDA_INLINE {
    const V o2 = obs.center.x * obs.center.x +
                 (obs.center.y * obs.center.y + (obs.center.z * obs.center.z + one));  // 1 + |d_O|^2
    return L::splat(Scalar(1024) * eps * eps) * (o2 + (caps.length * caps.length + (sigma * sigma + h2)));
  }();
  // The other inputs in one test: the sum of the obstacle's centre, velocity and radius and alpha is
  // finite (its exponent bits: the test holds under -ffast-math too), and min(radius, alpha) >= 0.
  M ok = [&]() RLFD_SIMD_LAMBDA_INLINE {
    const V chk = ((obs.velocity.x + obs.velocity.y) + (obs.velocity.z + obs.radius)) +
                  ((obs.center.x + obs.center.y) + (obs.center.z + va));
    return caps.valid & L::finite(chk) & L::ge(L::min(obs.radius, va), zero) & L::gt(caps.length, zero);
  }();
  // The cubic g(t) = t^3 + p t - qn (qn = -q = alpha n1 h^2). Fast path p > 0: g' = 3t^2 + p > 0,
  // g increases, and f has exactly one local minimum on [ta, tb]: ta if g(ta) >= 0, tb if
  // g(tb) <= 0, else the only real root of g. Lanes with p <= 0 (a fast receding obstacle) are special.
  const V p = h2 + va * m0;
  const V qn = va * n1 * h2;
  const V Q = L::abs(qn);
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
    const auto step = [&](V& n, V& d) RLFD_SIMD_LAMBDA_INLINE {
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
  const M certified = L::le(L::abs(x * (x * x + p) - Q), L::splat(Scalar(kEsfBatchCertificate) * eps) * Q);
  const V ta = sigma, tb = sigma + caps.length;
  const M at_a = L::ge(ta * (ta * ta + p) - qn, zero), at_b = L::le(tb * (tb * tb + p) - qn, zero);
  // t_best = ta if at_a, else tb if at_b, else the root sign(qn) x clamped to [ta, tb]: one clamp to
  // [lo, hi], lo = hi = the end point when at_a or at_b decides (the end point also for a NaN root),
  // so that the root's chain ends in a max and a min.
  const V lo = L::sel(at_b, tb, ta), hi = L::sel(at_a, ta, tb);
  const V t_best = L::min(hi, L::max(lo, L::copysign(x, qn)));
  const V t_near = L::min(L::max(ta, zero), tb);  // the segment point nearest to the centre
  const V rho_near2 = t_near * t_near + h2;
  ok = ok & L::gt(rho_near2, tiny2) & L::gt(p, zero) & (at_a | at_b | certified);
  // f at the minimiser and the geometric distance: two square roots, and one division for both
  // 1/rho^2 (1/(rho^2 rho_near^2) times the other factor; one rounding more, < 2 ulp).
  const V rho2 = t_best * t_best + h2;
  const V prod = rho2 * rho_near2;
  const V inv_prod = one / prod;
  ok = ok & L::lt(prod, L::splat(Eigen::NumTraits<Scalar>::highest()));
  const V rho = L::sqrt(rho2), rho_near = L::sqrt(rho_near2);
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
  const V s = L::min(L::max(L::sel(at_near, t_near, t_best) - sigma, zero), caps.length);
  out.s = s;
  out.point.x = caps.a.x + s * caps.u.x, out.point.y = caps.a.y + s * caps.u.y, out.point.z = caps.a.z + s * caps.u.z;
  out.point_velocity.x = caps.velocity_a.x + s * caps.c.x, out.point_velocity.y = caps.velocity_a.y + s * caps.c.y,
  out.point_velocity.z = caps.velocity_a.z + s * caps.c.z;
  // r = S - d_O, v = v_O - v_S from the point and its velocity (r0, w0 need not stay live).
  out.gradient.x = (out.point.x - obs.center.x) * coef - k * (obs.velocity.x - out.point_velocity.x);
  out.gradient.y = (out.point.y - obs.center.y) * coef - k * (obs.velocity.y - out.point_velocity.y);
  out.gradient.z = (out.point.z - obs.center.z) * coef - k * (obs.velocity.z - out.point_velocity.z);
  out.esf = L::sel(below, distance, f_best);
  out.distance = distance;
  out.penetration = pen;
  out.special = ~ok;
}

/// Lane `lane` of a batched result into a LinkEsf (every field written). Meaningful for lanes that
/// are not `special`. Call it with a constant lane index (EsfLanes::each) so that each extract
/// stays in registers.
template <typename Scalar>
RLFD_SIMD_INLINE void esf_batch_store(const EsfBatchResult<Scalar>& r, int lane, LinkEsf<Scalar>& out) noexcept {
  using L = EsfLanes<Scalar>;
  out.esf = L::get(r.esf, lane);
  out.s = L::get(r.s, lane);
  out.point = Eigen::Matrix<Scalar, 3, 1>(L::get(r.point.x, lane), L::get(r.point.y, lane), L::get(r.point.z, lane));
  out.point_velocity = Eigen::Matrix<Scalar, 3, 1>(L::get(r.point_velocity.x, lane), L::get(r.point_velocity.y, lane),
                                                   L::get(r.point_velocity.z, lane));
  out.gradient =
      Eigen::Matrix<Scalar, 3, 1>(L::get(r.gradient.x, lane), L::get(r.gradient.y, lane), L::get(r.gradient.z, lane));
  out.distance = L::get(r.distance, lane);
  out.status = L::get(r.penetration, lane) ? EsfStatus::kPenetration : EsfStatus::kOk;
}

/// The vectors {field(*objects[0]), ..., field(*objects[N-1])}.
template <typename Scalar, typename T, typename F>
RLFD_SIMD_INLINE typename EsfLanes<Scalar>::V esf_gather_field(const T* const* objects, const F& field) noexcept {
  return EsfLanes<Scalar>::gather([&](int l) { return field(*objects[l]); });
}
template <typename Scalar, typename T, typename F>
RLFD_SIMD_INLINE LaneVector3<Scalar> esf_gather_vector(const T* const* objects, const F& field) noexcept {
  using L = EsfLanes<Scalar>;
  return {L::gather([&](int l) { return field(*objects[l]).x(); }),
          L::gather([&](int l) { return field(*objects[l]).y(); }),
          L::gather([&](int l) { return field(*objects[l]).z(); })};
}

/// The layout of CapsuleAxis, Obstacle and LinkEsf that the array API relies on: standard-layout
/// types whose scalars are packed in declaration order (an Eigen 3-vector is three contiguous
/// scalars), checked here at compile time. Their members are then read and written as rows of
/// consecutive scalars of one object (simd::Lanes::load_rows, store_rows: one 16-byte access for
/// 2 doubles or 4 floats instead of one access and one shuffle per scalar).
template <typename Scalar>
struct EsfLayout {
  using K = CapsuleAxis<Scalar>;
  using O = Obstacle<Scalar>;
  using E = LinkEsf<Scalar>;
  static constexpr std::size_t kS = sizeof(Scalar);
  static constexpr bool kPacked =
      std::is_standard_layout<K>::value && std::is_standard_layout<O>::value && std::is_standard_layout<E>::value &&
      sizeof(typename K::Vector3) == 3 * kS && offsetof(K, a) == 0 && offsetof(K, u) == 3 * kS &&
      offsetof(K, c) == 6 * kS && offsetof(K, velocity_a) == 9 * kS && offsetof(K, length) == 12 * kS &&
      offsetof(K, radius) == 13 * kS && offsetof(O, center) == 0 && offsetof(O, radius) == 3 * kS &&
      offsetof(O, velocity) == 4 * kS && offsetof(E, esf) == 0 && offsetof(E, s) == kS &&
      offsetof(E, point) == 2 * kS && offsetof(E, point_velocity) == 5 * kS && offsetof(E, gradient) == 8 * kS &&
      offsetof(E, distance) == 11 * kS;
  /// Scalar `index` of object `object` (index counted in scalars from the object's start).
  template <typename T>
  static RLFD_SIMD_INLINE const Scalar* row(const T* object, int index) noexcept {
    return reinterpret_cast<const Scalar*>(reinterpret_cast<const unsigned char*>(object) +
                                           kS * static_cast<std::size_t>(index));
  }
  static RLFD_SIMD_INLINE Scalar* row(E* object, int index) noexcept {
    return reinterpret_cast<Scalar*>(reinterpret_cast<unsigned char*>(object) + kS * static_cast<std::size_t>(index));
  }
};
static_assert(EsfLayout<double>::kPacked && EsfLayout<float>::kPacked,
              "CapsuleAxis, Obstacle and LinkEsf must keep their scalars packed in declaration order");

/// Rows of K scalars from index `index` of every object, as K vectors.
template <typename Scalar, int K, typename T>
RLFD_SIMD_INLINE void esf_load_rows(const T* const* objects, int index,
                                    typename EsfLanes<Scalar>::V (&out)[K]) noexcept {
  const Scalar* rows[EsfLanes<Scalar>::kN];
  for (int l = 0; l < EsfLanes<Scalar>::kN; ++l) rows[l] = EsfLayout<Scalar>::row(objects[l], index);
  EsfLanes<Scalar>::template load_rows<K>(rows, out);
}

/// The obstacles *obstacles[l] gathered into lanes (l = 0..N-1).
template <typename Scalar>
RLFD_SIMD_INLINE EsfBatchObstacles<Scalar> esf_batch_gather_obstacles(
    const Obstacle<Scalar>* const* obstacles) noexcept {
  using L = EsfLanes<Scalar>;
  using O = Obstacle<Scalar>;
  using V = typename L::V;
  EsfBatchObstacles<Scalar> obs;
  if constexpr (L::kRowScalars == 2) {  // rows (cx cy) (cz r) (vx vy) (vy vz)
    V p0[2], p1[2], p2[2], p3[2];
    esf_load_rows<Scalar, 2>(obstacles, 0, p0), esf_load_rows<Scalar, 2>(obstacles, 2, p1);
    esf_load_rows<Scalar, 2>(obstacles, 4, p2), esf_load_rows<Scalar, 2>(obstacles, 5, p3);
    obs.center = {p0[0], p0[1], p1[0]}, obs.radius = p1[1], obs.velocity = {p2[0], p2[1], p3[1]};
  } else if constexpr (L::kRowScalars == 4) {  // rows (cx cy cz r) (r vx vy vz)
    V p0[4], p1[4];
    esf_load_rows<Scalar, 4>(obstacles, 0, p0), esf_load_rows<Scalar, 4>(obstacles, 3, p1);
    obs.center = {p0[0], p0[1], p0[2]}, obs.radius = p0[3], obs.velocity = {p1[1], p1[2], p1[3]};
  } else {
    obs.center = esf_gather_vector<Scalar>(
        obstacles, [](const O& o) -> const auto& { return o.center; });
    obs.velocity = esf_gather_vector<Scalar>(
        obstacles, [](const O& o) -> const auto& { return o.velocity; });
    obs.radius = esf_gather_field<Scalar>(obstacles, [](const O& o) { return o.radius; });
  }
  return obs;
}

/// The capsules *links[l] and obstacles *obstacles[l] into lanes (l = 0..N-1).
template <typename Scalar>
RLFD_SIMD_INLINE void esf_batch_gather(const CapsuleAxis<Scalar>* const* links,
                                       const Obstacle<Scalar>* const* obstacles, EsfBatchCapsules<Scalar>& caps,
                                       EsfBatchObstacles<Scalar>& obs) noexcept {
  using L = EsfLanes<Scalar>;
  using K = CapsuleAxis<Scalar>;
  using V = typename L::V;
  caps.valid = L::gather_mask([&](int l) { return links[l]->valid; });
  if constexpr (L::kRowScalars == 2) {  // rows (ax ay) (az ux) (uy uz) (cx cy) (cz vax) (vay vaz) (length radius)
    V r[7][2];
    for (int i = 0; i < 7; ++i) esf_load_rows<Scalar, 2>(links, 2 * i, r[i]);
    caps.a = {r[0][0], r[0][1], r[1][0]}, caps.u = {r[1][1], r[2][0], r[2][1]};
    caps.c = {r[3][0], r[3][1], r[4][0]}, caps.velocity_a = {r[4][1], r[5][0], r[5][1]};
    caps.length = r[6][0], caps.radius = r[6][1];
  } else if constexpr (L::kRowScalars ==
                       4) {  // rows (ax ay az ux) (uy uz cx cy) (cz vax vay vaz) (vay vaz length radius)
    V r[4][4];
    esf_load_rows<Scalar, 4>(links, 0, r[0]), esf_load_rows<Scalar, 4>(links, 4, r[1]);
    esf_load_rows<Scalar, 4>(links, 8, r[2]), esf_load_rows<Scalar, 4>(links, 10, r[3]);
    caps.a = {r[0][0], r[0][1], r[0][2]}, caps.u = {r[0][3], r[1][0], r[1][1]};
    caps.c = {r[1][2], r[1][3], r[2][0]}, caps.velocity_a = {r[2][1], r[2][2], r[2][3]};
    caps.length = r[3][2], caps.radius = r[3][3];
  } else {
    caps.a = esf_gather_vector<Scalar>(
        links, [](const K& k) -> const auto& { return k.a; });
    caps.u = esf_gather_vector<Scalar>(
        links, [](const K& k) -> const auto& { return k.u; });
    caps.c = esf_gather_vector<Scalar>(
        links, [](const K& k) -> const auto& { return k.c; });
    caps.velocity_a = esf_gather_vector<Scalar>(
        links, [](const K& k) -> const auto& { return k.velocity_a; });
    caps.length = esf_gather_field<Scalar>(links, [](const K& k) { return k.length; });
    caps.radius = esf_gather_field<Scalar>(links, [](const K& k) { return k.radius; });
  }
  obs = esf_batch_gather_obstacles<Scalar>(obstacles);
}

/// A batched result into *outs[l] (every field; meaningful for the lanes that are not special).
template <typename Scalar>
RLFD_SIMD_INLINE void esf_batch_scatter(const EsfBatchResult<Scalar>& r, LinkEsf<Scalar>* const* outs) noexcept {
  using L = EsfLanes<Scalar>;
  using V = typename L::V;
  constexpr int kRow = L::kRowScalars;
  if constexpr (kRow == 2 || kRow == 4) {
    Scalar* rows[L::kN];
    const auto store = [&](int index, const V(&in)[kRow]) RLFD_SIMD_LAMBDA_INLINE {
      for (int l = 0; l < L::kN; ++l) rows[l] = EsfLayout<Scalar>::row(outs[l], index);
      L::template store_rows<kRow>(rows, in);
    };
    if constexpr (kRow == 2) {  // rows (esf s) (px py) (pz pvx) (pvy pvz) (gx gy) (gz distance)
      store(0, {r.esf, r.s}), store(2, {r.point.x, r.point.y}), store(4, {r.point.z, r.point_velocity.x});
      store(6, {r.point_velocity.y, r.point_velocity.z}), store(8, {r.gradient.x, r.gradient.y});
      store(10, {r.gradient.z, r.distance});
    } else {  // rows (esf s px py) (pz pvx pvy pvz) (gx gy gz distance)
      store(0, {r.esf, r.s, r.point.x, r.point.y});
      store(4, {r.point.z, r.point_velocity.x, r.point_velocity.y, r.point_velocity.z});
      store(8, {r.gradient.x, r.gradient.y, r.gradient.z, r.distance});
    }
    const unsigned pen = L::bits(r.penetration);
    for (int l = 0; l < L::kN; ++l) outs[l]->status = (pen >> l) & 1u ? EsfStatus::kPenetration : EsfStatus::kOk;
  } else {
    L::each([&](int l) RLFD_SIMD_LAMBDA_INLINE { esf_batch_store<Scalar>(r, l, *outs[l]); });
  }
}

/// N pairs (*links[l], *obstacles[l]) -> *outs[l] (N = EsfLanes<Scalar>::kN): gather, the lanes,
/// the stores, the special lanes by link_esf_into(). Lanes may repeat a pair (padding).
template <typename Scalar>
RLFD_SIMD_INLINE void link_esf_batch_into(const CapsuleAxis<Scalar>* const* links,
                                          const Obstacle<Scalar>* const* obstacles, const Scalar& alpha,
                                          LinkEsf<Scalar>* const* outs) noexcept {
  using L = EsfLanes<Scalar>;
  EsfBatchCapsules<Scalar> caps;
  EsfBatchObstacles<Scalar> obs;
  esf_batch_gather<Scalar>(links, obstacles, caps, obs);
  EsfBatchResult<Scalar> r;
  link_esf_batch_lanes<Scalar>(caps, obs, alpha, r);
  esf_batch_scatter<Scalar>(r, outs);
  const unsigned special = L::bits(r.special);
  if (special != 0u)
    for (int l = 0; l < L::kN; ++l)
      if ((special >> l) & 1u) link_esf_into(*links[l], *obstacles[l], alpha, *outs[l]);
}

}  // namespace RLFD_SIMD_ISA
}  // namespace detail

/// Link ESF, Eqs. (8)–(11), of `count` independent pairs (links[i], obstacles[i]) -> out[i],
/// evaluated in SIMD lanes, N at a time (N = 4 doubles / 8 floats with AVX, 2 / 4 with SSE2, one
/// with RLFD_DISABLE_SIMD; other scalars pair by pair by the scalar kernel). Each result is
/// link_esf(links[i], obstacles[i], alpha) to rounding (the same status; lanes the fast path does
/// not certify are the scalar kernel's own result), and the same bits whatever the pair's position
/// in the arrays and the count. noexcept, allocation-free; count <= 0 does nothing. (`Isa`: leave
/// it; it keeps the instantiations of differently built translation units apart.)
template <typename Scalar, typename Isa = detail::simd::Isa>
void link_esf_batch(const CapsuleAxis<Scalar>* links, const Obstacle<Scalar>* obstacles, int count, const Scalar& alpha,
                    LinkEsf<Scalar>* out) noexcept {
  static_assert(std::is_same<Isa, detail::simd::Isa>::value, "the instruction-set tag is the translation unit's own");
  if constexpr (detail::EsfSimd<Scalar>::kEnabled) {
    constexpr int kLanes = detail::EsfLanes<Scalar>::kN;
    int base = 0;
    for (; base + kLanes <= count; base += kLanes) {  // whole batches
      const CapsuleAxis<Scalar>* lk[kLanes];
      const Obstacle<Scalar>* ob[kLanes];
      LinkEsf<Scalar>* res[kLanes];
      for (int l = 0; l < kLanes; ++l) lk[l] = links + base + l, ob[l] = obstacles + base + l, res[l] = out + base + l;
      detail::link_esf_batch_into<Scalar>(lk, ob, alpha, res);
    }
    if (base < count) {  // the last, padded with the last pair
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
