// BIC: the parameter count (scikit-learn's for P = 1), the formula against a naive log-likelihood,
// the sweep picking the true K of a seeded well-separated 8-D mixture, and the whole sweep curve
// against a plain EM (loops, std::exp) from the same k-means initialisation.

#include "rlfd/learn/model_selection.hpp"
#include "learn_test_mixtures.hpp"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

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
    CHECK(sel.curve.bic[i] == Approx(-2 * sel.curve.log_likelihood[i] +
                                     static_cast<double>(sel.curve.num_parameters[i]) * std::log(3000.0)));
  }
  CHECK(sel.best.model.num_components() == 4);
  CHECK(sel.curve.log_likelihood[sel.curve.best_index] ==
        Approx(rlfd::log_likelihood(sel.best.model, x)).epsilon(1e-10));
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
      fd[static_cast<std::size_t>(p)].col(j) =
          g.means[static_cast<std::size_t>(i)] + l * Eigen::Vector2d(rng.normal(), rng.normal());
    }
  }
  const auto sel = rlfd::select_tpgmm_components(fd, 1, 4);
  CHECK(sel.curve.best_num_components == 2);
  for (std::size_t i = 0; i < 4; ++i)
    CHECK(sel.curve.num_parameters[i] == rlfd::mixture_num_parameters(static_cast<int>(i) + 1, 2, 2));
}

namespace {

// Plain EM (per-sample loops, LLT per component, std::exp / std::log) with the documented stopping rule,
// from the documented k-means initialisation: an independent oracle for the sweep's curve.
struct PlainFit {
  double log_likelihood = 0.0;
  int iterations = 0;
};

double plain_estep(const Eigen::MatrixXd& x, const std::vector<double>& priors,
                   const std::vector<Eigen::VectorXd>& means, const std::vector<Eigen::MatrixXd>& covs,
                   Eigen::MatrixXd& resp) {
  const int k = static_cast<int>(priors.size());
  const Eigen::Index d = x.rows();
  std::vector<Eigen::LLT<Eigen::MatrixXd>> llt;
  std::vector<double> c(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    llt.emplace_back(covs[static_cast<std::size_t>(i)]);
    double logdet = 0.0;
    for (Eigen::Index a = 0; a < d; ++a) logdet += 2.0 * std::log(llt.back().matrixL()(a, a));
    c[static_cast<std::size_t>(i)] = std::log(priors[static_cast<std::size_t>(i)]) -
                                     0.5 * static_cast<double>(d) * std::log(2.0 * 3.14159265358979323846) -
                                     0.5 * logdet;
  }
  resp.resize(k, x.cols());
  double total = 0.0;
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    double mx = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < k; ++i) {
      const Eigen::VectorXd z =
          llt[static_cast<std::size_t>(i)].matrixL().solve(x.col(j) - means[static_cast<std::size_t>(i)]);
      resp(i, j) = c[static_cast<std::size_t>(i)] - 0.5 * z.squaredNorm();
      mx = std::max(mx, resp(i, j));
    }
    double s = 0.0;
    for (int i = 0; i < k; ++i) s += std::exp(resp(i, j) - mx);
    for (int i = 0; i < k; ++i) resp(i, j) = std::exp(resp(i, j) - mx) / s;
    total += mx + std::log(s);
  }
  return total;
}

PlainFit plain_em(const Eigen::MatrixXd& x, int k, const rlfd::EmOptions<double>& o) {
  const Eigen::Index n = x.cols(), d = x.rows();
  rlfd::KmeansOptions<double> ko;
  ko.seed = o.seed;
  ko.restarts = o.kmeans_restarts;
  const auto km = rlfd::kmeans(x, k, ko);
  const Eigen::VectorXd gmean = x.rowwise().mean();
  const Eigen::MatrixXd xc = x.colwise() - gmean;
  const Eigen::MatrixXd gcov = xc * xc.transpose() / static_cast<double>(n);
  std::vector<double> priors(static_cast<std::size_t>(k));
  std::vector<Eigen::VectorXd> means(static_cast<std::size_t>(k));
  std::vector<Eigen::MatrixXd> covs(static_cast<std::size_t>(k));
  for (int i = 0; i < k; ++i) {
    Eigen::VectorXd m = Eigen::VectorXd::Zero(d);
    int cnt = 0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (km.labels[static_cast<std::size_t>(j)] == i) {
        m += x.col(j);
        ++cnt;
      }
    Eigen::MatrixXd c = gcov;
    if (cnt >= 2) {
      m /= cnt;
      c.setZero();
      for (Eigen::Index j = 0; j < n; ++j)
        if (km.labels[static_cast<std::size_t>(j)] == i) c += (x.col(j) - m) * (x.col(j) - m).transpose();
      c /= cnt;
    }
    means[static_cast<std::size_t>(i)] = km.centers.col(i);
    covs[static_cast<std::size_t>(i)] = c + o.init_regularization * Eigen::MatrixXd::Identity(d, d);
    priors[static_cast<std::size_t>(i)] = static_cast<double>(cnt) / static_cast<double>(n);
  }
  PlainFit fit;
  Eigen::MatrixXd r;
  std::vector<double> history;
  for (int it = 1; it <= o.max_iterations; ++it) {
    history.push_back(plain_estep(x, priors, means, covs, r) / static_cast<double>(n));
    for (int i = 0; i < k; ++i) {
      const double nk = r.row(i).sum();
      Eigen::VectorXd m = Eigen::VectorXd::Zero(d);
      for (Eigen::Index j = 0; j < n; ++j) m += r(i, j) * x.col(j);
      m /= nk;
      Eigen::MatrixXd c = Eigen::MatrixXd::Zero(d, d);
      for (Eigen::Index j = 0; j < n; ++j) c += r(i, j) * (x.col(j) - m) * (x.col(j) - m).transpose();
      means[static_cast<std::size_t>(i)] = m;
      covs[static_cast<std::size_t>(i)] = c / nk + o.regularization * Eigen::MatrixXd::Identity(d, d);
      priors[static_cast<std::size_t>(i)] = nk / static_cast<double>(n);
    }
    fit.iterations = it;
    if (it >= o.min_iterations && it >= 2 && history[history.size() - 1] - history[history.size() - 2] < o.tolerance)
      break;
  }
  fit.log_likelihood = plain_estep(x, priors, means, covs, r);
  return fit;
}

}  // namespace

TEST_CASE("the BIC sweep equals plain EM from the same k-means initialisation, K by K", "[learn][bic]") {
  const auto truth = rlfd::test::random_mixture(3, 5, 6.0, 31);
  const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 450, 32);
  rlfd::EmOptions<double> o;
  o.seed = 4;
  o.kmeans_restarts = 2;
  const auto sel = rlfd::select_gmm_components(x, 1, 6, o);
  REQUIRE(sel.curve.bic.size() == 6);
  std::size_t best = 0;
  std::vector<double> plain_bic;
  for (int k = 1; k <= 6; ++k) {
    INFO("K = " << k);
    const PlainFit ref = plain_em(x, k, o);
    const std::size_t idx = static_cast<std::size_t>(k - 1);
    CHECK(sel.curve.iterations[idx] == ref.iterations);
    CHECK(sel.curve.log_likelihood[idx] == Approx(ref.log_likelihood).epsilon(1e-9));
    plain_bic.push_back(-2.0 * ref.log_likelihood +
                        static_cast<double>(rlfd::mixture_num_parameters(k, 5)) * std::log(450.0));
    CHECK(sel.curve.bic[idx] == Approx(plain_bic.back()).epsilon(1e-9));
    if (plain_bic.back() < plain_bic[best]) best = idx;
  }
  CHECK(sel.curve.best_index == best);
  CHECK(sel.curve.best_num_components == 3);
}
