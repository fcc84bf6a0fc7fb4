// Tests of safety/esf_batch.hpp: the link ESF of many pairs in SIMD lanes. Oracles: the scalar
// kernel link_esf() (already checked against dense sampling in esf.test.cpp) — bit for bit when
// the compiler fuses no multiply-adds, else to a few ulps —, and directly: dense sampling of the
// segment (no sample below the batched minimum, the minimum attained at the returned point).
// Scenes: thousands of seeded geometries, the paper's two link cases, and degenerate lanes mixed
// into full batches (v = 0, obstacle centre on the axis, obstacle inside the capsule, a = b, NaN,
// negative radius, two interior minima).
#include "rlfd/safety/esf_batch.hpp"

#include "support/approx.hpp"
#include "support/no_alloc.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#if defined(__SANITIZE_ADDRESS__)
#define RLFD_BATCH_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RLFD_BATCH_TEST_SANITIZED 1
#endif
#endif

#if defined(__FMA__) || defined(__ARM_FEATURE_FMA) || defined(__FP_FAST_FMA)
#define RLFD_BATCH_TEST_MAY_FUSE 1  // a*b+c may be contracted differently in the two kernels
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
  if (kind % 8 == 0) omega = (2.0 * u(rng)) * dir;                // case 1: omega parallel to u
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
    default:
      break;
  }
  cap.a = a.cast<Scalar>();
  cap.b = b.cast<Scalar>();
  cap.radius = static_cast<Scalar>(lr);
  cap.velocity_a = va.cast<Scalar>();
  cap.omega = omega.cast<Scalar>();
  obs.center = o.cast<Scalar>();
  obs.radius = static_cast<Scalar>(ro);
  obs.velocity = vo.cast<Scalar>();
  if (kind % 61 == 9) obs.radius = Scalar(-0.1);                                  // invalid: negative radius
  if (kind % 67 == 10) obs.center.x() = std::numeric_limits<Scalar>::quiet_NaN();  // invalid: NaN
}

/// |x - y| within a few ulps of the scale (only used when the compiler may fuse multiply-adds).
template <typename Scalar>
bool close(Scalar x, Scalar y, Scalar scale) {
  return std::abs(x - y) <= Scalar(64) * std::numeric_limits<Scalar>::epsilon() * (Scalar(1) + scale);
}

template <typename Scalar>
void check_same(const rlfd::LinkEsf<Scalar>& batch, const rlfd::LinkEsf<Scalar>& scalar) {
  CHECK(batch.status == scalar.status);
#ifdef RLFD_BATCH_TEST_MAY_FUSE
  CHECK(close(batch.esf, scalar.esf, Scalar(1)));
  CHECK(close(batch.distance, scalar.distance, Scalar(1)));
  CHECK(close(batch.s, scalar.s, Scalar(100)));  // s is ill-conditioned at a flat minimum
  CHECK((batch.gradient - scalar.gradient).norm() <= Scalar(1e3) * std::numeric_limits<Scalar>::epsilon() *
                                                         (Scalar(1) + scalar.gradient.norm()));
#else
  // The same floating-point operations in the same order: identical bits.
  CHECK(std::memcmp(&batch.esf, &scalar.esf, sizeof(Scalar)) == 0);
  CHECK(std::memcmp(&batch.distance, &scalar.distance, sizeof(Scalar)) == 0);
  CHECK(std::memcmp(&batch.s, &scalar.s, sizeof(Scalar)) == 0);
  CHECK(batch.point == scalar.point);
  CHECK(batch.point_velocity == scalar.point_velocity);
  CHECK(batch.gradient == scalar.gradient);
#endif
}

}  // namespace

TEMPLATE_TEST_CASE("batched link ESF equals the scalar kernel on thousands of seeded pairs", "[safety][esf][batch]",
                   float, double) {
  using Scalar = TestType;
  std::mt19937_64 rng(4242);
  constexpr int kCount = 6007;  // not a multiple of the lane count: the last batch is padded
  std::vector<rlfd::MovingCapsule<Scalar>> caps(kCount);
  std::vector<rlfd::CapsuleAxis<Scalar>> axes(kCount);
  std::vector<rlfd::Obstacle<Scalar>> obstacles(kCount);
  for (int i = 0; i < kCount; ++i) {
    random_pair(rng, i, caps[static_cast<std::size_t>(i)], obstacles[static_cast<std::size_t>(i)]);
    axes[static_cast<std::size_t>(i)] = rlfd::prepare_capsule(caps[static_cast<std::size_t>(i)]);
  }
  const Scalar alpha = Scalar(0.03);
  std::vector<rlfd::LinkEsf<Scalar>> batch(kCount);
  rlfd::link_esf_batch(axes.data(), obstacles.data(), kCount, alpha, batch.data());
  int penetrating = 0, coincident = 0, invalid = 0;
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    INFO("pair " << i << " kind " << i % 16);
    const auto scalar = rlfd::link_esf(caps[k], obstacles[k], alpha);
    check_same(batch[k], scalar);
    penetrating += scalar.status == rlfd::EsfStatus::kPenetration;
    coincident += scalar.status == rlfd::EsfStatus::kCoincident;
    invalid += scalar.status == rlfd::EsfStatus::kInvalidInput;
  }
  // The degenerate lanes are exercised.
  CHECK(penetrating > 300);
  CHECK(coincident > 300);
  CHECK(invalid > 150);
  // A shorter list than one batch, and count <= 0.
  std::vector<rlfd::LinkEsf<Scalar>> few(3);
  rlfd::link_esf_batch(axes.data() + 11, obstacles.data() + 11, 3, alpha, few.data());
  for (std::size_t i = 0; i < 3; ++i) check_same(few[i], rlfd::link_esf(caps[11 + i], obstacles[11 + i], alpha));
  rlfd::link_esf_batch(axes.data(), obstacles.data(), 0, alpha, few.data());
  rlfd::link_esf_batch(axes.data(), obstacles.data(), -2, alpha, few.data());
  check_same(few[0], rlfd::link_esf(caps[11], obstacles[11], alpha));  // untouched
}

TEST_CASE("batched link ESF against dense sampling (double)", "[safety][esf][batch][sampling]") {
  using Scalar = double;
  std::mt19937_64 rng(77);
#ifdef RLFD_BATCH_TEST_SANITIZED
  constexpr int kCount = 200;
#else
  constexpr int kCount = 1000;
#endif
  constexpr int kSamples = 20000;
  std::vector<rlfd::MovingCapsule<Scalar>> caps(kCount);
  std::vector<rlfd::CapsuleAxis<Scalar>> axes(kCount);
  std::vector<rlfd::Obstacle<Scalar>> obstacles(kCount);
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    random_pair(rng, i % 2 == 0 ? i % 8 : 6, caps[k], obstacles[k]);  // cases 1, 2, static, receding, ...
    axes[k] = rlfd::prepare_capsule(caps[k]);
  }
  const Scalar alpha = 0.05;
  std::vector<rlfd::LinkEsf<Scalar>> batch(kCount);
  rlfd::link_esf_batch(axes.data(), obstacles.data(), kCount, alpha, batch.data());
  int checked = 0;
  for (int i = 0; i < kCount; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const auto& cap = caps[k];
    const auto& obs = obstacles[k];
    const auto& e = batch[k];
    if (e.status != rlfd::EsfStatus::kOk) continue;
    INFO("pair " << i);
    // The point field from its definition (3-D vectors, no axis coordinates), radii subtracted.
    const double length = (cap.b - cap.a).norm();
    const V3<double> u = (cap.b - cap.a) / length;
    const auto field = [&](double s) {
      const V3<double> p = cap.a + s * u;
      const V3<double> vp = cap.velocity_a + cap.omega.cross(s * u);
      const V3<double> r = p - obs.center;
      const V3<double> v = obs.velocity - vp;
      return r.norm() - (cap.radius + obs.radius) - alpha * r.dot(v) / r.norm();
    };
    double sampled_min = std::numeric_limits<double>::infinity();
    for (int m = 0; m <= kSamples; ++m) sampled_min = std::min(sampled_min, field(length * m / kSamples));
    // A true minimum: no sample lies below it, it is attained at s, and the grid cannot be far above it.
    CHECK(e.esf <= sampled_min + 1e-12);
    CHECK(std::abs(field(e.s) - e.esf) <= 1e-12);
    CHECK(e.esf >= sampled_min - 1e-5);
    ++checked;
  }
  CHECK(checked > kCount / 2);
}

TEMPLATE_TEST_CASE("batched link ESF allocates nothing", "[safety][esf][batch][no_alloc]", float, double) {
  using Scalar = TestType;
  std::mt19937_64 rng(3);
  std::vector<rlfd::MovingCapsule<Scalar>> caps(37);
  std::vector<rlfd::CapsuleAxis<Scalar>> axes(37);
  std::vector<rlfd::Obstacle<Scalar>> obstacles(37);
  std::vector<rlfd::LinkEsf<Scalar>> out(37);
  for (std::size_t i = 0; i < 37; ++i) {
    random_pair(rng, static_cast<int>(i), caps[i], obstacles[i]);
    axes[i] = rlfd::prepare_capsule(caps[i]);
  }
  Scalar sum = 0;
  RLFD_REQUIRE_NO_ALLOC {
    for (int rep = 0; rep < 5; ++rep) {
      rlfd::link_esf_batch(axes.data(), obstacles.data(), 37, Scalar(0.03), out.data());
      sum += out[static_cast<std::size_t>(rep)].esf;
    }
  }
  CHECK(std::isfinite(static_cast<double>(sum)));
  static_assert(noexcept(rlfd::link_esf_batch(axes.data(), obstacles.data(), 37, Scalar(0.03), out.data())),
                "link_esf_batch must be noexcept");
}
