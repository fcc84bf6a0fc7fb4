// Tests of safety/esf_batch.hpp: the link ESF of many pairs in SIMD lanes. Oracles: the scalar
// kernel link_esf() (itself checked against dense sampling in esf.test.cpp) to tolerances derived
// from the scalar type (the batched kernel computes the same exact minimum by a different route:
// one certified root, h^2 from a cross product, a shared division), and directly: dense sampling of
// the segment, refined around its best sample (never above the batched minimum by more than
// rounding, the minimum attained at the returned point, within 1e-9 of the sampled minimum).
// Scenes: thousands of seeded geometries, the paper's two link cases, and degenerate lanes mixed
// into full batches (v = 0, obstacle centre on the axis, obstacle inside the capsule, a = b, NaN,
// negative radius, a fast receding obstacle with two interior minima). The lane interface
// (link_esf_batch_lanes, esf_batch_store) is tested on its own too.
#include "rlfd/safety/esf_batch.hpp"

#include "support/no_alloc.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
#define RLFD_BATCH_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RLFD_BATCH_TEST_SANITIZED 1
#endif
#endif

namespace {

template <typename Scalar>
using V3 = Eigen::Matrix<Scalar, 3, 1>;

/// A random pair at link scale; `kind` selects the paper's case 1 (omega along the axis), case 2
/// (omega perpendicular), a general motion, or a degenerate lane.
template <typename Scalar>
void random_pair(std::mt19937_64& rng, int kind, rlfd::MovingCapsule<Scalar>& cap, rlfd::Obstacle<Scalar>& obs) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  const auto vec = [&](double scale) { return V3<double>(scale * u(rng), scale * u(rng), scale * u(rng)); };
  const V3<double> a = vec(0.5);
  const V3<double> dir = V3<double>(n(rng), n(rng), n(rng)).normalized();
  const double length = 0.05 + 0.35 * (0.5 + 0.5 * u(rng));
  V3<double> b = a + length * dir;
  V3<double> omega = vec(3.0);
  if (kind % 8 == 0) omega = (2.0 * u(rng)) * dir;                   // case 1: omega parallel to u
  if (kind % 8 == 1) omega = (2.0 * u(rng)) * dir.unitOrthogonal();  // case 2: omega perpendicular to u
  V3<double> va = vec(0.8), vo = vec(0.8);
  V3<double> o = 0.5 * (a + b) + vec(0.3);
  double ro = 0.06 * (0.5 + 0.5 * u(rng));
  const double lr = 0.02 + 0.04 * (0.5 + 0.5 * u(rng));
  switch (kind % 16) {
    case 2:  // everything static
      omega.setZero(), va.setZero(), vo.setZero();
      break;
    case 3:  // obstacle centre exactly on the axis segment
      o = a + (0.5 + 0.4 * u(rng)) * (b - a);
      break;
    case 4:  // obstacle inside the capsule (penetration)
      o = a + (0.5 + 0.5 * u(rng)) * (b - a) + 0.5 * lr * dir.unitOrthogonal();
      break;
    case 5:  // degenerate segment a = b
      b = a;
      break;
    case 6:  // fast receding obstacle: two interior local minima are possible
      vo = 6.0 * (o - 0.5 * (a + b)).normalized() + vec(0.5);
      break;
    case 7:  // very close, fast approach
      o = a + (0.5 + 0.5 * u(rng)) * (b - a) + (lr + ro + 0.002) * dir.unitOrthogonal();
      vo = -3.0 * dir.unitOrthogonal();
      break;
    default: break;
  }
  cap.a = a.cast<Scalar>();
  cap.b = b.cast<Scalar>();
  cap.radius = static_cast<Scalar>(lr);
  cap.velocity_a = va.cast<Scalar>();
  cap.omega = omega.cast<Scalar>();
  obs.center = o.cast<Scalar>();
  obs.radius = static_cast<Scalar>(ro);
  obs.velocity = vo.cast<Scalar>();
  if (kind % 61 == 9) obs.radius = Scalar(-0.1);                                   // invalid: negative radius
  if (kind % 67 == 10) obs.center.x() = std::numeric_limits<Scalar>::quiet_NaN();  // invalid: NaN
}

/// The point field of `cap` at arc length s against `obs`, from its definition (3-D vectors in
/// double, no axis coordinates), radii subtracted.
template <typename Scalar>
double point_field(const rlfd::MovingCapsule<Scalar>& cap, const rlfd::Obstacle<Scalar>& obs, double alpha, double s) {
  const V3<double> a = cap.a.template cast<double>(), b = cap.b.template cast<double>();
  const double length = (b - a).norm();
  const V3<double> u = (b - a) / length;
  const V3<double> p = a + s * u;
  const V3<double> vp = cap.velocity_a.template cast<double>() + cap.omega.template cast<double>().cross(s * u);
  const V3<double> r = p - obs.center.template cast<double>();
  const V3<double> v = obs.velocity.template cast<double>() - vp;
  return r.norm() - double(cap.radius + obs.radius) - alpha * r.dot(v) / r.norm();
}

/// Tolerances of the batched kernel against the scalar kernel, both in Scalar, scene scale ~1 m
/// (coordinates <= 1, lengths <= 0.4, alpha |v| <= 0.3):
/// - esf, distance: kF = 256 eps (1 + scale). Both kernels evaluate f at the exact minimiser to
///   rounding: rho = sqrt(t^2 + h^2) and 1/rho from one shared division (a few ulps each), h^2 from
///   |r0 x u|^2 instead of |r0 - sigma u|^2 (a few ulps of |r0|^2, i.e. ~eps |r0| in rho), the
///   root certified to (32 + 8) eps |t| (its error enters f only to second order at an interior
///   minimum, and not at all at an end point). The sum is a few dozen eps; 256 leaves room for
///   FMA contraction differences between the kernels (-march=native).
/// - s and the point: kS = 1024 eps (1 + L) where the minimum is sharp (the root certificate,
///   40 eps |t|, plus the scalar iteration's own stop, ~eps, propagated through rounding of the
///   cubic's coefficients). Where the minimum is flat (f'' ~ 0, e.g. a static obstacle whose foot
///   lies at an end, or a tie between two end points) s is ill-conditioned: any s with
///   f(s) <= min + kF is a minimiser to rounding; there a difference up to 64 sqrt(eps) (1 + L)
///   is accepted when the oracle field at both points agrees to 2 kF.
/// - point velocity: |c| |ds| + kS; gradient: its own rounding, 1024 eps (1 + |g|) (1 + 1/rho),
///   plus its change along s, |dg/ds| <= 2 (1 + alpha |v| / rho) / rho, times |ds|.
template <typename Scalar>
struct Tolerances {
  static constexpr double eps = std::numeric_limits<Scalar>::epsilon();
  static constexpr double kF = 256 * eps * 2;
  static double s_sharp(double length) { return 1024 * eps * (1 + length); }
  static double s_flat(double length) { return 64 * std::sqrt(eps) * (1 + length); }
};

/// Counts of the comparison (how many lanes needed the flat-minimum allowance).
struct CompareStats {
  int compared = 0;
  int flat = 0;
};

template <typename Scalar>
void check_close(const rlfd::LinkEsf<Scalar>& batch, const rlfd::LinkEsf<Scalar>& scalar,
                 const rlfd::MovingCapsule<Scalar>& cap, const rlfd::Obstacle<Scalar>& obs, Scalar alpha,
                 CompareStats& stats) {
  using T = Tolerances<Scalar>;
  REQUIRE(batch.status == scalar.status);
  ++stats.compared;
  if (scalar.status == rlfd::EsfStatus::kInvalidInput || scalar.status == rlfd::EsfStatus::kCoincident) {
    // Such lanes are always special: the scalar kernel's own answer.
    CHECK(batch.esf == scalar.esf);
    CHECK(batch.s == scalar.s);
    CHECK(batch.gradient == scalar.gradient);
    return;
  }
  const double length = double((cap.b - cap.a).norm());
  CHECK(std::abs(double(batch.esf) - double(scalar.esf)) <= T::kF);
  CHECK(std::abs(double(batch.distance) - double(scalar.distance)) <= T::kF);
  const double ds = std::abs(double(batch.s) - double(scalar.s));
  if (ds > T::s_sharp(length)) {
    // A flat minimum: both points are minimisers of the oracle field to rounding.
    ++stats.flat;
    CHECK(ds <= T::s_flat(length));
    const double fb = point_field(cap, obs, double(alpha), double(batch.s));
    const double fs = point_field(cap, obs, double(alpha), double(scalar.s));
    CHECK(std::abs(fb - fs) <= 2 * T::kF);
  }
  const double ds_eff = std::max(ds, T::s_sharp(length));
  CHECK(double((batch.point - scalar.point).norm()) <= ds_eff + T::s_sharp(length));
  const rlfd::CapsuleAxis<Scalar> axis = rlfd::prepare_capsule(cap);
  CHECK(double((batch.point_velocity - scalar.point_velocity).norm()) <=
        double(axis.c.norm()) * ds_eff + T::s_sharp(length));
  const double rho = std::max(double(scalar.distance + cap.radius + obs.radius), 1e-3);
  const double v = double((obs.velocity - scalar.point_velocity).norm());
  const double g_tol = 1024 * T::eps * (1 + double(scalar.gradient.norm())) * (1 + 1 / rho) +
                       2 * (1 + double(alpha) * v / rho) / rho * ds_eff;
  CHECK(double((batch.gradient - scalar.gradient).norm()) <= g_tol);
}

template <typename Scalar>
struct Scene {
  std::vector<rlfd::MovingCapsule<Scalar>> caps;
  std::vector<rlfd::CapsuleAxis<Scalar>> axes;
  std::vector<rlfd::Obstacle<Scalar>> obstacles;
};

template <typename Scalar>
Scene<Scalar> make_scene(std::uint64_t seed, int count, int (*kind)(int)) {
  std::mt19937_64 rng(seed);
  Scene<Scalar> scene;
  scene.caps.resize(static_cast<std::size_t>(count));
  scene.axes.resize(static_cast<std::size_t>(count));
  scene.obstacles.resize(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    random_pair(rng, kind(i), scene.caps[k], scene.obstacles[k]);
    scene.axes[k] = rlfd::prepare_capsule(scene.caps[k]);
  }
  return scene;
}

/// Lanes [base, base + N) of a scene as the lane interface's structure of arrays.
template <typename Scalar>
void to_lanes(const Scene<Scalar>& scene, int base, rlfd::detail::EsfBatchCapsules<Scalar>& c,
              rlfd::detail::EsfBatchObstacles<Scalar>& o) {
  using L = rlfd::detail::EsfLanes<Scalar>;
  const auto cap = [&](int l) -> const rlfd::CapsuleAxis<Scalar>& {
    return scene.axes[static_cast<std::size_t>(base + l)];
  };
  const auto obs = [&](int l) -> const rlfd::Obstacle<Scalar>& {
    return scene.obstacles[static_cast<std::size_t>(base + l)];
  };
  const auto lanes3 = [](const auto& field) {
    return rlfd::detail::LaneVector3<Scalar>{L::gather([&](int l) { return field(l).x(); }),
                                             L::gather([&](int l) { return field(l).y(); }),
                                             L::gather([&](int l) { return field(l).z(); })};
  };
  c.a = lanes3([&](int l) { return cap(l).a; });
  c.u = lanes3([&](int l) { return cap(l).u; });
  c.c = lanes3([&](int l) { return cap(l).c; });
  c.velocity_a = lanes3([&](int l) { return cap(l).velocity_a; });
  c.length = L::gather([&](int l) { return cap(l).length; });
  c.radius = L::gather([&](int l) { return cap(l).radius; });
  c.valid = L::gather_mask([&](int l) { return cap(l).valid; });
  o.center = lanes3([&](int l) { return obs(l).center; });
  o.velocity = lanes3([&](int l) { return obs(l).velocity; });
  o.radius = L::gather([&](int l) { return obs(l).radius; });
}

/// The same bits in every field (NaNs included).
template <typename Scalar>
bool same_bits(const rlfd::LinkEsf<Scalar>& x, const rlfd::LinkEsf<Scalar>& y) {
  const auto fields = [](const rlfd::LinkEsf<Scalar>& e) {
    return std::array<Scalar, 12>{e.esf,
                                  e.s,
                                  e.point.x(),
                                  e.point.y(),
                                  e.point.z(),
                                  e.point_velocity.x(),
                                  e.point_velocity.y(),
                                  e.point_velocity.z(),
                                  e.gradient.x(),
                                  e.gradient.y(),
                                  e.gradient.z(),
                                  e.distance};
  };
  const auto fx = fields(x), fy = fields(y);
  return x.status == y.status && std::memcmp(fx.data(), fy.data(), sizeof(Scalar) * fx.size()) == 0;
}

}  // namespace

TEMPLATE_TEST_CASE("link_esf_batch: the same bits for a pair whatever the count and offset",
                   "[safety][esf][batch][bits]", float, double) {
  // Each pair's result must not depend on where it falls in the batches (whole batches, the padded
  // last batch) nor on its neighbours; the lanes the scalar kernel handles (coincident, invalid
  // input) are its own result, bit for bit.
  using Scalar = TestType;
  constexpr int kCount = 1024 + 3 + 1;
  const auto scene = make_scene<Scalar>(77, kCount, [](int i) { return i * 5; });  // every kind, mixed
  const Scalar alpha = Scalar(0.03);
  std::vector<rlfd::LinkEsf<Scalar>> all(kCount);
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), kCount, alpha, all.data());
  int scalar_lanes = 0;
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (all[k].status != rlfd::EsfStatus::kCoincident && all[k].status != rlfd::EsfStatus::kInvalidInput) continue;
    ++scalar_lanes;
    rlfd::LinkEsf<Scalar> scalar;
    rlfd::detail::link_esf_into(scene.axes[k], scene.obstacles[k], alpha, scalar);
    CHECK(same_bits(all[k], scalar));
  }
  CHECK(scalar_lanes > 50);
  for (const int count : {0, 1, 3, 5, 8, 17, 1024 + 3}) {
    for (const int offset : {0, 1}) {
      INFO("count " << count << " offset " << offset);
      std::vector<rlfd::LinkEsf<Scalar>> out(static_cast<std::size_t>(count) + 1);
      out.back() = all.back();
      rlfd::link_esf_batch(scene.axes.data() + offset, scene.obstacles.data() + offset, count, alpha, out.data());
      int mismatches = 0;
      for (int i = 0; i < count; ++i)
        mismatches += !same_bits(out[static_cast<std::size_t>(i)], all[static_cast<std::size_t>(i + offset)]);
      CHECK(mismatches == 0);
      CHECK(same_bits(out.back(), all.back()));  // nothing written past out[count - 1]
    }
  }
}

TEMPLATE_TEST_CASE("batched link ESF agrees with the scalar kernel on thousands of seeded pairs",
                   "[safety][esf][batch]", float, double) {
  using Scalar = TestType;
  constexpr int kCount = 6007;  // not a multiple of the lane count: the last batch is padded
  const auto scene = make_scene<Scalar>(4242, kCount, [](int i) { return i; });
  const Scalar alpha = Scalar(0.03);
  std::vector<rlfd::LinkEsf<Scalar>> batch(kCount);
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), kCount, alpha, batch.data());
  int penetrating = 0, coincident = 0, invalid = 0;
  CompareStats stats;
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    INFO("pair " << i << " kind " << i % 16);
    const auto scalar = rlfd::link_esf(scene.caps[k], scene.obstacles[k], alpha);
    check_close(batch[k], scalar, scene.caps[k], scene.obstacles[k], alpha, stats);
    penetrating += scalar.status == rlfd::EsfStatus::kPenetration;
    coincident += scalar.status == rlfd::EsfStatus::kCoincident;
    invalid += scalar.status == rlfd::EsfStatus::kInvalidInput;
  }
  // The degenerate lanes are exercised; flat minima are the exception.
  CHECK(penetrating > 300);
  CHECK(coincident > 300);
  CHECK(invalid > 150);
  CHECK(stats.flat * 50 < stats.compared);
  // A shorter list than one batch, and count <= 0.
  std::vector<rlfd::LinkEsf<Scalar>> few(3);
  rlfd::link_esf_batch(scene.axes.data() + 11, scene.obstacles.data() + 11, 3, alpha, few.data());
  for (std::size_t i = 0; i < 3; ++i)
    check_close(few[i], rlfd::link_esf(scene.caps[11 + i], scene.obstacles[11 + i], alpha), scene.caps[11 + i],
                scene.obstacles[11 + i], alpha, stats);
  const rlfd::LinkEsf<Scalar> kept = few[0];
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), 0, alpha, few.data());
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), -2, alpha, few.data());
  CHECK(few[0].esf == kept.esf);  // untouched
  CHECK(few[0].gradient == kept.gradient);
}

TEMPLATE_TEST_CASE("the paper's two link cases in the batched kernel", "[safety][esf][batch][paper]", float, double) {
  using Scalar = TestType;
  // Case 1 (omega along the axis: the velocity does not change along it, Eqs. (9)-(10)) and case 2
  // (omega perpendicular: it grows linearly, Eq. (11)), every lane a plain pair.
  const auto scene = make_scene<Scalar>(99, 2000, [](int i) { return (i % 2) * 17 + 16; });  // kinds 0 and 1 mod 8
  const Scalar alpha = Scalar(0.05);
  std::vector<rlfd::LinkEsf<Scalar>> batch(scene.axes.size());
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), static_cast<int>(scene.axes.size()), alpha,
                       batch.data());
  CompareStats stats;
  int case1 = 0, case2 = 0;
  for (std::size_t i = 0; i < scene.axes.size(); ++i) {
    INFO("pair " << i);
    const auto& c = scene.axes[i];
    check_close(batch[i], rlfd::link_esf(scene.caps[i], scene.obstacles[i], alpha), scene.caps[i], scene.obstacles[i],
                alpha, stats);
    case1 += c.c.norm() < Scalar(1e-4);
    case2 += c.c.norm() >= Scalar(1e-4);
  }
  CHECK(case1 > 500);
  CHECK(case2 > 500);
}

TEST_CASE("batched link ESF against dense sampling (double)", "[safety][esf][batch][sampling]") {
  using Scalar = double;
#ifdef RLFD_BATCH_TEST_SANITIZED
  constexpr int kCount = 200;
#else
  constexpr int kCount = 600;
#endif
  constexpr int kSamples = 10000;
  // Cases 1, 2, static, general, close approach, and fast receding obstacles (two minima).
  const auto scene = make_scene<Scalar>(77, kCount, [](int i) { return i % 2 == 0 ? i % 8 : 6; });
  const Scalar alpha = 0.05;
  std::vector<rlfd::LinkEsf<Scalar>> batch(kCount);
  rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), kCount, alpha, batch.data());
  int checked = 0;
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& cap = scene.caps[k];
    const auto& obs = scene.obstacles[k];
    const auto& e = batch[k];
    if (e.status != rlfd::EsfStatus::kOk) continue;
    INFO("pair " << i);
    const double length = (cap.b - cap.a).norm();
    const auto field = [&](double s) { return point_field(cap, obs, alpha, s); };
    // Dense sampling, then a second dense sampling of the two cells around the best sample.
    double best = std::numeric_limits<double>::infinity();
    int m_best = 0;
    for (int m = 0; m <= kSamples; ++m) {
      const double f = field(length * m / kSamples);
      if (f < best) best = f, m_best = m;
    }
    const double lo = length * std::max(m_best - 1, 0) / kSamples,
                 hi = length * std::min(m_best + 1, kSamples) / kSamples;
    for (int m = 0; m <= kSamples; ++m) best = std::min(best, field(lo + (hi - lo) * m / kSamples));
    // A true minimum: never above the samples, attained at s, and within 1e-9 of the sampled minimum.
    CHECK(e.esf <= best + 1e-12);
    CHECK(std::abs(field(e.s) - e.esf) <= 1e-12);
    CHECK(e.esf >= best - 1e-9);
    ++checked;
  }
  CHECK(checked > kCount / 2);
}

TEMPLATE_TEST_CASE("the lane interface: link_esf_batch_lanes and esf_batch_store", "[safety][esf][batch][lanes]", float,
                   double) {
  using Scalar = TestType;
  using L = rlfd::detail::EsfLanes<Scalar>;
  constexpr int kBatches = 300;
  const auto scene = make_scene<Scalar>(31, kBatches * L::kN, [](int i) { return i * 7; });
  const Scalar alpha = Scalar(0.03);
  CompareStats stats;
  int plain = 0, plain_special = 0, fast = 0, must_be_special = 0;
  for (int b = 0; b < kBatches; ++b) {
    rlfd::detail::EsfBatchCapsules<Scalar> c;
    rlfd::detail::EsfBatchObstacles<Scalar> o;
    to_lanes(scene, b * L::kN, c, o);
    rlfd::detail::EsfBatchResult<Scalar> r;
    rlfd::detail::link_esf_batch_lanes<Scalar>(c, o, alpha, r);
    for (int l = 0; l < L::kN; ++l) {
      const auto i = static_cast<std::size_t>(b * L::kN + l);
      INFO("pair " << i);
      const auto scalar = rlfd::link_esf(scene.caps[i], scene.obstacles[i], alpha);
      const bool is_special = L::get(r.special, l);
      if (scalar.status == rlfd::EsfStatus::kInvalidInput || scalar.status == rlfd::EsfStatus::kCoincident) {
        ++must_be_special;
        CHECK(is_special);
        continue;
      }
      const int kind = static_cast<int>(i * 7) % 16;
      if (kind != 4 && kind != 5 && kind != 6) plain += 1, plain_special += is_special;
      if (is_special) continue;
      ++fast;
      rlfd::LinkEsf<Scalar> out;
      out.esf = out.s = out.distance = std::numeric_limits<Scalar>::quiet_NaN();
      out.point.setConstant(std::numeric_limits<Scalar>::quiet_NaN());
      out.point_velocity = out.gradient = out.point;
      out.status = rlfd::EsfStatus::kInvalidInput;
      rlfd::detail::esf_batch_store<Scalar>(r, l, out);  // every field written
      CHECK(L::get(r.penetration, l) == (L::get(r.distance, l) < Scalar(0)));
      check_close(out, scalar, scene.caps[i], scene.obstacles[i], alpha, stats);
    }
  }
  CHECK(must_be_special * 40 > kBatches * L::kN);
  // The fast path serves nearly every plain lane (measured: ~2 % special on these pairs). Lanes
  // with p <= 0 (kind 6, a fast receding obstacle), degenerate segments (kind 5) and most
  // penetrating lanes of kind 4 (centre within a centimetre of the axis line, kappa = Q^2/p^3 >> 1:
  // not certified after three Newton steps) are special by design.
  CHECK(fast > kBatches * L::kN / 2);
  CHECK(plain_special * 20 < plain);
}

TEMPLATE_TEST_CASE("batched link ESF allocates nothing", "[safety][esf][batch][no_alloc]", float, double) {
  using Scalar = TestType;
  auto scene = make_scene<Scalar>(3, 37, [](int i) { return i; });
  std::vector<rlfd::LinkEsf<Scalar>> out(37);
  Scalar sum = 0;
  RLFD_REQUIRE_NO_ALLOC {
    for (int rep = 0; rep < 5; ++rep) {
      rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), 37, Scalar(0.03), out.data());
      sum += out[static_cast<std::size_t>(rep)].esf;
    }
  }
  CHECK(std::isfinite(static_cast<double>(sum)));
  static_assert(noexcept(rlfd::link_esf_batch(scene.axes.data(), scene.obstacles.data(), 37, Scalar(0.03), out.data())),
                "link_esf_batch must be noexcept");
  using L = rlfd::detail::EsfLanes<Scalar>;
  static_assert(noexcept(rlfd::detail::link_esf_batch_lanes<Scalar>(
                    std::declval<const rlfd::detail::EsfBatchCapsules<Scalar>&>(),
                    std::declval<const rlfd::detail::EsfBatchObstacles<Scalar>&>(), Scalar(0),
                    std::declval<rlfd::detail::EsfBatchResult<Scalar>&>())),
                "link_esf_batch_lanes must be noexcept");
  static_assert(L::kN >= 1, "lanes");
}
