// Tests of rlfd/core/gaussian.hpp, part 1: construction, accessors, log-density, affine maps. Oracles: the
// direct formulas with explicit inverses and determinants evaluated in long double and the
// change-of-variables law for densities. The product (Eq. 4) is tested in gaussian_product.test.cpp.
#include "rlfd/core/gaussian.hpp"

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "gaussian_test_support.hpp"
#include "support/approx.hpp"

using namespace gaussian_test;

TEMPLATE_TEST_CASE("Gaussian construction rejects bad covariances with the reason", "[core][gaussian]", float, double) {
  using Scalar = TestType;
  using G = rlfd::Gaussian<Scalar>;
  using V = typename G::Vector;
  using M = typename G::Matrix;
  const V mu = V::Zero(2);
  M not_symmetric(2, 2);
  not_symmetric << 1, Scalar(0.5), Scalar(0.1), 1;
  CHECK_THROWS_AS(G(mu, not_symmetric), std::invalid_argument);
  CHECK_THROWS_WITH(G(mu, not_symmetric), Catch::Contains("not symmetric"));
  M indefinite(2, 2);
  indefinite << 1, 2, 2, 1;  // eigenvalues 3 and -1
  CHECK_THROWS_WITH(G(mu, indefinite),
                    Catch::Contains("not positive definite") && Catch::Contains("smallest eigenvalue -"));
  M singular(2, 2);
  singular << 1, 1, 1, 1;
  CHECK_THROWS_WITH(G(mu, singular), Catch::Contains("not positive definite"));
  M with_nan = M::Identity(2, 2);
  with_nan(1, 1) = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK_THROWS_WITH(G(mu, with_nan), Catch::Contains("NaN or inf"));
  V mu_nan = mu;
  mu_nan(0) = std::numeric_limits<Scalar>::infinity();
  CHECK_THROWS_WITH(G(mu_nan, M::Identity(2, 2)), Catch::Contains("mean contains NaN or inf"));
  CHECK_THROWS_WITH(G(V::Zero(3), M::Identity(2, 2)), Catch::Contains("2x2") && Catch::Contains("3 entries"));
  CHECK_THROWS_WITH(G(V::Zero(0), M::Identity(0, 0)), Catch::Contains("dimension 0"));
  CHECK_THROWS_AS((rlfd::Gaussian<Scalar, 3>(2)), std::invalid_argument);

  CHECK(rlfd::check_covariance(not_symmetric) == rlfd::CovarianceStatus::kNotSymmetric);
  CHECK(rlfd::check_covariance(indefinite) == rlfd::CovarianceStatus::kNotPositiveDefinite);
  CHECK(rlfd::check_covariance(with_nan) == rlfd::CovarianceStatus::kNonFinite);
  CHECK(rlfd::check_covariance(M::Identity(2, 3)) == rlfd::CovarianceStatus::kNotSquare);
  CHECK(rlfd::check_covariance(M(0, 0)) == rlfd::CovarianceStatus::kEmpty);
  CHECK(rlfd::check_covariance(M::Identity(2, 2)) == rlfd::CovarianceStatus::kOk);
  CHECK(std::string(rlfd::to_string(rlfd::CovarianceStatus::kNotSymmetric)).find("symmetric") != std::string::npos);

  // Round-off asymmetry (far below sqrt(eps)) is accepted and removed.
  M almost = M::Identity(2, 2);
  almost(0, 1) = Scalar(0.25);
  almost(1, 0) = Scalar(0.25) * (Scalar(1) + std::numeric_limits<Scalar>::epsilon());
  const G g(mu, almost);
  CHECK(g.covariance()(0, 1) == g.covariance()(1, 0));
  CHECK(g.precision()(0, 1) == g.precision()(1, 0));
}

TEMPLATE_TEST_CASE("Gaussian accessors and log-density agree with the direct formula", "[core][gaussian]", float,
                   double) {
  using Scalar = TestType;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(21);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Index d = 1 + trial % 8;
    const auto sigma = random_spd<Scalar, Eigen::Dynamic>(rng, d);
    const auto mu = random_vector<Scalar, Eigen::Dynamic>(rng, d);
    const rlfd::Gaussian<Scalar> g(mu, sigma);
    CHECK(g.dim() == d);
    RLFD_CHECK_APPROX(g.mean(), mu, 0, 0);
    RLFD_CHECK_APPROX(g.covariance(), sigma, 0, 0);
    const LongMatrix l = to_long(g.cholesky().matrixL().toDenseMatrix());
    RLFD_CHECK_APPROX(l * l.transpose(), to_long(sigma), 10 * tol, 0);
    RLFD_CHECK_APPROX(to_long(g.precision()), to_long(sigma).inverse(), 50 * tol, 50 * tol);
    CHECK(g.log_determinant() == Approx(std::log(to_long(sigma).determinant())).margin(50 * tol));
    for (int k = 0; k < 5; ++k) {
      const auto x = random_vector<Scalar, Eigen::Dynamic>(rng, d, 2.0);
      const long double oracle = direct_log_density(to_long(x), to_long(mu), to_long(sigma));
      CHECK(g.log_density(x) == Approx(oracle).epsilon(100 * tol).margin(100 * tol));
      CHECK(std::log(g.density(x)) == Approx(oracle).epsilon(100 * tol).margin(100 * tol));
    }
  }
  // Fixed-size version and standard normal defaults.
  const rlfd::Gaussian<Scalar, 3> standard;
  CHECK(standard.log_density(Eigen::Matrix<Scalar, 3, 1>::Zero()) ==
        Approx(-1.5 * std::log(2 * 3.14159265358979323846)).epsilon(tol));
  const rlfd::Gaussian<Scalar> empty;
  CHECK(empty.dim() == 0);
}

TEMPLATE_TEST_CASE("Affine maps obey the change-of-variables law", "[core][gaussian]", float, double) {
  using Scalar = TestType;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(22);
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::Index d = 1 + trial % 6;
    const rlfd::Gaussian<Scalar> g(random_vector<Scalar, Eigen::Dynamic>(rng, d),
                                   random_spd<Scalar, Eigen::Dynamic>(rng, d));
    // A well-conditioned invertible A = spd (so |det A| is far from 0), b random.
    const auto a = random_spd<Scalar, Eigen::Dynamic>(rng, d, 0.5, 2.0);
    const auto b = random_vector<Scalar, Eigen::Dynamic>(rng, d);
    const auto y = g.transformed(a, b);
    const auto y2 = rlfd::affine_transform(g, a, b);
    RLFD_CHECK_APPROX(y.mean(), y2.mean(), 0, 0);
    // log p_y(A x + b) = log p_x(x) − log |det A|.
    const long double log_det_a = std::log(std::abs(to_long(a).determinant()));
    for (int k = 0; k < 5; ++k) {
      const auto x = random_vector<Scalar, Eigen::Dynamic>(rng, d);
      const Eigen::Matrix<Scalar, Eigen::Dynamic, 1> ax = a * x + b;
      CHECK(static_cast<long double>(y.log_density(ax)) ==
            Approx(static_cast<long double>(g.log_density(x)) - log_det_a).epsilon(200 * tol).margin(200 * tol));
    }
  }
  // A projection to fewer dimensions (a marginal) works; a rank-deficient map is rejected.
  const rlfd::Gaussian<Scalar> g3(Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Ones(3),
                                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>::Identity(3, 3));
  Eigen::Matrix<Scalar, 2, Eigen::Dynamic> select(2, 3);
  select << 1, 0, 0, 0, 0, 1;
  const auto marginal = g3.transformed(select, Eigen::Matrix<Scalar, 2, 1>::Zero());
  CHECK(marginal.dim() == 2);
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> rank1(2, 3);
  rank1 << 1, 1, 1, 2, 2, 2;
  CHECK_THROWS_WITH(g3.transformed(rank1, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(2)),
                    Catch::Contains("not positive definite"));
  CHECK_THROWS_WITH(g3.transformed(rank1, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(3)),
                    Catch::Contains("rows but b has"));
}
