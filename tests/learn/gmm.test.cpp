// EM for Gaussian mixtures: recovery of a known seeded 8-D mixture (error scaling with 1/√N),
// invariance to the order of the samples, the stopping rule, and bad input.

#include "rlfd/learn/gmm.hpp"
#include "learn_test_mixtures.hpp"
#include "support/approx.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <numeric>

namespace {

// Largest Mahalanobis error of the recovered means (matched to the nearest true mean), in units of
// the true covariance, times √N_k: O(1) when the error scales as 1/√N.
double scaled_mean_error(const rlfd::GaussianMixture<double>& truth, const rlfd::GaussianMixture<double>& fit, int n) {
  double worst = 0.0;
  for (int i = 0; i < truth.num_components(); ++i) {
    const auto& mu = truth.means[static_cast<std::size_t>(i)];
    double best = std::numeric_limits<double>::infinity();
    for (int j = 0; j < fit.num_components(); ++j)
      best = std::min(best, (fit.means[static_cast<std::size_t>(j)] - mu).norm());
    int arg = 0;
    for (int j = 0; j < fit.num_components(); ++j)
      if ((fit.means[static_cast<std::size_t>(j)] - mu).norm() == best) arg = j;
    const Eigen::VectorXd e = fit.means[static_cast<std::size_t>(arg)] - mu;
    const double maha = std::sqrt(e.dot(truth.covariances[static_cast<std::size_t>(i)].ldlt().solve(e)));
    worst = std::max(worst, maha * std::sqrt(truth.priors(i) * n));
  }
  return worst;
}

}  // namespace

TEMPLATE_TEST_CASE("fit_gmm recovers a well-separated 8-D mixture, error ~ 1/sqrt(N)", "[learn][gmm]", float, double) {
  using Scalar = TestType;
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const auto truth = rlfd::test::random_mixture(4, 8, 12.0, 7);
  for (int n : {1000, 4000, 16000}) {
    INFO("N = " << n);
    const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, n, 11u + static_cast<std::uint64_t>(n));
    rlfd::EmOptions<Scalar> options;
    options.seed = 3;
    const auto fit = rlfd::fit_gmm<Scalar>(x.cast<Scalar>(), 4, options);
    REQUIRE(fit.result.status == rlfd::EmStatus::kConverged);
    rlfd::GaussianMixture<double> fd(4, 8);
    fd.priors = fit.model.priors.template cast<double>();
    for (int i = 0; i < 4; ++i) {
      fd.means[static_cast<std::size_t>(i)] = fit.model.means[static_cast<std::size_t>(i)].template cast<double>();
      fd.covariances[static_cast<std::size_t>(i)] =
          fit.model.covariances[static_cast<std::size_t>(i)].template cast<double>();
    }
    // The ML mean of a component has covariance Σ/N_k: a 8-D Mahalanobis error * sqrt(N_k) is ~ chi_8 (mean 2.7).
    CHECK(scaled_mean_error(truth, fd, n) < 6.0);
    // Log-likelihood never decreases (EM monotonicity), up to rounding.
    const auto& h = fit.result.log_likelihood_history;
    for (std::size_t i = 1; i < h.size(); ++i)
      CHECK(h[i] >= h[i - 1] - Scalar(100) * std::numeric_limits<Scalar>::epsilon() * (Scalar(1) + std::abs(h[i])));
    CHECK(std::isfinite(static_cast<double>(fit.result.log_likelihood)));
    (void)MatrixX();
  }
}

TEMPLATE_TEST_CASE("fit_gmm: permuting the samples does not change the converged log-likelihood", "[learn][gmm]", float,
                   double) {
  using Scalar = TestType;
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const auto truth = rlfd::test::random_mixture(3, 5, 4.0, 21);
  const MatrixX x = rlfd::test::sample_mixture(truth, 1500, 5).cast<Scalar>();
  std::vector<Eigen::Index> perm(static_cast<std::size_t>(x.cols()));
  std::iota(perm.begin(), perm.end(), 0);
  rlfd::detail::Rng rng(99);
  for (std::size_t i = perm.size() - 1; i > 0; --i) std::swap(perm[i], perm[rng.uniform_int(i + 1)]);
  MatrixX xp(x.rows(), x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j) xp.col(j) = x.col(perm[static_cast<std::size_t>(j)]);
  for (rlfd::EmInit init : {rlfd::EmInit::kTimeBins, rlfd::EmInit::kGiven}) {
    rlfd::EmOptions<Scalar> options;
    options.init = init;
    options.tolerance = Scalar(0);  // run the same number of iterations
    options.max_iterations = 40;
    rlfd::GaussianMixture<Scalar> start(3, 5);
    for (int i = 0; i < 3; ++i) {
      start.means[static_cast<std::size_t>(i)] = truth.means[static_cast<std::size_t>(i)].cast<Scalar>() +
                                                 Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Constant(5, Scalar(0.5));
      start.covariances[static_cast<std::size_t>(i)] *= Scalar(2);
    }
    options.initial_model = start;
    const auto a = rlfd::fit_gmm<Scalar>(x, 3, options);
    const auto b = rlfd::fit_gmm<Scalar>(xp, 3, options);
    CHECK(a.result.iterations == b.result.iterations);
    const double tol = 50.0 * static_cast<double>(std::numeric_limits<Scalar>::epsilon()) * std::sqrt(1500.0);
    CHECK(static_cast<double>(a.result.average_log_likelihood) ==
          Approx(static_cast<double>(b.result.average_log_likelihood)).epsilon(tol));
    for (int i = 0; i < 3; ++i)
      RLFD_CHECK_APPROX(a.model.means[static_cast<std::size_t>(i)], b.model.means[static_cast<std::size_t>(i)],
                        1e4 * tol, 1e4 * tol);
  }
}

TEST_CASE("fit_gmm: stopping rule, iteration cap and the result struct", "[learn][gmm]") {
  const auto truth = rlfd::test::random_mixture(2, 3, 6.0, 4);
  const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 600, 8);
  rlfd::EmOptions<double> o;
  o.tolerance = -1.0;  // invalid
  CHECK_THROWS_AS(rlfd::fit_gmm(x, 2, o), std::invalid_argument);
  o.tolerance = 0.0;
  o.max_iterations = 7;
  o.min_iterations = 1;
  // a poor start (both means near the data mean) keeps EM climbing for many iterations
  rlfd::GaussianMixture<double> start(2, 3);
  start.means[0] = x.rowwise().mean() + Eigen::Vector3d(0.1, 0, 0);
  start.means[1] = x.rowwise().mean() - Eigen::Vector3d(0.1, 0, 0);
  for (auto& c : start.covariances) c *= 40.0;
  const auto capped = rlfd::fit_gmm(x, start, o);
  CHECK(capped.result.status == rlfd::EmStatus::kMaxIterations);
  CHECK(capped.result.iterations == 7);
  CHECK(capped.result.log_likelihood_history.size() == 7);
  o.tolerance = 1e-3;
  o.max_iterations = 500;
  o.min_iterations = 3;
  const auto conv = rlfd::fit_gmm(x, 2, o);
  CHECK(conv.result.status == rlfd::EmStatus::kConverged);
  const auto& h = conv.result.log_likelihood_history;
  REQUIRE(h.size() >= 3);
  CHECK(h[h.size() - 1] - h[h.size() - 2] < 1e-3);
  for (std::size_t i = 1; i + 1 < h.size(); ++i)
    if (static_cast<int>(i + 1) >= 3) CHECK(h[i] - h[i - 1] >= 1e-3);
  // total log-likelihood of the returned model, checked against a naive per-sample sum
  double naive = 0.0;
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    double p = 0.0;
    for (int i = 0; i < 2; ++i) {
      const Eigen::MatrixXd& s = conv.model.covariances[static_cast<std::size_t>(i)];
      const Eigen::VectorXd d = x.col(j) - conv.model.means[static_cast<std::size_t>(i)];
      p += conv.model.priors(i) * std::exp(-0.5 * d.dot(s.inverse() * d)) /
           std::sqrt(std::pow(2 * M_PI, 3) * s.determinant());
    }
    naive += std::log(p);
  }
  CHECK(conv.result.log_likelihood == Approx(naive).epsilon(1e-11));
  CHECK(rlfd::log_likelihood(conv.model, x) == Approx(naive).epsilon(1e-11));
  CHECK(conv.result.average_log_likelihood == Approx(naive / 600.0).epsilon(1e-11));
}

TEST_CASE("fit_gmm: bad input gives a clear error or a status, never a NaN model", "[learn][gmm]") {
  const auto truth = rlfd::test::random_mixture(2, 3, 6.0, 4);
  Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 50, 8);
  SECTION("K larger than the number of samples") {
    CHECK_THROWS_WITH(rlfd::fit_gmm(x, 51), Catch::Contains("exceeds the number of samples"));
  }
  SECTION("zero samples") {
    const Eigen::MatrixXd empty(3, 0);
    CHECK_THROWS_WITH(rlfd::fit_gmm(empty, 1), Catch::Contains("empty"));
  }
  SECTION("K < 1") { CHECK_THROWS_AS(rlfd::fit_gmm(x, 0), std::invalid_argument); }
  SECTION("NaN names sample and dimension") {
    x(2, 17) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(rlfd::fit_gmm(x, 2), Catch::Contains("sample 17") && Catch::Contains("dimension 2"));
  }
  SECTION("a constant dimension stays positive definite through the regularisation") {
    x.row(1).setConstant(3.0);
    for (rlfd::EmInit init : {rlfd::EmInit::kKmeans, rlfd::EmInit::kTimeBins}) {
      rlfd::EmOptions<double> o;
      o.init = init;
      o.regularization = 1e-6;
      const auto fit = rlfd::fit_gmm(x, 2, o);
      CHECK(fit.result.status != rlfd::EmStatus::kDegenerate);
      for (const auto& c : fit.model.covariances) {
        CHECK(c.allFinite());
        CHECK(Eigen::LLT<Eigen::MatrixXd>(c).info() == Eigen::Success);
        CHECK(c(1, 1) >= 1e-6);
      }
      CHECK_NOTHROW(fit.model.validate());
    }
  }
  SECTION("without regularisation a constant dimension is reported as degenerate") {
    x.row(1).setConstant(3.0);
    rlfd::EmOptions<double> o;
    o.regularization = 0.0;
    o.init_regularization = 0.0;
    const auto fit = rlfd::fit_gmm(x, 2, o);
    CHECK(fit.result.status == rlfd::EmStatus::kDegenerate);
    CHECK_FALSE(fit.result.message.empty());
    for (const auto& m : fit.model.means) CHECK(m.allFinite());
    for (const auto& c : fit.model.covariances) CHECK(c.allFinite());
    CHECK(fit.model.priors.allFinite());
  }
  SECTION("an initial model of the wrong size") {
    rlfd::EmOptions<double> o;
    o.init = rlfd::EmInit::kGiven;
    o.initial_model = rlfd::GaussianMixture<double>(2, 4);
    CHECK_THROWS_WITH(rlfd::fit_gmm(x, 2, o), Catch::Contains("initial model"));
  }
  SECTION("time-based init on a constant time row") {
    x.row(0).setConstant(1.0);
    rlfd::EmOptions<double> o;
    o.init = rlfd::EmInit::kTimeBins;
    CHECK_THROWS_WITH(rlfd::fit_gmm(x, 2, o), Catch::Contains("constant"));
  }
}

TEST_CASE("time-based initialisation bins every sample; the pbdlib variant drops the last time", "[learn][gmm]") {
  // 1-D time from 0 to 9 (10 samples), K = 2: bins [0, 4.5) and [4.5, 9].
  Eigen::MatrixXd x(2, 10);
  for (int j = 0; j < 10; ++j) {
    x(0, j) = j;
    x(1, j) = (j % 3) * 0.5;
  }
  rlfd::EmOptions<double> o;
  o.max_iterations = 1;
  o.min_iterations = 1;
  o.regularization = 0.0;
  o.init_regularization = 0.0;
  o.init = rlfd::EmInit::kTimeBins;
  // one EM step from the init; compare the priors of the init through a zero-change check instead:
  // with K equal bins over well-separated times the first E-step is (almost) hard, so priors stay.
  const auto all = rlfd::fit_gmm(x, 2, o);
  CHECK(all.model.priors(0) == Approx(0.5).margin(2e-2));
  o.init = rlfd::EmInit::kTimeBinsPbdlib;
  const auto pb = rlfd::fit_gmm(x, 2, o);
  CHECK(pb.model.priors.sum() == Approx(1.0));
  CHECK(pb.result.log_likelihood_history[0] != Approx(all.result.log_likelihood_history[0]));
}
