// The core headers are generic over Scalar: they compile and differentiate correctly with an
// autodiff scalar (Eigen's AutoDiffScalar, forward mode). Oracle: central finite differences in double.
#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

#include "rlfd/core/demonstration.hpp"
#include "rlfd/core/gaussian.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"
#include "support/approx.hpp"
#include "support/finite_difference.hpp"

namespace {

// Fixed-size derivative vectors: a constant Scalar(c) then carries a zero gradient of the right size.
template <int N>
using ADN = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1>>;
using AD = ADN<3>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;

// Seeds an autodiff vector: x_i with derivative e_i.
template <int N>
Eigen::Matrix<ADN<N>, N, 1> seed(const VecX& x) {
  Eigen::Matrix<ADN<N>, N, 1> out;
  for (Eigen::Index i = 0; i < N; ++i) out(i) = ADN<N>(x(i), N, static_cast<int>(i));
  return out;
}

// Jacobian (rows = outputs) of an autodiff result vector.
template <typename Derived>
MatX jacobian_of(const Eigen::MatrixBase<Derived>& y, Eigen::Index n) {
  MatX j(y.size(), n);
  for (Eigen::Index r = 0; r < y.size(); ++r) j.row(r) = y(r).derivatives().transpose();
  return j;
}

template <typename Derived>
VecX values_of(const Eigen::MatrixBase<Derived>& y) {
  VecX v(y.size());
  for (Eigen::Index r = 0; r < y.size(); ++r) v(r) = y(r).value();
  return v;
}

}  // namespace

TEST_CASE("quat_exp, quat_log, quat_multiply differentiate like finite differences", "[core][autodiff]") {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int trial = 0; trial < 20; ++trial) {
    const VecX v = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector4d q_fixed = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized();
    // f(v) = log(q_fixed ⊗ exp(v)): exercises exp, the Hamilton product and log.
    const auto f_ad = [&](const Eigen::Matrix<AD, 3, 1>& x) {
      const rlfd::Quaternion<AD> qf = q_fixed.cast<AD>();
      return rlfd::quat_log(rlfd::quat_multiply(qf, rlfd::quat_exp(x)));
    };
    const auto f = [&](const VecX& x) -> VecX {
      return rlfd::quat_log(rlfd::quat_multiply(q_fixed, rlfd::quat_exp(x)));
    };
    const auto y = f_ad(seed<3>(v));
    RLFD_CHECK_APPROX(values_of(y), f(v), 1e-14, 1e-14);
    RLFD_CHECK_APPROX(jacobian_of(y, 3), rlfd::test::central_jacobian<double>(f, v), 1e-8, 1e-7);
  }
  // At the identity the series branches give the exact derivatives: d log(exp(v))/dv = I.
  const auto y0 = rlfd::quat_log(rlfd::quat_exp(seed<3>(VecX::Zero(3))));
  RLFD_CHECK_APPROX(jacobian_of(y0, 3), MatX::Identity(3, 3), 1e-15, 0);
}

TEST_CASE("quat_angle and the rotation matrix differentiate like finite differences", "[core][autodiff]") {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const VecX a = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng));
    const Eigen::Vector4d b = Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized();
    using AD4 = ADN<4>;
    const auto ad = seed<4>(a);
    const AD4 theta = rlfd::quat_angle(ad, b.cast<AD4>());
    const auto f = [&](const VecX& x) -> VecX { return VecX::Constant(1, rlfd::quat_angle(x, b)); };
    RLFD_CHECK_APPROX(jacobian_of(Eigen::Matrix<AD4, 1, 1>(theta), 4), rlfd::test::central_jacobian<double>(f, a), 1e-8,
                      1e-7);
    const Eigen::Matrix<AD4, 3, 3> r = rlfd::quat_to_rotation(ad);
    const Eigen::Map<const Eigen::Matrix<AD4, 9, 1>> r_flat(r.data());
    const auto g = [](const VecX& x) -> VecX {
      const Eigen::Matrix3d m = rlfd::quat_to_rotation(x);
      return Eigen::Map<const Eigen::Matrix<double, 9, 1>>(m.data());
    };
    RLFD_CHECK_APPROX(jacobian_of(r_flat, 4), rlfd::test::central_jacobian<double>(g, a), 1e-8, 1e-7);
  }
}

TEST_CASE("Gaussian log-density, product and task frames work with an autodiff scalar", "[core][autodiff]") {
  std::mt19937 rng(43);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3d m;
  for (Eigen::Index i = 0; i < 9; ++i) m(i) = u(rng);
  const Eigen::Matrix3d sigma = m * m.transpose() + Eigen::Matrix3d::Identity();
  const Eigen::Vector3d mu(u(rng), u(rng), u(rng));
  const rlfd::Gaussian<AD, 3> g(mu.cast<AD>(), sigma.cast<AD>());
  const rlfd::Gaussian<double, 3> gd(mu, sigma);
  const VecX x = Eigen::Vector3d(u(rng), u(rng), u(rng));
  const Eigen::Matrix<AD, 3, 1> x3 = seed<3>(x);
  const AD ld = g.log_density(x3);
  CHECK(ld.value() == Approx(gd.log_density(Eigen::Vector3d(x))).epsilon(1e-14));
  // Gradient of log N(x) is −Σ⁻¹(x − μ); check against finite differences.
  const auto f = [&](const VecX& y) -> VecX { return VecX::Constant(1, gd.log_density(Eigen::Vector3d(y))); };
  RLFD_CHECK_APPROX(jacobian_of(Eigen::Matrix<AD, 1, 1>(ld), 3), rlfd::test::central_jacobian<double>(f, x), 1e-8,
                    1e-7);

  // The product of Gaussians: d mean / d (first factor's mean) = Σ Σ_1⁻¹.
  rlfd::GaussianProductWorkspace<AD, 3> ws;
  ws.reset();
  ws.add(x3, sigma.cast<AD>());
  ws.add(mu.cast<AD>(), (2.0 * sigma).cast<AD>());
  REQUIRE(ws.finish() == rlfd::GaussianProductStatus::kOk);
  const Eigen::Matrix3d expected = (sigma.inverse() + (2.0 * sigma).inverse()).inverse() * sigma.inverse();
  RLFD_CHECK_APPROX(jacobian_of(ws.mean(), 3), MatX(expected), 1e-12, 1e-10);

  // Task frames and a demonstration with an autodiff scalar.
  const Eigen::Matrix<AD, 3, 1> p(AD(0.1), AD(0.2), AD(0.3));
  const auto frame = rlfd::TaskFrame<AD, 8>::from_pose(p, rlfd::quat_identity<AD>());
  Eigen::Matrix<AD, 8, Eigen::Dynamic> samples(8, 2);
  samples.setZero();
  samples(0, 1) = AD(1.0);
  samples(4, 0) = AD(1.0);
  samples(4, 1) = AD(1.0);
  const rlfd::Demonstration<AD, 8> demo(samples, {frame}, rlfd::SampleLayout::pose8(), "autodiff demo");
  CHECK(demo.local_samples(0)(1, 0).value() == Approx(-0.1));
}
