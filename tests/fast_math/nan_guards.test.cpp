// The online NaN guards built with -ffast-math (this file only; it is compiled twice: as here, and
// in the normal suite's flags). Under -ffast-math the compiler may assume that no value is NaN or
// infinite, so `x - x == 0` and std::isfinite fold to true; the guards read the exponent bits
// instead (core/detail/numeric.hpp, the lanes' finite() of core/detail/simd.hpp). Oracle: inputs
// made NaN or infinite by their bits at run time, and the statuses the safety API must report.
#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/avoidance.hpp"
#include "rlfd/safety/esf.hpp"
#include "rlfd/safety/esf_batch.hpp"

#include <catch2/catch.hpp>

#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

namespace {

/// NaN and +inf from their bits (volatile: not constants the compiler could reason about).
template <typename Scalar>
Scalar from_bits(std::uint64_t bits64, std::uint32_t bits32) {
  volatile std::uint64_t b64 = bits64;
  volatile std::uint32_t b32 = bits32;
  Scalar x;
  if constexpr (sizeof(Scalar) == 8) {
    const std::uint64_t b = b64;
    std::memcpy(&x, &b, 8);
  } else {
    const std::uint32_t b = b32;
    std::memcpy(&x, &b, 4);
  }
  return x;
}
template <typename Scalar>
Scalar nan_value() {
  return from_bits<Scalar>(0x7FF8000000000000ULL, 0x7FC00000U);
}
template <typename Scalar>
Scalar inf_value() {
  return from_bits<Scalar>(0x7FF0000000000000ULL, 0x7F800000U);
}

template <typename Scalar>
rlfd::MovingCapsule<Scalar> capsule() {
  rlfd::MovingCapsule<Scalar> c;
  c.a = {Scalar(0), Scalar(0), Scalar(0)};
  c.b = {Scalar(0.3), Scalar(0), Scalar(0)};
  c.radius = Scalar(0.05);
  c.velocity_a = {Scalar(0.1), Scalar(0), Scalar(0)};
  c.omega = {Scalar(0), Scalar(0), Scalar(0.5)};
  return c;
}

template <typename Scalar>
rlfd::Obstacle<Scalar> obstacle() {
  rlfd::Obstacle<Scalar> o;
  o.center = {Scalar(0.15), Scalar(0.2), Scalar(0)};
  o.velocity = {Scalar(0), Scalar(-0.2), Scalar(0)};
  o.radius = Scalar(0.04);
  return o;
}

}  // namespace

TEMPLATE_TEST_CASE("is_finite_value reads the bits (NaN, inf, finite)", "[fast_math][numeric]", float, double) {
  using Scalar = TestType;
  CHECK_FALSE(rlfd::detail::is_finite_value(nan_value<Scalar>()));
  CHECK_FALSE(rlfd::detail::is_finite_value(inf_value<Scalar>()));
  CHECK_FALSE(rlfd::detail::is_finite_value(Scalar(-inf_value<Scalar>())));
  CHECK(rlfd::detail::is_finite_value(Scalar(1.5)));
  CHECK(rlfd::detail::is_finite_value(std::numeric_limits<Scalar>::max()));
  CHECK(rlfd::detail::is_finite_value(std::numeric_limits<Scalar>::denorm_min()));
  Eigen::Matrix<Scalar, 3, 1> v(Scalar(1), Scalar(2), Scalar(3));
  CHECK(rlfd::detail::all_finite_values(v));
  v(1) = nan_value<Scalar>();
  CHECK_FALSE(rlfd::detail::all_finite_values(v));
  using L = rlfd::detail::simd::Lanes<Scalar>;
  CHECK_FALSE(L::any(~L::finite(L::splat(Scalar(2)))));
  CHECK(L::any(~L::finite(L::splat(nan_value<Scalar>()))));
  CHECK(L::any(~L::finite(L::splat(inf_value<Scalar>()))));
}

TEMPLATE_TEST_CASE("link ESF: a NaN or infinite input gives kInvalidInput", "[fast_math][esf]", float, double) {
  using Scalar = TestType;
  const Scalar alpha = Scalar(0.03);
  CHECK(rlfd::link_esf(capsule<Scalar>(), obstacle<Scalar>(), alpha).status != rlfd::EsfStatus::kInvalidInput);
  auto bad_centre = obstacle<Scalar>();
  bad_centre.center.y() = nan_value<Scalar>();
  CHECK(rlfd::link_esf(capsule<Scalar>(), bad_centre, alpha).status == rlfd::EsfStatus::kInvalidInput);
  auto bad_velocity = obstacle<Scalar>();
  bad_velocity.velocity.x() = inf_value<Scalar>();
  CHECK(rlfd::link_esf(capsule<Scalar>(), bad_velocity, alpha).status == rlfd::EsfStatus::kInvalidInput);
  auto bad_capsule = capsule<Scalar>();
  bad_capsule.omega.z() = nan_value<Scalar>();
  CHECK(rlfd::link_esf(bad_capsule, obstacle<Scalar>(), alpha).status == rlfd::EsfStatus::kInvalidInput);
  CHECK(rlfd::link_esf(capsule<Scalar>(), obstacle<Scalar>(), nan_value<Scalar>()).status ==
        rlfd::EsfStatus::kInvalidInput);

  // The batched kernel: the bad lanes of a batch report kInvalidInput, the others their own result.
  constexpr int kCount = 19;
  std::vector<rlfd::CapsuleAxis<Scalar>> links(kCount, rlfd::prepare_capsule(capsule<Scalar>()));
  std::vector<rlfd::Obstacle<Scalar>> obstacles(kCount, obstacle<Scalar>());
  obstacles[3] = bad_centre;
  obstacles[8] = bad_velocity;
  obstacles[17].radius = nan_value<Scalar>();
  links[11] = rlfd::prepare_capsule(bad_capsule);
  std::vector<rlfd::LinkEsf<Scalar>> out(kCount);
  rlfd::link_esf_batch(links.data(), obstacles.data(), kCount, alpha, out.data());
  const auto good = rlfd::link_esf(capsule<Scalar>(), obstacle<Scalar>(), alpha);
  for (int i = 0; i < kCount; ++i) {
    INFO("pair " << i);
    const bool bad = i == 3 || i == 8 || i == 11 || i == 17;
    if (bad) {
      CHECK(out[static_cast<std::size_t>(i)].status == rlfd::EsfStatus::kInvalidInput);
    } else {
      CHECK(out[static_cast<std::size_t>(i)].status == good.status);
      CHECK(rlfd::detail::is_finite_value(out[static_cast<std::size_t>(i)].esf));
    }
  }
}

TEMPLATE_TEST_CASE("whole arm: a NaN or infinite input gives kInvalidInput and q̇0 = 0", "[fast_math][avoidance]", float,
                   double) {
  using Scalar = TestType;
  using Avoidance = rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, Scalar>;
  const typename Avoidance::Chain chain;
  Avoidance avoidance(rlfd::AvoidanceParams<Scalar>(), 4);
  typename Avoidance::JointVector q = Avoidance::JointVector::Constant(Scalar(0.3)),
                                  qdot = Avoidance::JointVector::Zero();
  std::vector<rlfd::Obstacle<Scalar>> obstacles(3, obstacle<Scalar>());
  for (std::size_t j = 0; j < obstacles.size(); ++j)
    obstacles[j].center = {Scalar(0.2), Scalar(0.1) * Scalar(j), Scalar(0.4)};
  CHECK(avoidance.evaluate(chain, q, qdot, obstacles) != rlfd::AvoidanceStatus::kInvalidInput);
  CHECK(rlfd::detail::is_finite_value(avoidance.esf_min()));

  const auto expect_invalid = [&](const typename Avoidance::JointVector& qq, const typename Avoidance::JointVector& qd,
                                  const std::vector<rlfd::Obstacle<Scalar>>& obs) {
    CHECK(avoidance.evaluate(chain, qq, qd, obs) == rlfd::AvoidanceStatus::kInvalidInput);
    CHECK(avoidance.qdot0().isZero(Scalar(0)));
    CHECK(avoidance.esf_min() == Scalar(0));
  };
  auto q_bad = q;
  q_bad(2) = nan_value<Scalar>();
  expect_invalid(q_bad, qdot, obstacles);
  auto qdot_bad = qdot;
  qdot_bad(5) = inf_value<Scalar>();
  expect_invalid(q, qdot_bad, obstacles);
  for (int field = 0; field < 3; ++field) {
    auto obs = obstacles;
    if (field == 0) obs[1].center.z() = nan_value<Scalar>();
    if (field == 1) obs[2].velocity.x() = inf_value<Scalar>();
    if (field == 2) obs[0].radius = nan_value<Scalar>();
    INFO("bad obstacle field " << field);
    expect_invalid(q, qdot, obs);
  }
}
