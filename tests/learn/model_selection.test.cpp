// BIC: the parameter count (scikit-learn's for P = 1), the formula against a naive log-likelihood,
// and the sweep picking the true K of a seeded well-separated 8-D mixture.

#include "learn_test_mixtures.hpp"
#include "rlfd/learn/model_selection.hpp"

#include <catch2/catch.hpp>

#include <cmath>

TEST_CASE("BIC parameter count and formula", "[learn][bic]") {
  // scikit-learn, covariance_type='full': K·D(D+1)/2 + K·D + K − 1
  for (int k = 1; k <= 15; ++k)
    for (int d = 1; d <= 8; ++d) CHECK(rlfd::mixture_num_parameters(k, d) == k * d * (d + 1) / 2 + k * d + k - 1);
  CHECK(rlfd::mixture_num_parameters(3, 3, 2) == 56);  // pbdlib tpgmr01, K = 3
  CHECK(rlfd::bic(-100.0, 10, 1000) == Approx(200.0 + 10.0 * std::log(1000.0)));
}

TEST_CASE("the BIC sweep picks the true K of a well-separated 8-D mixture and reports the curve", "[learn][bic]") {
  const auto truth = rlfd::test::random_mixture(4, 8, 12.0, 77);
  const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 3000, 5);
  rlfd::EmOptions<double> o;
  o.seed = 11;
  const auto sel = rlfd::select_gmm_components(x, 1, 7, o);
  CHECK(sel.curve.best_num_components == 4);
  REQUIRE(sel.curve.bic.size() == 7);
  for (std::size_t i = 0; i < 7; ++i) {
    CHECK(sel.curve.num_components[i] == static_cast<int>(i) + 1);
    CHECK(sel.curve.bic[i] == Approx(-2 * sel.curve.log_likelihood[i] + static_cast<double>(sel.curve.num_parameters[i]) * std::log(3000.0)));
  }
  CHECK(sel.best.model.num_components() == 4);
  CHECK(sel.curve.log_likelihood[sel.curve.best_index] == Approx(rlfd::log_likelihood(sel.best.model, x)).epsilon(1e-10));
  CHECK_THROWS_WITH(rlfd::select_gmm_components(x, 0, 3), Catch::Contains("k_min"));
  CHECK_THROWS_WITH(rlfd::select_gmm_components(x.leftCols(5).eval(), 1, 6), Catch::Contains("exceeds"));
}

TEST_CASE("the TP-GMM BIC sweep counts every frame's parameters", "[learn][bic]") {
  // two frames seeing the same K = 2 components with independent frame noise
  const auto f0 = rlfd::test::random_mixture(2, 2, 10.0, 1);
  const auto f1 = rlfd::test::random_mixture(2, 2, 10.0, 2);
  std::vector<Eigen::MatrixXd> fd(2, Eigen::MatrixXd(2, 800));
  rlfd::detail::Rng rng(9);
  for (int j = 0; j < 800; ++j) {
    const int i = rng.uniform() < f0.priors(0) ? 0 : 1;
    for (int p = 0; p < 2; ++p) {
      const auto& g = p == 0 ? f0 : f1;
      const Eigen::Matrix2d l = Eigen::LLT<Eigen::Matrix2d>(g.covariances[static_cast<std::size_t>(i)]).matrixL();
      fd[static_cast<std::size_t>(p)].col(j) = g.means[static_cast<std::size_t>(i)] + l * Eigen::Vector2d(rng.normal(), rng.normal());
    }
  }
  const auto sel = rlfd::select_tpgmm_components(fd, 1, 4);
  CHECK(sel.curve.best_num_components == 2);
  for (std::size_t i = 0; i < 4; ++i) CHECK(sel.curve.num_parameters[i] == rlfd::mixture_num_parameters(static_cast<int>(i) + 1, 2, 2));
}
