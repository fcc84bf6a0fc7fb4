// Tests of safety/esf.hpp: the point ESF (Eq. 7) and the exact link minimum (Eqs. 8–11).
// Oracles: dense sampling of the segment (10^5 points, computed directly from the 3-D definition),
// central finite differences, closed geometric facts, rigid motions of the scene.
#include "rlfd/safety/esf.hpp"

#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <cstddef>
#include <limits>
#include <random>

#if defined(__SANITIZE_ADDRESS__)
#define RLFD_SAFETY_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RLFD_SAFETY_TEST_SANITIZED 1
#endif
#endif

namespace {

#ifdef RLFD_SAFETY_TEST_SANITIZED
constexpr int kSampledGeometries = 400;  // the sampling oracle is pure arithmetic; keep ASan fast
#else
constexpr int kSampledGeometries = 2000;
#endif
constexpr int kSamples = 100000;

using Vec3 = Eigen::Vector3d;

/// One random scene: a moving capsule, a moving sphere, the gain alpha. Kept in double.
struct Scene {
  Vec3 a, b, va, omega, o, vo;
  double link_radius = 0, obstacle_radius = 0, alpha = 0;
  int link_case = 0;  // 0: omega parallel to the axis (paper case 1), 1: omega perpendicular (case 2), 2: any
};

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

Vec3 random_perpendicular(const Vec3& u, std::mt19937_64& rng) {
  Vec3 w = random_unit(rng);
  w -= w.dot(u) * u;
  return w.normalized();
}

/// Random scene; the obstacle centre stays at least h_min from the axis line so that the field is
/// smooth and the 10^5-point grid resolves its minimum far below 1e-9 (grid error <= f'' ds^2 / 8).
Scene random_scene(std::mt19937_64& rng, int index) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Scene sc;
  sc.link_case = index % 3;
  const bool fast = (index % 7) == 3;  // strongly moving scenes: two local minima on the segment
  sc.a = Vec3(unit(rng) - 0.5, unit(rng) - 0.5, unit(rng) - 0.5);
  const Vec3 u = random_unit(rng);
  const double length = 0.05 + 0.45 * unit(rng);
  sc.b = sc.a + length * u;
  sc.va = random_unit(rng) * (fast ? 1.5 : 1.0) * unit(rng);
  const double w_mag = 3.0 * unit(rng);
  switch (sc.link_case) {
    case 0: sc.omega = (unit(rng) < 0.5 ? 0.0 : w_mag) * u; break;
    case 1: sc.omega = w_mag * random_perpendicular(u, rng); break;
    default: sc.omega = w_mag * random_unit(rng); break;
  }
  const double h = (fast ? 0.1 : 0.06) + 0.34 * unit(rng);
  const double s0 = (-0.4 + 1.8 * unit(rng)) * length;
  sc.o = sc.a + s0 * u + h * random_perpendicular(u, rng);
  sc.vo = random_unit(rng) * (fast ? 2.5 : 1.5) * unit(rng);
  sc.link_radius = 0.25 * h * unit(rng);
  sc.obstacle_radius = 0.25 * h * unit(rng);
  sc.alpha = fast ? 0.05 + 0.15 * unit(rng) : 0.1 * unit(rng);
  return sc;
}

/// The point ESF of the axis point at arc length s, straight from the definition (Eq. 7).
double direct_field(const Scene& sc, double s) {
  const Vec3 d = sc.b - sc.a;
  const Vec3 u = d / d.norm();
  const Vec3 p = sc.a + s * u;
  const Vec3 vp = sc.va + sc.omega.cross(s * u);
  const Vec3 r = p - sc.o;
  const Vec3 v = sc.vo - vp;
  const double rho = r.norm();
  const double cos_phi_v = r.dot(v) / rho;  // cos(phi) ||v||
  return rho - sc.link_radius - sc.obstacle_radius - sc.alpha * cos_phi_v;
}

struct Sampled {
  double min_value;
  double argmin;
  int interior_minima;  // strict interior local minima of the sampled sequence
};

/// Dense sampling of the segment, written for speed (no temporaries in the loop).
Sampled sample_segment(const Scene& sc, int n) {
  const Vec3 d = sc.b - sc.a;
  const double length = d.norm();
  const Vec3 u = d / length;
  const Vec3 r0 = sc.a - sc.o;
  const Vec3 w0 = sc.vo - sc.va;
  const Vec3 c = sc.omega.cross(u);
  const double radii = sc.link_radius + sc.obstacle_radius;
  Sampled out{std::numeric_limits<double>::infinity(), 0.0, 0};
  double prev2 = 0, prev1 = 0;
  for (int j = 0; j < n; ++j) {
    const double s = length * static_cast<double>(j) / static_cast<double>(n - 1);
    const double rx = r0.x() + s * u.x(), ry = r0.y() + s * u.y(), rz = r0.z() + s * u.z();
    const double vx = w0.x() - s * c.x(), vy = w0.y() - s * c.y(), vz = w0.z() - s * c.z();
    const double rho = std::sqrt(rx * rx + ry * ry + rz * rz);
    const double f = rho - radii - sc.alpha * (rx * vx + ry * vy + rz * vz) / rho;
    if (f < out.min_value) {
      out.min_value = f;
      out.argmin = s;
    }
    if (j >= 2 && prev1 < prev2 && prev1 < f) ++out.interior_minima;
    prev2 = prev1;
    prev1 = f;
  }
  return out;
}

template <typename Scalar>
rlfd::MovingCapsule<Scalar> capsule_of(const Scene& sc) {
  rlfd::MovingCapsule<Scalar> c;
  c.a = sc.a.cast<Scalar>();
  c.b = sc.b.cast<Scalar>();
  c.radius = static_cast<Scalar>(sc.link_radius);
  c.velocity_a = sc.va.cast<Scalar>();
  c.omega = sc.omega.cast<Scalar>();
  return c;
}

template <typename Scalar>
rlfd::Obstacle<Scalar> obstacle_of(const Scene& sc) {
  rlfd::Obstacle<Scalar> o;
  o.center = sc.o.cast<Scalar>();
  o.radius = static_cast<Scalar>(sc.obstacle_radius);
  o.velocity = sc.vo.cast<Scalar>();
  return o;
}

template <typename Scalar>
rlfd::LinkEsf<Scalar> link_esf_of(const Scene& sc) {
  return rlfd::link_esf(capsule_of<Scalar>(sc), obstacle_of<Scalar>(sc), static_cast<Scalar>(sc.alpha));
}

/// Tolerance for finite-difference checks: O(h^2) truncation and O(eps/h) round-off, h = eps^(1/3).
template <typename Scalar>
double fd_tolerance() {
  const double h = std::cbrt(static_cast<double>(std::numeric_limits<Scalar>::epsilon()));
  return 1000.0 * h * h;
}

}  // namespace

TEST_CASE("link ESF: exact minimum equals dense sampling on random scenes (double)", "[safety][esf][sampling]") {
  std::mt19937_64 rng(20260613);
  double worst_gap = 0.0;    // sampled minimum - exact minimum (>= 0 up to rounding)
  double worst_above = 0.0;  // exact - sampled when positive
  int two_minima = 0, per_case[3] = {0, 0, 0}, interior = 0, at_ends = 0;
  for (int i = 0; i < kSampledGeometries; ++i) {
    const Scene sc = random_scene(rng, i);
    const rlfd::LinkEsf<double> exact = link_esf_of<double>(sc);
    const Sampled sampled = sample_segment(sc, kSamples);
    INFO("scene " << i << ", link case " << sc.link_case << ", alpha " << sc.alpha);
    REQUIRE(exact.status == rlfd::EsfStatus::kOk);
    const double gap = sampled.min_value - exact.esf;
    CHECK(std::abs(gap) <= 1e-9);
    CHECK(exact.esf <= sampled.min_value + 1e-13);  // never above the sampled minimum
    // The reported point and its value are consistent with the direct definition.
    CHECK(std::abs(direct_field(sc, exact.s) - exact.esf) <= 1e-12);
    CHECK((exact.point - (sc.a + exact.s * (sc.b - sc.a).normalized())).norm() <= 1e-12);
    worst_gap = std::max(worst_gap, gap);
    worst_above = std::max(worst_above, -gap);
    ++per_case[sc.link_case];
    if (sampled.interior_minima >= 2) ++two_minima;
    const double length = (sc.b - sc.a).norm();
    if (exact.s > 1e-9 && exact.s < length - 1e-9)
      ++interior;
    else
      ++at_ends;
  }
  INFO("worst sampled - exact " << worst_gap << ", worst exact above sampled " << worst_above);
  CHECK(worst_gap <= 1e-9);
  // Coverage: both of the paper's link cases, interior and end-point minima, two local minima.
  CHECK(per_case[0] > 0);
  CHECK(per_case[1] > 0);
  CHECK(interior > kSampledGeometries / 10);
  CHECK(at_ends > kSampledGeometries / 10);
  // Two local minima are rare here (the dedicated test below makes them on purpose); with the
  // reduced sanitizer count there may be none.
  if (kSampledGeometries >= 2000) CHECK(two_minima > 0);
}

TEST_CASE("link ESF: float agrees with the double sampling oracle", "[safety][esf][sampling]") {
  std::mt19937_64 rng(7);
  const int count = kSampledGeometries / 10;
  for (int i = 0; i < count; ++i) {
    const Scene sc = random_scene(rng, i);
    const rlfd::LinkEsf<float> exact = link_esf_of<float>(sc);
    const Sampled sampled = sample_segment(sc, kSamples / 10);
    INFO("scene " << i);
    REQUIRE(exact.status == rlfd::EsfStatus::kOk);
    const double tol = 50.0 * static_cast<double>(std::numeric_limits<float>::epsilon()) *
                       (1.0 + std::abs(sampled.min_value) + (sc.a - sc.o).norm());
    CHECK(static_cast<double>(exact.esf) <= sampled.min_value + tol);
    CHECK(std::abs(static_cast<double>(exact.esf) - sampled.min_value) <= tol + 1e-6);
  }
}

TEST_CASE("link ESF: the paper's two link cases, explicitly", "[safety][esf][cases]") {
  // Case 1 (Eqs. 9–10): the joint turns the link about its own axis; every axis point has the
  // velocity of a. A head-on obstacle: the minimum is at the end nearest the approach.
  {
    Scene sc;
    sc.a = Vec3(0, 0, 0);
    sc.b = Vec3(0, 0, 0.3);
    sc.omega = Vec3(0, 0, 2.0);  // about the link axis: no effect on axis points
    sc.va = Vec3(0, 0, 0);
    sc.o = Vec3(0.2, 0, 0.1);
    sc.vo = Vec3(-1.0, 0, 0);  // approaching along -x
    sc.alpha = 0.05;
    const auto e = link_esf_of<double>(sc);
    const Sampled sampled = sample_segment(sc, kSamples);
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(e.esf - sampled.min_value) <= 1e-9);
    CHECK(std::abs(e.s - sampled.argmin) <= 1e-3);
    CHECK((e.point_velocity - sc.va).norm() <= 1e-15);
    // Perpendicular approach at speed 1: along the foot of the perpendicular the field is
    // h - alpha*1; the minimum over the axis is below the static distance.
    CHECK(e.esf < 0.2 - 0.05 + 1e-12);
  }
  // Case 2 (Eq. 11): the joint turns the link about a perpendicular axis through a; the velocity of
  // an axis point grows linearly with s, so the far end sweeps fastest towards the obstacle.
  {
    Scene sc;
    sc.a = Vec3(0, 0, 0);
    sc.b = Vec3(0, 0, 0.4);
    sc.omega = Vec3(0, 2.5, 0);  // v(s) = omega x (s e_z) = 2.5 s e_x
    sc.va = Vec3(0, 0, 0);
    sc.o = Vec3(0.15, 0, 0.2);  // static obstacle on the +x side, above the middle of the link
    sc.vo = Vec3(0, 0, 0);
    sc.alpha = 0.1;
    const auto e = link_esf_of<double>(sc);
    const Sampled sampled = sample_segment(sc, kSamples);
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(e.esf - sampled.min_value) <= 1e-9);
    CHECK(std::abs(e.s - sampled.argmin) <= 1e-3);
    // The rotation moves the minimiser beyond the foot of the perpendicular (s = 0.2), towards the tip.
    CHECK(e.s > 0.2);
    CHECK(e.esf < 0.15);
    RLFD_CHECK_APPROX(e.point_velocity, Vec3(2.5 * e.s, 0, 0), 1e-14, 0);
  }
}

TEST_CASE("link ESF: two local minima on the segment (fast receding obstacle)", "[safety][esf][sampling]") {
  // A static link on the z axis and an obstacle beside it moving straight away at speed V: along the
  // axis f(t) = rho + alpha h V / rho, which has two minima at rho = sqrt(alpha h V) when that exceeds
  // h (the cubic has three real roots). Sliding the obstacle along the axis makes either one deeper.
  int two = 0;
  for (int k = 0; k <= 40; ++k) {
    Scene sc;
    sc.a = Vec3(0, 0, 0);
    sc.b = Vec3(0, 0, 0.4);
    sc.va = Vec3(0, 0, 0);
    sc.omega = Vec3(0, (k % 3) * 0.4, 0);  // also with a turning link (paper case 2)
    sc.o = Vec3(0.1, 0, 0.1 + 0.005 * k);
    sc.vo = Vec3(2.0, 0, 0.3 * (k % 2));
    sc.alpha = 0.1;
    const auto e = link_esf_of<double>(sc);
    const Sampled sampled = sample_segment(sc, kSamples);
    INFO("offset " << k);
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(e.esf - sampled.min_value) <= 1e-9);
    CHECK(e.esf <= sampled.min_value + 1e-13);
    if (sampled.interior_minima >= 2) ++two;
  }
  CHECK(two >= 20);
}

TEMPLATE_TEST_CASE("point ESF: Eq. (7) against its definition with the angle", "[safety][esf][point]", float, double) {
  using Scalar = TestType;
  using V = Eigen::Matrix<Scalar, 3, 1>;
  std::mt19937_64 rng(11);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p = Vec3::Random(), vp = Vec3::Random(), o = Vec3::Random() * 2.0, vo = Vec3::Random();
    (void)rng;
    const double alpha = 0.03 * (1 + i % 3);
    const double rp = 0.01 * (i % 5);
    const double ro = 0.02 * (i % 4);
    const Vec3 d = p - o;
    const Vec3 v = vo - vp;
    if (d.norm() < rp + ro + 0.05) continue;
    const double phi = std::acos(std::max(-1.0, std::min(1.0, d.dot(v) / (d.norm() * v.norm()))));
    const double expected = d.norm() - rp - ro - alpha * std::cos(phi) * v.norm();
    rlfd::Obstacle<Scalar> obs;
    obs.center = o.cast<Scalar>();
    obs.radius = static_cast<Scalar>(ro);
    obs.velocity = vo.cast<Scalar>();
    const auto e = rlfd::point_esf<Scalar>(p.cast<Scalar>(), vp.cast<Scalar>(), static_cast<Scalar>(rp), obs,
                                           static_cast<Scalar>(alpha));
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(static_cast<double>(e.esf) - expected) <= 20.0 * rlfd::test::default_tolerance<Scalar>());
    CHECK(std::abs(static_cast<double>(e.distance) - (d.norm() - rp - ro)) <=
          20.0 * rlfd::test::default_tolerance<Scalar>());
    // v = 0: the velocity term vanishes.
    const auto e0 = rlfd::point_esf<Scalar>(p.cast<Scalar>(), vo.cast<Scalar>(), static_cast<Scalar>(rp), obs,
                                            static_cast<Scalar>(alpha));
    CHECK(std::abs(static_cast<double>(e0.esf) - (d.norm() - rp - ro)) <=
          20.0 * rlfd::test::default_tolerance<Scalar>());
    (void)V::Zero();
  }
}

TEMPLATE_TEST_CASE("point and link ESF gradients agree with central differences", "[safety][esf][gradient]", float,
                   double) {
  using Scalar = TestType;
  std::mt19937_64 rng(99);
  const double tol = fd_tolerance<Scalar>();
  int checked = 0;
  for (int i = 0; i < 300; ++i) {
    const Scene sc = random_scene(rng, i);
    const auto cap = capsule_of<Scalar>(sc);
    const auto obs = obstacle_of<Scalar>(sc);
    const Scalar alpha = static_cast<Scalar>(sc.alpha);
    const auto e = rlfd::link_esf(cap, obs, alpha);
    REQUIRE(e.status == rlfd::EsfStatus::kOk);

    // Point field at S as a function of S's position (velocities held fixed).
    using V3 = Eigen::Matrix<Scalar, 3, 1>;
    const auto pe = rlfd::point_esf<Scalar>(e.point, e.point_velocity, cap.radius, obs, alpha);
    V3 fd_point, fd_link;
    for (int k = 0; k < 3; ++k) {
      fd_point(k) = rlfd::test::central_derivative<Scalar>(
          [&](Scalar x) {
            const V3 p = e.point + x * V3::Unit(k);
            return rlfd::point_esf<Scalar>(p, e.point_velocity, cap.radius, obs, alpha).esf;
          },
          Scalar(0));
    }
    RLFD_CHECK_APPROX(fd_point, pe.gradient, tol, tol);
    RLFD_CHECK_APPROX(pe.gradient, e.gradient, 10 * rlfd::test::default_tolerance<Scalar>(),
                      10 * rlfd::test::default_tolerance<Scalar>());

    // The link minimum as a function of a rigid translation of the whole link (velocities fixed):
    // by the envelope theorem its gradient is dESF/dx at S. Skip scenes whose two local minima are
    // nearly tied (the minimum is not differentiable there).
    if (sample_segment(sc, 2000).interior_minima >= 2) continue;
    for (int k = 0; k < 3; ++k) {
      fd_link(k) = rlfd::test::central_derivative<Scalar>(
          [&](Scalar x) {
            auto moved = cap;
            moved.a += x * V3::Unit(k);
            moved.b += x * V3::Unit(k);
            return rlfd::link_esf(moved, obs, alpha).esf;
          },
          Scalar(0));
    }
    INFO("scene " << i << " s " << e.s);
    RLFD_CHECK_APPROX(fd_link, e.gradient, tol, tol);

    // Moving S along the gradient raises the field; against it lowers it.
    const Scalar step = static_cast<Scalar>(1e-3);
    auto up = cap, down = cap;
    const Eigen::Matrix<Scalar, 3, 1> g = e.gradient.normalized() * step;
    up.a += g;
    up.b += g;
    down.a -= g;
    down.b -= g;
    CHECK(rlfd::link_esf(up, obs, alpha).esf > e.esf);
    CHECK(rlfd::link_esf(down, obs, alpha).esf < e.esf);
    ++checked;
  }
  CHECK(checked > 200);
}

TEMPLATE_TEST_CASE("link ESF: physical sanity", "[safety][esf][physics]", float, double) {
  using Scalar = TestType;
  using V = Eigen::Matrix<Scalar, 3, 1>;
  const Scalar tol = 20 * rlfd::test::default_tolerance<Scalar>();
  rlfd::MovingCapsule<Scalar> cap;
  cap.a = V(0, 0, 0);
  cap.b = V(0, 0, Scalar(0.5));
  cap.radius = Scalar(0.05);
  rlfd::Obstacle<Scalar> obs;
  obs.radius = Scalar(0.1);
  const Scalar alpha = Scalar(0.05);

  SECTION("static obstacle: distance minus radii") {
    obs.center = V(Scalar(0.3), Scalar(0.4), Scalar(0.2));  // beside the axis: h = 0.5
    auto e = rlfd::link_esf(cap, obs, alpha);
    CHECK(std::abs(e.esf - Scalar(0.35)) <= tol);
    CHECK(std::abs(e.distance - Scalar(0.35)) <= tol);
    CHECK(std::abs(e.s - Scalar(0.2)) <= tol);
    obs.center = V(0, Scalar(0.3), Scalar(0.9));  // beyond the tip: distance to b is 0.5
    e = rlfd::link_esf(cap, obs, alpha);
    CHECK(std::abs(e.esf - Scalar(0.35)) <= tol);
    CHECK(std::abs(e.s - Scalar(0.5)) <= tol);
    obs.center = V(0, Scalar(-0.4), Scalar(-0.3));  // below the base
    e = rlfd::link_esf(cap, obs, alpha);
    CHECK(std::abs(e.esf - Scalar(0.35)) <= tol);
    CHECK(e.s == Scalar(0));
    // The link's own motion with the obstacle static: a point moving away keeps the static value
    // where the motion is perpendicular to the line of sight.
  }
  SECTION("approaching lowers the field, receding raises it") {
    obs.center = V(Scalar(0.4), 0, Scalar(0.25));
    const Scalar still = rlfd::link_esf(cap, obs, alpha).esf;
    obs.velocity = V(Scalar(-0.8), 0, 0);
    const Scalar approaching = rlfd::link_esf(cap, obs, alpha).esf;
    obs.velocity = V(Scalar(0.8), 0, 0);
    const Scalar receding = rlfd::link_esf(cap, obs, alpha).esf;
    CHECK(approaching < still);
    CHECK(receding > still);
    // Head-on at speed 0.8: ESF = distance - alpha * 0.8 at the foot of the perpendicular.
    CHECK(std::abs(approaching - (Scalar(0.25) - alpha * Scalar(0.8))) <= tol);
    // The same relative motion made by the link (translation towards the obstacle).
    obs.velocity = V::Zero();
    cap.velocity_a = V(Scalar(0.8), 0, 0);
    CHECK(std::abs(rlfd::link_esf(cap, obs, alpha).esf - approaching) <= tol);
    // A link turning towards the obstacle lowers the field; turning away raises it.
    cap.velocity_a = V::Zero();
    cap.omega = V(0, Scalar(1.5), 0);  // tip moves towards +x
    CHECK(rlfd::link_esf(cap, obs, alpha).esf < still);
    cap.omega = V(0, Scalar(-1.5), 0);
    CHECK(rlfd::link_esf(cap, obs, alpha).esf > still);
  }
  SECTION("guards: v = 0, zero distance, penetration, bad input") {
    obs.center = V(Scalar(0.2), 0, Scalar(0.1));
    auto e = rlfd::link_esf(cap, obs, alpha);  // every velocity zero
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(e.esf - Scalar(0.05)) <= tol);
    CHECK(std::isfinite(static_cast<double>(e.gradient.norm())));
    // Obstacle overlapping the capsule (centre 0.1 from the axis, radii 0.15): negative, says so.
    obs.center = V(Scalar(0.1), 0, Scalar(0.2));
    obs.velocity = V(Scalar(3), 0, 0);  // moving away fast: the field alone would be positive
    e = rlfd::link_esf(cap, obs, alpha);
    CHECK(e.status == rlfd::EsfStatus::kPenetration);
    CHECK(e.esf < 0);
    CHECK(std::abs(e.distance + Scalar(0.05)) <= tol);
    CHECK(std::isfinite(static_cast<double>(e.gradient.norm())));
    // Obstacle centre on the axis: distance 0 from the axis, no direction.
    obs.center = V(0, 0, Scalar(0.3));
    obs.velocity = V(Scalar(0.5), Scalar(0.1), 0);
    e = rlfd::link_esf(cap, obs, alpha);
    CHECK(e.status == rlfd::EsfStatus::kCoincident);
    CHECK(e.esf == -(cap.radius + obs.radius));
    CHECK(e.gradient == V::Zero());
    CHECK(std::abs(e.s - Scalar(0.3)) <= tol);
    // Point obstacle and zero-radius link touching: ESF 0, not NaN.
    auto thin = cap;
    thin.radius = 0;
    auto point_obstacle = obs;
    point_obstacle.radius = 0;
    e = rlfd::link_esf(thin, point_obstacle, alpha);
    CHECK(e.esf == Scalar(0));
    CHECK(e.status == rlfd::EsfStatus::kCoincident);
    // Bad input: NaN, infinity, negative radius, negative alpha.
    auto bad = cap;
    bad.b.x() = std::numeric_limits<Scalar>::quiet_NaN();
    e = rlfd::link_esf(bad, obs, alpha);
    CHECK(e.status == rlfd::EsfStatus::kInvalidInput);
    CHECK(e.esf == Scalar(0));
    CHECK(e.gradient == V::Zero());
    auto bad_obs = obs;
    bad_obs.velocity.y() = std::numeric_limits<Scalar>::infinity();
    CHECK(rlfd::link_esf(cap, bad_obs, alpha).status == rlfd::EsfStatus::kInvalidInput);
    bad_obs = obs;
    bad_obs.radius = Scalar(-0.1);
    CHECK(rlfd::link_esf(cap, bad_obs, alpha).status == rlfd::EsfStatus::kInvalidInput);
    CHECK(rlfd::link_esf(cap, obs, Scalar(-1)).status == rlfd::EsfStatus::kInvalidInput);
    const auto pe = rlfd::point_esf<Scalar>(V::Zero(), V::Zero(), Scalar(0), bad_obs, alpha);
    CHECK(pe.status == rlfd::EsfStatus::kInvalidInput);
    CHECK(pe.esf == Scalar(0));
    // Point field: coincident centres and an overlapping point sphere.
    obs.center = V(Scalar(0.1), Scalar(0.2), Scalar(0.3));
    obs.velocity = V(Scalar(1), 0, 0);
    const auto same = rlfd::point_esf<Scalar>(obs.center, V::Zero(), Scalar(0.02), obs, alpha);
    CHECK(same.status == rlfd::EsfStatus::kCoincident);
    CHECK(same.esf == -(Scalar(0.02) + obs.radius));
    CHECK(same.gradient == V::Zero());
    const V near_point = obs.center + V(Scalar(0.05), 0, 0);
    const auto overlap = rlfd::point_esf<Scalar>(near_point, V::Zero(), Scalar(0.02), obs, alpha);
    CHECK(overlap.status == rlfd::EsfStatus::kPenetration);
    CHECK(overlap.esf < 0);
    CHECK(std::abs(overlap.distance - Scalar(-0.07)) <= tol);
  }
  SECTION("degenerate segment is the point field") {
    auto dot = cap;
    dot.b = dot.a;
    dot.velocity_a = V(Scalar(0.1), Scalar(-0.2), Scalar(0.3));
    obs.center = V(Scalar(0.3), Scalar(0.1), Scalar(-0.2));
    obs.velocity = V(Scalar(-0.5), 0, Scalar(0.2));
    const auto e = rlfd::link_esf(dot, obs, alpha);
    const auto pe = rlfd::point_esf<Scalar>(dot.a, dot.velocity_a, dot.radius, obs, alpha);
    CHECK(e.status == rlfd::EsfStatus::kOk);
    CHECK(std::abs(e.esf - pe.esf) <= tol);
    RLFD_CHECK_APPROX(e.gradient, pe.gradient, tol, tol);
  }
}

TEMPLATE_TEST_CASE("link ESF is invariant to a rigid motion of the whole scene", "[safety][esf][invariance]", float,
                   double) {
  using Scalar = TestType;
  std::mt19937_64 rng(4242);
  const Scalar tol = 200 * rlfd::test::default_tolerance<Scalar>();
  for (int i = 0; i < 200; ++i) {
    const Scene sc = random_scene(rng, i);
    const Eigen::Matrix3d R = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
    const Vec3 t = Vec3::Random() * 3.0;
    Scene moved = sc;
    moved.a = R * sc.a + t;
    moved.b = R * sc.b + t;
    moved.o = R * sc.o + t;
    moved.va = R * sc.va;
    moved.vo = R * sc.vo;
    moved.omega = R * sc.omega;
    const auto e = link_esf_of<Scalar>(sc);
    const auto f = link_esf_of<Scalar>(moved);
    INFO("scene " << i);
    CHECK(std::abs(e.esf - f.esf) <= tol * (1 + std::abs(e.esf)));
    if (sample_segment(sc, 2000).interior_minima >= 2) continue;  // argmin may jump between ties
    RLFD_CHECK_APPROX(f.point, (R.cast<Scalar>() * e.point + t.cast<Scalar>()).eval(), 20 * tol, 20 * tol);
    RLFD_CHECK_APPROX(f.gradient, (R.cast<Scalar>() * e.gradient).eval(), 20 * tol, 20 * tol);
  }
  // A common velocity added to the whole scene (no rotation) changes nothing: only relative motion counts.
  for (int i = 0; i < 100; ++i) {
    Scene sc = random_scene(rng, i);
    sc.omega.setZero();
    const auto e = link_esf_of<Scalar>(sc);
    const Vec3 drift = Vec3::Random();
    sc.va += drift;
    sc.vo += drift;
    const auto f = link_esf_of<Scalar>(sc);
    CHECK(std::abs(e.esf - f.esf) <= tol * (1 + std::abs(e.esf)));
  }
}

TEMPLATE_TEST_CASE("point and link ESF allocate nothing", "[safety][esf][no_alloc]", float, double) {
  using Scalar = TestType;
  std::mt19937_64 rng(5);
  const Scene sc = random_scene(rng, 2);
  const auto cap = capsule_of<Scalar>(sc);
  const auto obs = obstacle_of<Scalar>(sc);
  const Scalar alpha = static_cast<Scalar>(sc.alpha);
  Scalar sum = 0;
  RLFD_REQUIRE_NO_ALLOC {
    for (int i = 0; i < 10; ++i) {
      sum += rlfd::link_esf(cap, obs, alpha).esf;
      sum += rlfd::point_esf<Scalar>(cap.a, cap.velocity_a, cap.radius, obs, alpha).esf;
    }
  }
  CHECK(std::isfinite(static_cast<double>(sum)));
  static_assert(noexcept(rlfd::link_esf(cap, obs, alpha)), "link_esf must be noexcept");
}

TEST_CASE("link ESF with an autodiff scalar: d ESF / d obstacle centre = -dESF/dx", "[safety][esf][autodiff]") {
  // The generic code must compile for an expression-template scalar; forward-mode derivatives of
  // the exact minimum with respect to the obstacle centre are then an independent check of the
  // analytic gradient (envelope theorem: moving the obstacle by d equals moving the link by -d).
  using AD = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  using V = Eigen::Matrix<AD, 3, 1>;
  std::mt19937_64 rng(8);
  int checked = 0;
  for (int i = 0; i < 100; ++i) {
    const Scene sc = random_scene(rng, i);
    if (sample_segment(sc, 2000).interior_minima >= 2) continue;
    rlfd::MovingCapsule<AD> cap;
    cap.a = sc.a.cast<AD>();
    cap.b = sc.b.cast<AD>();
    cap.radius = AD(sc.link_radius);
    cap.velocity_a = sc.va.cast<AD>();
    cap.omega = sc.omega.cast<AD>();
    rlfd::Obstacle<AD> obs;
    obs.center = V(AD(sc.o.x(), 3, 0), AD(sc.o.y(), 3, 1), AD(sc.o.z(), 3, 2));
    obs.radius = AD(sc.obstacle_radius);
    obs.velocity = sc.vo.cast<AD>();
    const auto e = rlfd::link_esf(cap, obs, AD(sc.alpha));
    REQUIRE(e.status == rlfd::EsfStatus::kOk);
    const auto plain = link_esf_of<double>(sc);
    CHECK(std::abs(e.esf.value() - plain.esf) <= 1e-14);
    const Eigen::Vector3d grad(e.gradient(0).value(), e.gradient(1).value(), e.gradient(2).value());
    RLFD_CHECK_APPROX(grad, plain.gradient, 1e-14, 1e-12);
    RLFD_CHECK_APPROX(Eigen::Vector3d(e.esf.derivatives()), (-plain.gradient).eval(), 1e-9, 1e-8);
    ++checked;
  }
  CHECK(checked > 80);
}
