// GMR: mean and covariance against dense quadrature of the joint density, the derivative against
// central finite differences, quaternion re-normalisation, safe outputs for bad input, and the
// allocation-free online call.

#include "rlfd/learn/gmr.hpp"
#include "learn_test_mixtures.hpp"
#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/LU>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

namespace {

template <typename Scalar>
rlfd::GaussianMixture<Scalar> cast_mixture(const rlfd::GaussianMixture<double>& g) {
  rlfd::GaussianMixture<Scalar> out(g.num_components(), g.dim());
  out.priors = g.priors.cast<Scalar>();
  for (int i = 0; i < g.num_components(); ++i) {
    out.means[static_cast<std::size_t>(i)] = g.means[static_cast<std::size_t>(i)].cast<Scalar>();
    out.covariances[static_cast<std::size_t>(i)] = g.covariances[static_cast<std::size_t>(i)].cast<Scalar>();
  }
  return out;
}

double joint_density(const rlfd::GaussianMixture<double>& g, double x, double y) {
  double p = 0.0;
  for (int i = 0; i < g.num_components(); ++i) {
    const Eigen::Matrix2d s = g.covariances[static_cast<std::size_t>(i)];
    const Eigen::Vector2d d(x - g.means[static_cast<std::size_t>(i)](0), y - g.means[static_cast<std::size_t>(i)](1));
    p += g.priors(i) * std::exp(-0.5 * d.dot(s.inverse() * d)) / (2.0 * M_PI * std::sqrt(s.determinant()));
  }
  return p;
}

}  // namespace

TEST_CASE("GMR mean and variance equal the conditional moments by dense quadrature", "[learn][gmr]") {
  const auto g = rlfd::test::random_mixture(3, 2, 2.0, 17);
  const rlfd::Gmr<double, 1, 1> gmr(g, {0}, {1});
  auto ws = gmr.make_workspace();
  for (double x : {-3.0, -1.0, 0.0, 0.7, 2.5}) {
    // ∫ y^k p(x, y) dy by the trapezoidal rule on a wide, fine grid
    double m0 = 0, m1 = 0, m2 = 0;
    const double lo = -40, hi = 40, h = 1e-3;
    for (double y = lo; y <= hi; y += h) {
      const double p = joint_density(g, x, y);
      m0 += p;
      m1 += p * y;
      m2 += p * y * y;
    }
    const double mean = m1 / m0, var = m2 / m0 - mean * mean;
    Eigen::Matrix<double, 1, 1> in(x), out, cov;
    REQUIRE(gmr.predict(in, out, cov, ws) == rlfd::GmrStatus::kOk);
    INFO("x = " << x);
    CHECK(out(0) == Approx(mean).epsilon(1e-7).margin(1e-8));
    CHECK(cov(0, 0) == Approx(var).epsilon(1e-6));
    CHECK(ws.h.sum() == Approx(1.0));
  }
}

TEMPLATE_TEST_CASE("GMR derivative of the mean matches central finite differences", "[learn][gmr]", float, double) {
  using Scalar = TestType;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const auto g = cast_mixture<Scalar>(rlfd::test::random_mixture(4, 5, 2.5, 31));
  const rlfd::Gmr<Scalar> gmr(g, {0, 3}, {1, 2, 4});
  auto ws = gmr.make_workspace();
  rlfd::detail::Rng rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    VectorX x(2);
    x << Scalar(3 * rng.normal()), Scalar(3 * rng.normal());
    auto mean_of = [&](const VectorX& in) {
      VectorX m(3);
      Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> c(3, 3);
      auto w = gmr.make_workspace();
      gmr.predict(in, m, c, w);
      return m;
    };
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> fd = rlfd::test::central_jacobian<Scalar>(mean_of, x);
    VectorX m(3);
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> c(3, 3), jac(3, 2);
    REQUIRE(gmr.predict(x, m, c, jac, ws) == rlfd::GmrStatus::kOk);
    const Scalar scale = Scalar(1) + fd.cwiseAbs().maxCoeff();
    const Scalar tol = std::is_same<Scalar, float>::value ? Scalar(2e-2) : Scalar(1e-6);
    RLFD_CHECK_APPROX(jac, fd, tol * scale, tol);
  }
}

TEST_CASE("GMR over a quaternion block returns a unit quaternion and its derivative", "[learn][gmr]") {
  // 1 input (time) + 4 quaternion outputs from unit quaternions along a path, noisy
  rlfd::detail::Rng rng(3);
  Eigen::MatrixXd data(5, 400);
  for (int j = 0; j < 400; ++j) {
    const double t = j / 399.0, a = 1.2 * t;
    Eigen::Vector4d q(std::cos(a / 2), std::sin(a / 2) * 0.6, std::sin(a / 2) * 0.8, 0.0);
    for (int r = 0; r < 4; ++r) q(r) += 0.01 * rng.normal();
    data(0, j) = t;
    data.col(j).tail<4>() = q.normalized();
  }
  rlfd::EmOptions<double> o;
  o.init = rlfd::EmInit::kTimeBins;
  const auto fit = rlfd::fit_gmm(data, 5, o);
  rlfd::GmrOptions<double> go;
  go.quaternion_output = 0;
  const rlfd::Gmr<double, 1, 4> gmr(fit.model, {0}, {1, 2, 3, 4}, go);
  auto ws = gmr.make_workspace();
  for (double t = 0.0; t <= 1.0; t += 0.05) {
    Eigen::Matrix<double, 1, 1> x(t);
    Eigen::Vector4d q;
    Eigen::Matrix4d cov;
    Eigen::Matrix<double, 4, 1> jac;
    REQUIRE(gmr.predict(x, q, cov, jac, ws) == rlfd::GmrStatus::kOk);
    CHECK(q.norm() == Approx(1.0).epsilon(1e-14));
    const double h = 1e-5;
    Eigen::Vector4d qp, qm;
    gmr.predict_mean(Eigen::Matrix<double, 1, 1>(t + h), qp, ws);
    gmr.predict_mean(Eigen::Matrix<double, 1, 1>(t - h), qm, ws);
    RLFD_CHECK_APPROX(jac, Eigen::Vector4d((qp - qm) / (2 * h)), 1e-6, 1e-5);
    CHECK(std::abs(q.dot(jac)) < 1e-8);  // tangent to the unit sphere
  }
}

TEST_CASE("GMR bad input gives a safe output and a status", "[learn][gmr]") {
  const auto g = rlfd::test::random_mixture(3, 3, 3.0, 2);
  const rlfd::Gmr<double> gmr(g, {0}, {1, 2});
  auto ws = gmr.make_workspace();
  Eigen::VectorXd x(1), m(2), jm(2);
  Eigen::MatrixXd c(2, 2), jac(2, 1);
  x(0) = std::numeric_limits<double>::quiet_NaN();
  CHECK(gmr.predict(x, m, c, jac, ws) == rlfd::GmrStatus::kNonFiniteInput);
  CHECK(m.allFinite());
  CHECK(c.allFinite());
  CHECK(jac.isZero());
  // the safe output is the mixture's output marginal
  Eigen::Vector2d marginal = Eigen::Vector2d::Zero();
  for (int i = 0; i < 3; ++i) marginal += g.priors(i) * g.means[static_cast<std::size_t>(i)].tail<2>();
  RLFD_CHECK_APPROX(m, marginal, 1e-12, 1e-12);
  x(0) = std::numeric_limits<double>::infinity();
  CHECK(gmr.predict(x, m, c, ws) == rlfd::GmrStatus::kNonFiniteInput);
  // very far input: log-space activations still pick the nearest component, no NaN
  x(0) = 1e150;
  CHECK(gmr.predict(x, m, c, ws) == rlfd::GmrStatus::kOk);
  CHECK(m.allFinite());
  CHECK(ws.h.allFinite());
  // construction errors name the problem
  CHECK_THROWS_WITH(rlfd::Gmr<double>(g, {0}, {0, 1}), Catch::Contains("used twice"));
  CHECK_THROWS_WITH(rlfd::Gmr<double>(g, {0}, {3}), Catch::Contains("outside"));
  CHECK_THROWS_AS((rlfd::Gmr<double, 2, 1>(g, {0}, {1})), std::invalid_argument);
  rlfd::GmrOptions<double> go;
  go.quaternion_output = 0;
  CHECK_THROWS_WITH(rlfd::Gmr<double>(g, {0}, {1, 2}, go), Catch::Contains("quaternion"));
}

TEST_CASE("GMR prediction and component updates do not allocate", "[learn][gmr][no_alloc]") {
  const auto g = rlfd::test::random_mixture(10, 8, 3.0, 9);
  SECTION("fixed sizes (time -> 7-D pose)") {
    rlfd::GmrOptions<double> go;
    go.quaternion_output = 3;
    rlfd::detail::GmrRegression<double, 1, 7> gmr(g, {0}, {1, 2, 3, 4, 5, 6, 7}, go);
    auto ws = gmr.make_workspace();
    Eigen::Matrix<double, 1, 1> x(0.3);
    Eigen::Matrix<double, 7, 1> m;
    Eigen::Matrix<double, 7, 7> c;
    Eigen::Matrix<double, 7, 1> jac;
    rlfd::GmrStatus s1{}, s2{};
    bool ok = false;
    RLFD_REQUIRE_NO_ALLOC {
      s1 = gmr.predict(x, m, c, ws);
      s2 = gmr.predict(x, m, c, jac, ws);
      ok = gmr.set_component(2, 0.1, g.means[3], g.covariances[3]);
    }
    CHECK(s1 == rlfd::GmrStatus::kOk);
    CHECK(s2 == rlfd::GmrStatus::kOk);
    CHECK(ok);
  }
  SECTION("dynamic sizes") {
    rlfd::detail::GmrRegression<double> gmr(g, {0, 1}, {2, 3, 4, 5, 6, 7});
    auto ws = gmr.make_workspace();
    Eigen::VectorXd x = Eigen::VectorXd::Constant(2, 0.5), m(6);
    Eigen::MatrixXd c(6, 6), jac(6, 2);
    rlfd::GmrStatus s{};
    RLFD_REQUIRE_NO_ALLOC {
      s = gmr.predict(x, m, c, jac, ws);
      gmr.set_component(1, 0.2, g.means[4], g.covariances[4]);
      x(0) = std::numeric_limits<double>::quiet_NaN();
      gmr.predict(x, m, c, jac, ws);
    }
    CHECK(s == rlfd::GmrStatus::kOk);
  }
}

TEMPLATE_TEST_CASE("GMR with one component is Gaussian conditioning", "[learn][gmr]", float, double) {
  using Scalar = TestType;
  const auto g = cast_mixture<Scalar>(rlfd::test::random_mixture(1, 4, 1.0, 12));
  const rlfd::Gmr<Scalar, 2, 2> gmr(g, {1, 3}, {0, 2});
  auto ws = gmr.make_workspace();
  const Eigen::Matrix<Scalar, 4, 4> s = g.covariances[0];
  const Eigen::Matrix<Scalar, 4, 1> mu = g.means[0];
  Eigen::Matrix<Scalar, 2, 2> sii, soo, soi;
  sii << s(1, 1), s(1, 3), s(3, 1), s(3, 3);
  soo << s(0, 0), s(0, 2), s(2, 0), s(2, 2);
  soi << s(0, 1), s(0, 3), s(2, 1), s(2, 3);
  const Eigen::Matrix<Scalar, 2, 1> x(Scalar(0.4), Scalar(-1.1));
  const Eigen::Matrix<Scalar, 2, 1> expected_mean =
      Eigen::Matrix<Scalar, 2, 1>(mu(0), mu(2)) + soi * sii.inverse() * (x - Eigen::Matrix<Scalar, 2, 1>(mu(1), mu(3)));
  const Eigen::Matrix<Scalar, 2, 2> expected_cov = soo - soi * sii.inverse() * soi.transpose();
  Eigen::Matrix<Scalar, 2, 1> m;
  Eigen::Matrix<Scalar, 2, 2> c;
  REQUIRE(gmr.predict(x, m, c, ws) == rlfd::GmrStatus::kOk);
  const Scalar tol = Scalar(100) * rlfd::test::default_tolerance<Scalar>();
  RLFD_CHECK_APPROX(m, expected_mean, tol, tol);
  RLFD_CHECK_APPROX(c, expected_cov, tol, tol);
}

TEST_CASE("GMR component updates: time-first layout against the indexed gather, and non-finite entries",
          "[learn][gmr]") {
  // The regression state of TpGmr, GmrRegression<double, 1, 7>, with input {0} and outputs {1..7} copies
  // blocks; the dynamic-size one gathers the same entries index by index. Both must predict the same (the
  // arithmetic after the gather is the same), and as a Gmr built from the new mixture directly.
  const auto g = rlfd::test::random_mixture(6, 8, 2.0, 31);
  const auto h = rlfd::test::random_mixture(6, 8, 2.0, 32);
  rlfd::detail::GmrRegression<double, 1, 7> fixed(g, {0}, {1, 2, 3, 4, 5, 6, 7});
  rlfd::detail::GmrRegression<double> indexed(g, {0}, {1, 2, 3, 4, 5, 6, 7});
  const rlfd::Gmr<double> direct(h, {0}, {1, 2, 3, 4, 5, 6, 7});
  for (int i = 0; i < 6; ++i) {
    const auto s = static_cast<std::size_t>(i);
    REQUIRE(fixed.set_component(i, h.priors(i), h.means[s], h.covariances[s]));
    REQUIRE(indexed.set_component(i, h.priors(i), h.means[s], h.covariances[s]));
  }
  auto wf = fixed.make_workspace();
  auto wi = indexed.make_workspace();
  auto wd = direct.make_workspace();
  for (double t : {-1.0, 0.0, 0.4, 1.3}) {
    Eigen::Matrix<double, 1, 1> x(t);
    Eigen::Matrix<double, 7, 1> mf;
    Eigen::Matrix<double, 7, 7> cf;
    Eigen::VectorXd mi(7), xi = Eigen::VectorXd::Constant(1, t);
    Eigen::MatrixXd ci(7, 7);
    REQUIRE(fixed.predict(x, mf, cf, wf) == rlfd::GmrStatus::kOk);
    REQUIRE(indexed.predict(xi, mi, ci, wi) == rlfd::GmrStatus::kOk);
    RLFD_CHECK_APPROX(mf, mi, 1e-13, 1e-13);
    RLFD_CHECK_APPROX(cf, ci, 1e-13, 1e-13);
    Eigen::VectorXd md(7);
    Eigen::MatrixXd cd(7, 7);
    REQUIRE(direct.predict(xi, md, cd, wd) == rlfd::GmrStatus::kOk);
    RLFD_CHECK_APPROX(mi, md, 1e-13, 1e-13);
    RLFD_CHECK_APPROX(ci, cd, 1e-13, 1e-13);
  }
  // A NaN or an infinity in any entry read (input, output, or the cross block) leaves the component out.
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()};
  for (double b : bad)
    for (int r = 0; r < 8; ++r) {
      Eigen::Matrix<double, 8, 8> cov = h.covariances[0];
      cov(r, (r + 3) % 8) = b;
      CHECK_FALSE(fixed.set_component(0, 0.2, h.means[0], cov));
      Eigen::Matrix<double, 8, 1> mean = h.means[0];
      mean(r) = b;
      CHECK_FALSE(fixed.set_component(0, 0.2, mean, h.covariances[0]));
    }
}
