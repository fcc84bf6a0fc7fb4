#pragma once
/// \file
/// The elementary safety field (ESF) of the paper, Eqs. (5)–(11): a distance between a robot point
/// and an obstacle, shortened by how fast they approach each other, and its exact minimum over the
/// axis of a link capsule. Pure geometry: no robot model here (safety/avoidance.hpp adds the arm).
///
/// Conventions (world frame, metres, seconds):
/// - an obstacle is a sphere (centre d_O, radius >= 0; a point is radius 0) with linear velocity v_O;
/// - a robot point P (or a link, a capsule: segment a–b swept by a radius) moves with v_P;
/// - ESF = ||d_P - d_O|| - radii - alpha cos(phi) ||v||, v = v_O - v_P, phi the angle between
///   d_P - d_O and v. An approaching obstacle (v along d_P - d_O) lowers the field.
/// - alpha (seconds) is the gain tied to the control cycle: alpha ||v|| is the distance the relative
///   motion covers in alpha seconds.

#include "rlfd/safety/detail/esf_kernels.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross()

#include <cmath>
#include <cstdint>

namespace rlfd {

/// A spherical obstacle in the world frame (radius 0 is a point) moving with a linear velocity.
template <typename Scalar>
struct Obstacle {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  Vector3 center = Vector3::Zero();
  Scalar radius = Scalar(0);
  Vector3 velocity = Vector3::Zero();
};

/// A link capsule in the world frame with its rigid-body motion: the axis segment a–b swept by
/// `radius`; the point a moves with `velocity_a` and the link turns with `omega`, so the point at
/// distance s along the axis (direction u) moves with velocity_a + omega x (s u).
template <typename Scalar>
struct MovingCapsule {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  Vector3 a = Vector3::Zero();
  Vector3 b = Vector3::Zero();
  Scalar radius = Scalar(0);
  Vector3 velocity_a = Vector3::Zero();
  Vector3 omega = Vector3::Zero();
};

/// What an ESF value means.
enum class EsfStatus : std::uint8_t {
  kOk = 0,            ///< the field is well defined; the gradient is the field's gradient
  kPenetration = 1,   ///< the obstacle intersects the capsule (or point sphere): esf < 0
  kCoincident = 2,    ///< zero centre distance: the direction is undefined, the gradient is 0
  kInvalidInput = 3,  ///< NaN/inf input, a negative radius or a negative alpha: esf = 0, gradient 0
};

/// The ESF of one robot point against one obstacle.
template <typename Scalar>
struct PointEsf {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  Scalar esf = Scalar(0);              ///< Eq. (7) with the radii subtracted
  Scalar distance = Scalar(0);         ///< ||d_P - d_O|| - radii (negative when penetrating)
  Vector3 gradient = Vector3::Zero();  ///< dESF/dd_P, the robot point's position (velocities fixed)
  EsfStatus status = EsfStatus::kOk;
};

/// The ESF of one link capsule against one obstacle: the minimum over the axis segment.
template <typename Scalar>
struct LinkEsf {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  Scalar esf = Scalar(0);                    ///< min over s in [0, L] of the point ESF (radii subtracted)
  Scalar s = Scalar(0);                      ///< arc length of the minimising point S from a
  Vector3 point = Vector3::Zero();           ///< S in the world frame
  Vector3 point_velocity = Vector3::Zero();  ///< velocity of S: velocity_a + omega x (s u)
  Vector3 gradient = Vector3::Zero();        ///< dESF/dx at S (S's position, velocities fixed)
  Scalar distance = Scalar(0);               ///< geometric capsule–sphere distance (negative when penetrating)
  EsfStatus status = EsfStatus::kOk;
};

namespace detail {

/// Gradient of the point field with respect to d_P: r/|r| - (alpha/|r|) (v - (r.v/|r|^2) r),
/// r = d_P - d_O, v = v_O - v_P held fixed (requires |r| > 0).
template <typename Scalar>
inline Eigen::Matrix<Scalar, 3, 1> esf_point_gradient(const Eigen::Matrix<Scalar, 3, 1>& r,
                                                      const Eigen::Matrix<Scalar, 3, 1>& v,
                                                      const Scalar& alpha) noexcept {
  using std::sqrt;
  const Scalar rho = sqrt(r.squaredNorm());
  const Eigen::Matrix<Scalar, 3, 1> r_hat = r / rho;
  return r_hat - (alpha / rho) * (v - r_hat.dot(v) * r_hat);
}

/// A scale of a problem's lengths, for "zero" thresholds that do not depend on units.
template <typename Scalar>
inline Scalar esf_tiny(const Scalar& length_scale) noexcept {
  return Eigen::NumTraits<Scalar>::epsilon() * (Scalar(1) + length_scale);
}

}  // namespace detail

/// Elementary safety field of a robot point against an obstacle, Eqs. (5)–(7):
/// ESF = ||d_P - d_O|| - (point_radius + obstacle.radius) - alpha cos(phi) ||v||, v = v_O - v_P,
/// phi the angle between d_P - d_O and v (Eq. (6)); computed as alpha (d_P - d_O).v / ||d_P - d_O||,
/// which is 0 for v = 0 (the cosine is undefined there; the velocity term is 0).
// Deviation: the radii of both spheres are subtracted (the paper does it for the link, Eq. (8)).
// Guards: zero centre distance -> esf = -radii, gradient 0, kCoincident; a penetrating obstacle ->
// esf = min(field, distance) < 0, kPenetration; bad input -> esf 0, gradient 0, kInvalidInput.
template <typename Scalar>
PointEsf<Scalar> point_esf(const Eigen::Matrix<Scalar, 3, 1>& point, const Eigen::Matrix<Scalar, 3, 1>& point_velocity,
                           const Scalar& point_radius, const Obstacle<Scalar>& obstacle, const Scalar& alpha) noexcept {
  using std::sqrt;
  PointEsf<Scalar> out;
  const Scalar check = point.sum() + point_velocity.sum() + point_radius + obstacle.center.sum() + obstacle.radius +
                       obstacle.velocity.sum() + alpha;
  if (!detail::is_finite_value(check) || point_radius < Scalar(0) || obstacle.radius < Scalar(0) || alpha < Scalar(0)) {
    out.status = EsfStatus::kInvalidInput;
    return out;
  }
  const Scalar radii = point_radius + obstacle.radius;
  const Eigen::Matrix<Scalar, 3, 1> r = point - obstacle.center;
  const Eigen::Matrix<Scalar, 3, 1> v = obstacle.velocity - point_velocity;
  const Scalar rho = sqrt(r.squaredNorm());
  out.distance = rho - radii;
  if (!(rho > detail::esf_tiny(sqrt(point.squaredNorm() + obstacle.center.squaredNorm())) * Scalar(4))) {
    out.esf = -radii;
    out.status = EsfStatus::kCoincident;
    return out;
  }
  out.esf = rho - radii - alpha * r.dot(v) / rho;
  out.gradient = detail::esf_point_gradient(r, v, alpha);
  if (out.distance < Scalar(0)) {
    out.status = EsfStatus::kPenetration;
    if (out.distance < out.esf) out.esf = out.distance;
  }
  return out;
}

/// A moving capsule prepared for many obstacles: the axis direction, length and d v_P / ds,
/// computed once per capsule and control cycle (prepare_capsule()), so that each capsule–obstacle
/// pair costs no square root or division for the axis.
template <typename Scalar>
struct CapsuleAxis {
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  Vector3 a = Vector3::Zero();           ///< start of the axis segment
  Vector3 u = Vector3::Zero();           ///< unit axis direction (0 for a degenerate segment)
  Vector3 c = Vector3::Zero();           ///< omega x u: the change of point velocity per metre along the axis
  Vector3 velocity_a = Vector3::Zero();  ///< velocity of a
  Scalar length = Scalar(0);             ///< L = |b - a| (0 for a degenerate segment)
  Scalar radius = Scalar(0);
  bool valid = false;  ///< false for NaN/inf input or a negative radius
};

namespace detail {

/// prepare_capsule() writing into `out` field by field (scalar stores only: a vector reload of a
/// temporary written as scalars would stall store-to-load forwarding in the whole-arm loop).
template <typename Scalar>
RLFD_ESF_INLINE void prepare_capsule_into(const MovingCapsule<Scalar>& link, CapsuleAxis<Scalar>& out) noexcept {
  using std::sqrt;
  // Component loads into scalars (a vector load of freshly stored scalars stalls store forwarding).
  const Scalar a0 = link.a.x(), a1 = link.a.y(), a2 = link.a.z();
  const Scalar b0 = link.b.x(), b1 = link.b.y(), b2 = link.b.z();
  const Scalar v0 = link.velocity_a.x(), v1 = link.velocity_a.y(), v2 = link.velocity_a.z();
  const Scalar ox = link.omega.x(), oy = link.omega.y(), oz = link.omega.z();
  const Scalar radius = link.radius;
  out.a.x() = a0;
  out.a.y() = a1;
  out.a.z() = a2;
  out.velocity_a.x() = v0;
  out.velocity_a.y() = v1;
  out.velocity_a.z() = v2;
  out.radius = radius;
  out.u.x() = out.u.y() = out.u.z() = Scalar(0);
  out.c.x() = out.c.y() = out.c.z() = Scalar(0);
  out.length = Scalar(0);
  out.valid = false;
  const Scalar check = ((a0 + a1) + (a2 + b0)) + ((b1 + b2) + (v0 + v1)) + ((v2 + ox) + (oy + oz)) + radius;
  if (!is_finite_value(check) || !(radius >= Scalar(0))) return;
  out.valid = true;
  const Scalar ax = b0 - a0, ay = b1 - a1, az = b2 - a2;
  const Scalar length2 = ax * ax + ay * ay + az * az;
  const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
  const Scalar scale2 = Scalar(1) + (a0 * a0 + a1 * a1 + a2 * a2) + (b0 * b0 + b1 * b1 + b2 * b2);
  if (!(length2 > Scalar(256) * eps * eps * scale2)) return;
  // 1/L = L * (1/L^2): the square root and the division run side by side (one rounding more).
  const Scalar length = sqrt(length2);
  const Scalar inv_length = length * (Scalar(1) / length2);
  const Scalar ux = ax * inv_length, uy = ay * inv_length, uz = az * inv_length;
  out.length = length;
  out.u.x() = ux;
  out.u.y() = uy;
  out.u.z() = uz;
  out.c.x() = oy * uz - oz * uy;  // omega x u
  out.c.y() = oz * ux - ox * uz;
  out.c.z() = ox * uy - oy * ux;
}

}  // namespace detail

/// Prepares a moving capsule for link_esf() against many obstacles (one sqrt, one division, side by side).
template <typename Scalar>
RLFD_ESF_INLINE CapsuleAxis<Scalar> prepare_capsule(const MovingCapsule<Scalar>& link) noexcept {
  CapsuleAxis<Scalar> out;
  detail::prepare_capsule_into(link, out);
  return out;
}

namespace detail {

/// link_esf() writing its result into `out` in place (the whole-arm loop stores each pair's
/// result directly where it is kept, instead of copying a temporary that was written as scalars
/// and would stall store-to-load forwarding when reloaded as vectors). Every field is written.
template <typename Scalar>
inline void link_esf_into(const CapsuleAxis<Scalar>& link, const Obstacle<Scalar>& obstacle, const Scalar& alpha,
                          LinkEsf<Scalar>& out) noexcept {
  using std::sqrt;
  using Vector3 = Eigen::Matrix<Scalar, 3, 1>;
  out.esf = Scalar(0);
  out.s = Scalar(0);
  out.point.setZero();
  out.point_velocity.setZero();
  out.gradient.setZero();
  out.distance = Scalar(0);
  out.status = EsfStatus::kOk;
  const Scalar check = obstacle.center.sum() + obstacle.radius + obstacle.velocity.sum() + alpha;
  if (!link.valid || !is_finite_value(check) || obstacle.radius < Scalar(0) || alpha < Scalar(0)) {
    out.status = EsfStatus::kInvalidInput;
    out.point = is_finite_value(link.a.sum()) ? link.a : Vector3::Zero();
    return;
  }
  // Plain scalar arithmetic on the components (faster than 3-vector expressions here).
  const Scalar radii = link.radius + obstacle.radius;
  const Scalar rx = link.a.x() - obstacle.center.x(), ry = link.a.y() - obstacle.center.y(),
               rz = link.a.z() - obstacle.center.z();  // r0: obstacle -> a
  const Scalar wx = obstacle.velocity.x() - link.velocity_a.x(), wy = obstacle.velocity.y() - link.velocity_a.y(),
               wz = obstacle.velocity.z() - link.velocity_a.z();  // w0 = v_O - v_a
  const Scalar ux = link.u.x(), uy = link.u.y(), uz = link.u.z();
  const Scalar cx = link.c.x(), cy = link.c.y(), cz = link.c.z();
  const Scalar length = link.length;
  const Scalar r02 = rx * rx + ry * ry + rz * rz;
  // "Zero" (squared), relative to the size of the scene: 16 eps (1 + |r0| + L + |o|), squared bound.
  const Scalar eps = Eigen::NumTraits<Scalar>::epsilon();
  const Scalar tiny2 = Scalar(256) * eps * eps * (Scalar(1) + r02 + length * length + obstacle.center.squaredNorm());

  Scalar s = Scalar(0);
  Scalar inv_rho = Scalar(0);
  if (length > Scalar(0)) {
    const Scalar sigma = rx * ux + ry * uy + rz * uz;  // t = s + sigma
    const Scalar px = rx - sigma * ux, py = ry - sigma * uy, pz = rz - sigma * uz;
    const Scalar h2 = px * px + py * py + pz * pz;  // squared distance centre–axis line
    const Scalar n0 = rx * wx + ry * wy + rz * wz;
    const Scalar n1 = (ux * wx + uy * wy + uz * wz) - (rx * cx + ry * cy + rz * cz);  // (r.v)(s) = n0 + n1 s
    const Scalar m0 = n0 - n1 * sigma;                                                // (r.v) at t = 0
    const Scalar ta = sigma;
    const Scalar tb = sigma + length;
    const Scalar t_near = ta > Scalar(0) ? ta : (tb < Scalar(0) ? tb : Scalar(0));
    const Scalar rho_near2 = t_near * t_near + h2;
    if (!(rho_near2 > tiny2)) {
      out.s = t_near - sigma;
      out.point = link.a + out.s * link.u;
      out.point_velocity = link.velocity_a + out.s * link.c;
      out.distance = -radii;
      out.esf = -radii;
      out.status = EsfStatus::kCoincident;
      return;
    }
    Scalar f_best;
    const Scalar t_best = esf_axis_minimum(ta, tb, h2, m0, n1, alpha, radii, f_best, inv_rho);
    s = esf_min(esf_max(Scalar(t_best - sigma), Scalar(0)), length);
    out.esf = f_best;
    if (t_best == t_near) {
      out.distance = rho_near2 * inv_rho - radii;  // reuse the minimiser's 1/rho
    } else {
      const Scalar rho_near = sqrt(rho_near2);
      out.distance = rho_near - radii;
      if (out.distance < Scalar(0) && out.distance < out.esf) {  // report the penetration itself
        s = t_near - sigma;
        out.esf = out.distance;
        inv_rho = Scalar(1) / rho_near;
      }
    }
  } else {  // a degenerate segment: the point field at a
    if (!(r02 > tiny2)) {
      out.point = link.a;
      out.point_velocity = link.velocity_a;
      out.distance = -radii;
      out.esf = -radii;
      out.status = EsfStatus::kCoincident;
      return;
    }
    const Scalar rho = sqrt(r02);
    inv_rho = Scalar(1) / rho;
    out.distance = rho - radii;
    out.esf = rho - radii - alpha * (rx * wx + ry * wy + rz * wz) * inv_rho;
  }
  out.s = s;
  const Scalar dx = s * ux, dy = s * uy, dz = s * uz;
  out.point = Vector3(link.a.x() + dx, link.a.y() + dy, link.a.z() + dz);
  out.point_velocity = Vector3(link.velocity_a.x() + s * cx, link.velocity_a.y() + s * cy,
                               link.velocity_a.z() + s * cz);  // v_a + omega x (s u)
  // dESF/dx at S: r/|r| - (alpha/|r|) (v - (r.v/|r|^2) r), r = S - d_O, v = v_O - v_S.
  const Scalar hx = (rx + dx) * inv_rho, hy = (ry + dy) * inv_rho, hz = (rz + dz) * inv_rho;
  const Scalar vx = wx - s * cx, vy = wy - s * cy, vz = wz - s * cz;
  const Scalar hv = hx * vx + hy * vy + hz * vz;
  const Scalar k = alpha * inv_rho;
  out.gradient = Vector3(hx - k * (vx - hv * hx), hy - k * (vy - hv * hy), hz - k * (vz - hv * hz));
  if (out.distance < Scalar(0)) {
    out.status = EsfStatus::kPenetration;
    if (out.distance < out.esf) out.esf = out.distance;
  }
}

}  // namespace detail

/// Link ESF, Eqs. (8)–(11) generalised: the exact minimum over s in [0, L] of the point ESF of the
/// axis point a + s u (u = (b - a)/L), which moves with velocity_a + omega x (s u), against the
/// obstacle, with both radii subtracted. Covers both of the paper's link cases: omega x u = 0 (the
/// joint motion does not change the velocity along the axis, Eqs. (9)–(10)) and omega x u != 0 (the
/// velocity varies linearly along the axis, Eq. (11)). The minimum solves dESF/ds = 0 exactly: the
/// relative approach rate (d_P - d_O).v is linear in s (u . (omega x u) = 0), so dESF/ds has the
/// sign of a depressed cubic whose roots are found by certified Newton steps (docs/theory.md, §5).
/// Returns S, its ESF, dESF/dx at S (position of S, velocities fixed) and the geometric distance.
// Guards: a degenerate segment (a = b) is the point field at a; an obstacle centre on the axis
// segment -> esf = -radii, gradient 0, kCoincident; a penetrating obstacle -> esf = min(field min,
// distance) < 0, kPenetration; bad input -> esf 0, gradient 0, kInvalidInput.
template <typename Scalar>
LinkEsf<Scalar> link_esf(const CapsuleAxis<Scalar>& link, const Obstacle<Scalar>& obstacle,
                         const Scalar& alpha) noexcept {
  LinkEsf<Scalar> out;
  detail::link_esf_into(link, obstacle, alpha, out);
  return out;
}

/// Link ESF of a moving capsule against one obstacle (see the CapsuleAxis overload, Eqs. (8)–(11)).
template <typename Scalar>
LinkEsf<Scalar> link_esf(const MovingCapsule<Scalar>& link, const Obstacle<Scalar>& obstacle,
                         const Scalar& alpha) noexcept {
  return link_esf(prepare_capsule(link), obstacle, alpha);
}

}  // namespace rlfd
