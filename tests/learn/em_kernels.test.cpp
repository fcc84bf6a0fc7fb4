// The fast EM path (detail/em_exp.hpp, detail/em_kernels.hpp, the fused E/M pass of em_engine.hpp)
// against independent oracles: std::exp sampled densely, and a plain per-sample E-step / M-step
// (LLT per component, std::exp / std::log log-sum-exp, weighted moments by loops) for every K from 1 to
// 13 (all kernel remainders), N not a multiple of the chunk, N smaller than one chunk, and P = 2 frames.

#include "learn_test_mixtures.hpp"
#include "rlfd/learn/detail/em_engine.hpp"
#include "rlfd/learn/detail/em_exp.hpp"
#include "rlfd/learn/gmm.hpp"
#include "support/approx.hpp"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace {

double ulp_distance(double a, double b) {
  if (a == b) return 0.0;
  const double gap = std::nextafter(std::fabs(b), std::numeric_limits<double>::infinity()) - std::fabs(b);
  return std::fabs(a - b) / gap;
}

// Plain E-step of a stacked mixture: per-sample log densities by LLT, log-sum-exp with std::exp/log.
struct NaiveStep {
  double total_ll = 0.0;
  Eigen::MatrixXd resp;  // K × N
};

NaiveStep naive_estep(const Eigen::MatrixXd& x, const rlfd::detail::StackedMixture<double>& m) {
  const int k_count = m.K, p_count = m.P, d = m.D;
  const Eigen::Index n = x.cols();
  NaiveStep out;
  out.resp.resize(k_count, n);
  const double ln2pi = std::log(2.0 * 3.14159265358979323846);
  for (Eigen::Index j = 0; j < n; ++j) {
    std::vector<double> lp(static_cast<std::size_t>(k_count));
    double mx = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < k_count; ++i) {
      double v = std::log(m.priors(i));
      for (int p = 0; p < p_count; ++p) {
        const Eigen::LLT<Eigen::MatrixXd> llt(m.cov(i, p));
        const Eigen::VectorXd e = x.col(j).segment(p * d, d) - m.means.col(i).segment(p * d, d);
        const Eigen::VectorXd z = llt.matrixL().solve(e);
        double logdet = 0.0;
        for (int a = 0; a < d; ++a) logdet += 2.0 * std::log(llt.matrixL()(a, a));
        v += -0.5 * z.squaredNorm() - 0.5 * d * ln2pi - 0.5 * logdet;
      }
      lp[static_cast<std::size_t>(i)] = v;
      mx = std::max(mx, v);
    }
    double s = 0.0;
    for (int i = 0; i < k_count; ++i) s += std::exp(lp[static_cast<std::size_t>(i)] - mx);
    for (int i = 0; i < k_count; ++i) out.resp(i, j) = std::exp(lp[static_cast<std::size_t>(i)] - mx) / s;
    out.total_ll += mx + std::log(s);
  }
  return out;
}

// Plain M-step from responsibilities: priors, means, covariances (+ reg·I) per frame.
rlfd::detail::StackedMixture<double> naive_mstep(const Eigen::MatrixXd& x, const Eigen::MatrixXd& r, int p_count, int d,
                                                 double reg) {
  const int k_count = static_cast<int>(r.rows());
  rlfd::detail::StackedMixture<double> m;
  m.resize(k_count, p_count, d);
  for (int i = 0; i < k_count; ++i) {
    double nk = 0.0;
    Eigen::VectorXd mu = Eigen::VectorXd::Zero(p_count * d);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      nk += r(i, j);
      mu += r(i, j) * x.col(j);
    }
    mu /= nk;
    m.priors(i) = nk / static_cast<double>(x.cols());
    m.means.col(i) = mu;
    for (int p = 0; p < p_count; ++p) {
      Eigen::MatrixXd c = Eigen::MatrixXd::Zero(d, d);
      for (Eigen::Index j = 0; j < x.cols(); ++j) {
        const Eigen::VectorXd e = x.col(j).segment(p * d, d) - mu.segment(p * d, d);
        c += r(i, j) * e * e.transpose();
      }
      m.cov(i, p) = c / nk + reg * Eigen::MatrixXd::Identity(d, d);
    }
  }
  return m;
}

// A stacked mixture over P frames of D dimensions with random SPD covariances and data near it.
void random_problem(int k_count, int p_count, int d, int n, std::uint64_t seed, Eigen::MatrixXd& x,
                    rlfd::detail::StackedMixture<double>& m) {
  rlfd::detail::Rng rng(seed);
  m.resize(k_count, p_count, d);
  for (int i = 0; i < k_count; ++i) {
    m.priors(i) = 0.5 + rng.uniform();
    for (int r = 0; r < p_count * d; ++r) m.means(r, i) = 3.0 * rng.normal();
    for (int p = 0; p < p_count; ++p) {
      Eigen::MatrixXd a(d, d);
      for (int r = 0; r < d; ++r)
        for (int c = 0; c < d; ++c) a(r, c) = rng.normal();
      m.cov(i, p) = a * a.transpose() / d + 0.3 * Eigen::MatrixXd::Identity(d, d);
    }
  }
  m.priors /= m.priors.sum();
  x.resize(p_count * d, n);
  for (int j = 0; j < n; ++j) {
    const int i = static_cast<int>(rng.uniform_int(static_cast<std::uint64_t>(k_count)));
    for (int r = 0; r < p_count * d; ++r) x(r, j) = m.means(r, i) + 1.5 * rng.normal() + 0.7;  // off-centre data
  }
}

void check_engine_against_naive(int k_count, int p_count, int d, int n, std::uint64_t seed) {
  Eigen::MatrixXd x;
  rlfd::detail::StackedMixture<double> m;
  random_problem(k_count, p_count, d, n, seed, x, m);
  const NaiveStep ref = naive_estep(x, m);
  rlfd::detail::EmEngine<double> engine(x, p_count, d, k_count);
  double avg = 0.0;
  std::string message;
  REQUIRE(engine.expectation(m, avg, message));
  CHECK(avg * static_cast<double>(n) == Approx(ref.total_ll).epsilon(1e-12));
  const double reg = 1e-6;
  REQUIRE(engine.maximization(m, reg, message));
  const auto expect = naive_mstep(x, ref.resp, p_count, d, reg);
  RLFD_CHECK_APPROX(m.priors, expect.priors, 1e-13, 1e-10);
  RLFD_CHECK_APPROX(m.means, expect.means, 1e-11, 1e-10);
  for (int i = 0; i < k_count; ++i)
    for (int p = 0; p < p_count; ++p) RLFD_CHECK_APPROX(m.cov(i, p), expect.cov(i, p), 1e-11, 1e-9);
}

}  // namespace

TEST_CASE("em_exp_nonpositive is within a few ulp of std::exp on [-708, 0]", "[learn][em][exp]") {
  rlfd::detail::Rng rng(5);
  double worst = 0.0;
  for (int s = 0; s < 200000; ++s) {
    const double x = s % 2 == 0 ? -708.0 * rng.uniform() : -rng.uniform();
    worst = std::max(worst, ulp_distance(rlfd::detail::em_exp_nonpositive(x), std::exp(x)));
  }
  CHECK(worst <= 2.0);
  CHECK(rlfd::detail::em_exp_nonpositive(0.0) == 1.0);
  CHECK(rlfd::detail::em_exp_nonpositive(-0.0) == 1.0);
  CHECK(rlfd::detail::em_exp_nonpositive(-709.0) == 0.0);
  CHECK(rlfd::detail::em_exp_nonpositive(-std::numeric_limits<double>::infinity()) == 0.0);
  CHECK(std::isnan(rlfd::detail::em_exp_nonpositive(std::numeric_limits<double>::quiet_NaN())));
}

TEST_CASE("em_exp_rows: exp of the shifted rows and their column sums, negligible packets exactly zero",
          "[learn][em][exp]") {
  constexpr Eigen::Index k = 5, c = 64;
  rlfd::detail::Rng rng(8);
  Eigen::Matrix<double, k, c, Eigen::RowMajor> l;
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j < c; ++j)
      l(i, j) = (i == 1 && j >= 16 && j < 32) ? -100.0 - 600.0 * rng.uniform() : -30.0 * rng.uniform();
  for (Eigen::Index j = 0; j < c; ++j) l(0, j) = 0.0;  // the column maximum
  l(3, 40) = std::numeric_limits<double>::quiet_NaN();
  Eigen::Matrix<double, k, c, Eigen::RowMajor> out = l;
  Eigen::Matrix<double, 1, c> mx = Eigen::Matrix<double, 1, c>::Zero(), sum;
  rlfd::detail::em_exp_rows(out.data(), k, c, mx.data(), sum.data());
  double worst = 0.0;
  for (Eigen::Index j = 0; j < c; ++j) {
    double s = 0.0;
    for (Eigen::Index i = 0; i < k; ++i) {
      if (i == 3 && j == 40) {
        CHECK(std::isnan(out(i, j)));
        continue;
      }
      if (i == 1 && j >= 16 && j < 32) {
        CHECK(out(i, j) == 0.0);  // below −73.5: written as zero
        continue;
      }
      worst = std::max(worst, ulp_distance(out(i, j), std::exp(l(i, j))));
      s += out(i, j);
    }
    if (j != 40) CHECK(sum(j) == Approx(s).epsilon(1e-15));
  }
  CHECK(std::isnan(sum(40)));
  CHECK(worst <= 2.0);
}

TEST_CASE("fused EM pass equals a plain E-step and M-step for every K (kernel remainders)", "[learn][em]") {
  for (int k = 1; k <= 13; ++k) {
    INFO("K = " << k);
    check_engine_against_naive(k, 1, 3, 150, 100 + static_cast<std::uint64_t>(k));
  }
}

TEST_CASE("fused EM pass: 8-D, N not a multiple of the chunk, N below one chunk, two frames", "[learn][em]") {
  SECTION("8-D, K = 10, N = 1001") { check_engine_against_naive(10, 1, 8, 1001, 1); }
  SECTION("5-D, K = 3, N = 7 (one partial chunk)") { check_engine_against_naive(3, 1, 5, 7, 2); }
  SECTION("two frames of 4-D, K = 6, N = 333") { check_engine_against_naive(6, 2, 4, 333, 3); }
  SECTION("1-D, K = 2, N = 64 (exactly one chunk)") { check_engine_against_naive(2, 1, 1, 64, 4); }
}

TEST_CASE("fused EM pass: far-away components get exactly zero responsibility and the moments stay exact",
          "[learn][em]") {
  // Two tight, far-apart clusters and a K = 4 model: most (component, chunk) pairs are skipped.
  const auto truth = rlfd::test::random_mixture(4, 6, 40.0, 21);
  const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 700, 22);
  auto m = rlfd::detail::stacked_from_gmm(truth);
  const NaiveStep ref = naive_estep(x, m);
  rlfd::detail::EmEngine<double> engine(x, 1, 6, 4);
  double avg = 0.0;
  std::string message;
  REQUIRE(engine.expectation(m, avg, message));
  CHECK(avg * 700.0 == Approx(ref.total_ll).epsilon(1e-12));
  REQUIRE(engine.maximization(m, 1e-6, message));
  const auto expect = naive_mstep(x, ref.resp, 1, 6, 1e-6);
  RLFD_CHECK_APPROX(m.means, expect.means, 1e-10, 1e-11);
  for (int i = 0; i < 4; ++i) RLFD_CHECK_APPROX(m.cov(i, 0), expect.cov(i, 0), 1e-11, 1e-9);
}
