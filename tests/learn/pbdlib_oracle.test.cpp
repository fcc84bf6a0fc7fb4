// Agreement with pbdlib-matlab (RLFD_PEER_DATA_DIR/pbdlib-oracle): EM from the same initial models,
// GMR, TP-GMM products and reproductions, BIC sweeps. The data and results are read at run time.

#include "learn_test_data.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <string>

using rlfd::test::Csv;
using rlfd::test::read_csv;

namespace {

Eigen::MatrixXd gmr01_data(const std::string& dir) {
  const Csv demos = read_csv(dir + "/gmr01/demos.csv");
  return rlfd::test::columns_as_matrix(demos, 2, 3, [](const std::vector<double>&) { return true; });
}

}  // namespace

TEST_CASE("pbdlib gmr01: time-based initialisation equals init_GMM_timeBased", "[learn][pbdlib]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const Eigen::MatrixXd data = gmr01_data(dir);
  REQUIRE(data.cols() == 1000);
  auto options = rlfd::EmOptions<double>::pbdlib_gmm();
  options.max_iterations = 1;
  options.min_iterations = 1;
  // One EM iteration from our init must equal one iteration from pbdlib's init: compare inits directly
  // through a zero-iteration surrogate — fit from the oracle's init and from ours, 1 step each.
  const auto oracle_init = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/model_init.csv"), 3);
  const auto ours = rlfd::fit_gmm(data, 4, options);
  const auto theirs = rlfd::fit_gmm(data, oracle_init, options);
  rlfd::test::check_mixtures_close(ours.model, theirs.model, 1e-10);
  CHECK(ours.result.log_likelihood_history[0] == Approx(theirs.result.log_likelihood_history[0]).epsilon(1e-12));
}

TEST_CASE("pbdlib gmr01: EM from the time-based init matches model_em.csv", "[learn][pbdlib]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const Eigen::MatrixXd data = gmr01_data(dir);
  const auto init = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/model_init.csv"), 3);
  const auto expected = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/model_em.csv"), 3);
  const auto fit = rlfd::fit_gmm(data, init, rlfd::EmOptions<double>::pbdlib_gmm());
  const Csv hist = read_csv(dir + "/gmr01/em_LL_history.csv");
  CHECK(fit.result.status == rlfd::EmStatus::kConverged);
  CHECK(fit.result.iterations == static_cast<int>(hist.rows.size()));
  CHECK(fit.result.iterations == 33);
  REQUIRE(fit.result.log_likelihood_history.size() == hist.rows.size());
  for (std::size_t i = 0; i < hist.rows.size(); ++i)
    CHECK(fit.result.log_likelihood_history[i] == Approx(hist.rows[i][1]).epsilon(1e-10));
  rlfd::test::check_mixtures_close(fit.model, expected, 1e-8);
}

TEST_CASE("pbdlib gmr01: EM from the k-means init matches kmeans_model_em.csv", "[learn][pbdlib]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const Eigen::MatrixXd data = gmr01_data(dir);
  const auto init = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/kmeans_model_init.csv"), 3);
  const auto expected = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/kmeans_model_em.csv"), 3);
  const auto fit = rlfd::fit_gmm(data, init, rlfd::EmOptions<double>::pbdlib_gmm());
  const Csv hist = read_csv(dir + "/gmr01/kmeans_em_LL_history.csv");
  CHECK(fit.result.iterations == static_cast<int>(hist.rows.size()));
  REQUIRE(fit.result.log_likelihood_history.size() == hist.rows.size());
  for (std::size_t i = 0; i < hist.rows.size(); ++i)
    CHECK(fit.result.log_likelihood_history[i] == Approx(hist.rows[i][1]).epsilon(1e-10));
  rlfd::test::check_mixtures_close(fit.model, expected, 1e-8);
}

TEST_CASE("pbdlib gmr01: GMR mean, covariance and activations match gmr.csv", "[learn][pbdlib]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const auto model = rlfd::test::mixture_from_csv(read_csv(dir + "/gmr01/model_em.csv"), 3);
  rlfd::GmrOptions<double> go;
  go.output_regularization = 1e-4;  // demo_GMR01 passes its model.params_diagRegFact (1e-4) to GMR

  const rlfd::Gmr<double, 1, 2> gmr(model, {0}, {1, 2}, go);
  auto ws = gmr.make_workspace();
  const Csv out = read_csv(dir + "/gmr01/gmr.csv");
  REQUIRE(out.rows.size() == 200);
  for (const auto& r : out.rows) {
    Eigen::Matrix<double, 1, 1> t;
    t << r[1];
    Eigen::Vector2d mean;
    Eigen::Matrix2d cov;
    REQUIRE(gmr.predict(t, mean, cov, ws) == rlfd::GmrStatus::kOk);
    const Eigen::Vector2d em(r[2], r[3]);
    Eigen::Matrix2d ec;
    ec << r[4], r[5], r[6], r[7];
    const Eigen::Vector4d eh(r[8], r[9], r[10], r[11]);
    INFO("k = " << r[0]);
    RLFD_CHECK_APPROX(mean, em, 1e-12, 1e-9);
    RLFD_CHECK_APPROX(cov, ec, 1e-12, 1e-9);
    RLFD_CHECK_APPROX(ws.h, eh, 1e-14, 1e-9);
  }
}

// ------------------------------------------------------------------------------------------ TP-GMM
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"

namespace {

rlfd::TaskParameterizedGmm<double> tpgmm_from_csv(const Csv& csv, int dim, int frames) {
  std::vector<rlfd::GaussianMixture<double>> per_frame;
  for (int p = 1; p <= frames; ++p) per_frame.push_back(rlfd::test::mixture_from_csv(csv, dim, p));
  const int k = per_frame[0].num_components();
  rlfd::TaskParameterizedGmm<double> m(k, frames, dim);
  m.priors = per_frame[0].priors;
  for (int i = 0; i < k; ++i)
    for (int p = 0; p < frames; ++p) {
      m.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] =
          per_frame[static_cast<std::size_t>(p)].means[static_cast<std::size_t>(i)];
      m.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] =
          per_frame[static_cast<std::size_t>(p)].covariances[static_cast<std::size_t>(i)];
    }
  return m;
}

void check_tpgmm_close(const rlfd::TaskParameterizedGmm<double>& a, const rlfd::TaskParameterizedGmm<double>& b,
                       double rel) {
  REQUIRE(a.num_frames() == b.num_frames());
  for (int p = 0; p < a.num_frames(); ++p) {
    INFO("frame " << p);
    rlfd::test::check_mixtures_close(a.frame_mixture(p), b.frame_mixture(p), rel);
  }
}

/// frames.csv rows: demo,frame,A (row-major dim×dim),b (dim) → frames[demo][frame].
std::vector<std::vector<rlfd::TaskFrame<double>>> frames_from_csv(const Csv& csv, int dim) {
  std::vector<std::vector<rlfd::TaskFrame<double>>> out;
  for (const auto& r : csv.rows) {
    const std::size_t m = static_cast<std::size_t>(r[0]) - 1;
    if (out.size() <= m) out.resize(m + 1);
    Eigen::MatrixXd a(dim, dim);
    Eigen::VectorXd b(dim);
    for (int i = 0; i < dim; ++i) {
      for (int j = 0; j < dim; ++j) a(i, j) = r[static_cast<std::size_t>(2 + i * dim + j)];
      b(i) = r[static_cast<std::size_t>(2 + dim * dim + i)];
    }
    out[m].emplace_back(a, b);
  }
  return out;
}

std::vector<rlfd::Demonstration<double>> demos_from_csv(const Csv& demos, const Csv& frames, int dim,
                                                        rlfd::SampleLayout layout) {
  const auto f = frames_from_csv(frames, dim);
  std::vector<rlfd::Demonstration<double>> out;
  for (std::size_t m = 0; m < f.size(); ++m) {
    const Eigen::MatrixXd x = rlfd::test::columns_as_matrix(
        demos, 2, dim, [m](const std::vector<double>& r) { return static_cast<std::size_t>(r[0]) == m + 1; });
    out.emplace_back(x, f[m], layout, "demonstration " + std::to_string(m));
  }
  return out;
}

}  // namespace

TEST_CASE("pbdlib tpgmr01: frame data, time-based init and EM match", "[learn][pbdlib][tpgmm]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const auto demos = demos_from_csv(read_csv(dir + "/tpgmr01/demos.csv"), read_csv(dir + "/tpgmr01/frames.csv"), 3,
                                    rlfd::SampleLayout::time_first());
  REQUIRE(demos.size() == 4);
  const auto fd = rlfd::frame_data(demos);
  REQUIRE(fd.size() == 2);
  const Csv dif = read_csv(dir + "/tpgmr01/data_in_frames.csv");
  for (int p = 0; p < 2; ++p) {
    const Eigen::MatrixXd expected = rlfd::test::columns_as_matrix(
        dif, 3, 3, [p](const std::vector<double>& r) { return static_cast<int>(r[2]) == p + 1; });
    RLFD_CHECK_APPROX(fd[static_cast<std::size_t>(p)], expected, 1e-13, 1e-12);
  }
  const auto init = tpgmm_from_csv(read_csv(dir + "/tpgmr01/model_init.csv"), 3, 2);
  const auto expected = tpgmm_from_csv(read_csv(dir + "/tpgmr01/model_em.csv"), 3, 2);
  const auto options = rlfd::EmOptions<double>::pbdlib_tpgmm(1e-4);
  {
    auto one = options;
    one.min_iterations = one.max_iterations = 1;
    const auto ours = rlfd::fit_tpgmm(fd, 3, one);
    const auto theirs = rlfd::fit_tpgmm(fd, init, one);
    check_tpgmm_close(ours.model, theirs.model, 1e-10);
  }
  const auto fit = rlfd::fit_tpgmm(fd, init, options);
  CHECK(fit.result.status == rlfd::EmStatus::kConverged);
  CHECK(fit.result.iterations == 6);
  CHECK(fit.result.log_likelihood_history.front() == Approx(1.7796722839066255).epsilon(1e-10));
  check_tpgmm_close(fit.model, expected, 1e-8);
}

TEST_CASE("pbdlib tpgmr01: per-frame GMR and both reproduction methods match", "[learn][pbdlib][tpgmm]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const auto model = tpgmm_from_csv(read_csv(dir + "/tpgmr01/model_em.csv"), 3, 2);
  // GMR in each frame (+1e-4 I as the demo).
  {
    rlfd::GmrOptions<double> go;
    go.output_regularization = 1e-4;
    const Csv g = read_csv(dir + "/tpgmr01/gmr_per_frame.csv");
    const Csv h = read_csv(dir + "/tpgmr01/gmr_per_frame_activations.csv");
    REQUIRE(g.rows.size() == 400);
    for (std::size_t r = 0; r < g.rows.size(); ++r) {
      const auto& row = g.rows[r];
      const int p = static_cast<int>(row[0]) - 1;
      const rlfd::Gmr<double, 1, 2> gmr(model.frame_mixture(p), {0}, {1, 2}, go);
      auto ws = gmr.make_workspace();
      Eigen::Matrix<double, 1, 1> t(row[2]);
      Eigen::Vector2d mean;
      Eigen::Matrix2d cov;
      REQUIRE(gmr.predict(t, mean, cov, ws) == rlfd::GmrStatus::kOk);
      Eigen::Matrix2d ec;
      ec << row[5], row[6], row[7], row[8];
      INFO("frame " << p << ", k " << row[1]);
      RLFD_CHECK_APPROX(mean, Eigen::Vector2d(row[3], row[4]), 1e-12, 1e-9);
      RLFD_CHECK_APPROX(cov, ec, 1e-13, 1e-9);
      RLFD_CHECK_APPROX(ws.h, Eigen::Vector3d(h.rows[r][2], h.rows[r][3], h.rows[r][4]), 1e-14, 1e-9);
    }
  }
  const Csv rf = read_csv(dir + "/tpgmr01/repro_frames.csv");
  const auto frames = frames_from_csv(rf, 3);
  REQUIRE(frames.size() == 8);
  const Csv gtp = read_csv(dir + "/tpgmr01/repro_gmr_then_product.csv");
  const Csv ptg = read_csv(dir + "/tpgmr01/repro_product_then_gmr.csv");
  rlfd::TpReproductionOptions<double> per_frame_opts;
  per_frame_opts.gmr.output_regularization = 1e-4;
  rlfd::TpGmrPerFrame<double, 1, 2> per_frame(model, {0}, {1, 2}, per_frame_opts);
  auto ws1 = per_frame.make_workspace();
  rlfd::TpReproductionOptions<double> product_opts;
  product_opts.gmr.output_regularization = 1e-8;  // pbdlib GMR default
  rlfd::TpGmr<double, 3, 1, 2> product(model, {0}, {1, 2}, product_opts);
  auto ws2 = product.make_workspace();
  for (std::size_t n = 0; n < frames.size(); ++n) {
    INFO("repro " << n + 1);
    for (int p = 0; p < 2; ++p) {
      REQUIRE(per_frame.set_frame(p, frames[n][static_cast<std::size_t>(p)]));
      REQUIRE(product.set_frame(p, frames[n][static_cast<std::size_t>(p)]));
    }
    REQUIRE(product.update() == rlfd::ProductStatus::kOk);
    // the product GMM itself
    char name[64];
    std::snprintf(name, sizeof name, "/tpgmr01/repro%02d_product_gmm.csv", static_cast<int>(n + 1));
    const auto expected_product = rlfd::test::mixture_from_csv(read_csv(dir + name), 3);
    rlfd::test::check_mixtures_close(rlfd::GaussianMixture<double>(product.product().product()), expected_product,
                                     1e-9);
    for (const Csv* csv : {&gtp, &ptg}) {
      for (const auto& row : csv->rows) {
        if (static_cast<std::size_t>(row[0]) != n + 1) continue;
        Eigen::Matrix<double, 1, 1> t(row[2]);
        Eigen::Vector2d mean;
        Eigen::Matrix2d cov;
        const auto st = csv == &gtp ? per_frame.predict(t, mean, cov, ws1) : product.predict(t, mean, cov, ws2);
        REQUIRE(st == rlfd::GmrStatus::kOk);
        Eigen::Matrix2d ec;
        ec << row[5], row[6], row[7], row[8];
        INFO((csv == &gtp ? "gmr-then-product" : "product-then-gmr") << ", k " << row[1]);
        RLFD_CHECK_APPROX(mean, Eigen::Vector2d(row[3], row[4]), 1e-12, 1e-9);
        RLFD_CHECK_APPROX(cov, ec, 1e-14, 1e-9);
      }
    }
  }
}

TEST_CASE("pbdlib tpgmm01: EM from the k-means init and the per-demo products match", "[learn][pbdlib][tpgmm]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  const auto demos = demos_from_csv(read_csv(dir + "/tpgmm01/demos.csv"), read_csv(dir + "/tpgmm01/frames.csv"), 2,
                                    rlfd::SampleLayout::plain());
  const auto fd = rlfd::frame_data(demos);
  const auto init = tpgmm_from_csv(read_csv(dir + "/tpgmm01/model_init.csv"), 2, 2);
  const auto expected = tpgmm_from_csv(read_csv(dir + "/tpgmm01/model_em.csv"), 2, 2);
  const auto fit = rlfd::fit_tpgmm(fd, init, rlfd::EmOptions<double>::pbdlib_tpgmm());
  CHECK(fit.result.iterations == 35);
  check_tpgmm_close(fit.model, expected, 1e-8);
  const Csv prod = read_csv(dir + "/tpgmm01/product_per_demo.csv");
  const auto frames = frames_from_csv(read_csv(dir + "/tpgmm01/frames.csv"), 2);
  for (std::size_t m = 0; m < frames.size(); ++m) {
    Csv sub;
    sub.header = prod.header;
    for (const auto& r : prod.rows)
      if (static_cast<std::size_t>(r[0]) == m + 1) sub.rows.push_back(std::vector<double>(r.begin() + 1, r.end()));
    const auto expected_product = rlfd::test::mixture_from_csv(sub, 2);
    INFO("demo " << m + 1);
    rlfd::test::check_mixtures_close(rlfd::product_of_frames(expected, frames[m]), expected_product, 1e-9);
  }
}

TEST_CASE("pbdlib gmr01 and tpgmr01: BIC sweeps match", "[learn][pbdlib][bic]") {
  const std::string dir = rlfd::test::pbdlib_oracle_dir();
  if (dir.empty()) return;
  {
    const Eigen::MatrixXd data = gmr01_data(dir);
    const Csv sweep = read_csv(dir + "/gmr01/bic_sweep.csv");
    const auto sel = rlfd::select_gmm_components(data, 1, 10, rlfd::EmOptions<double>::pbdlib_gmm());
    REQUIRE(sel.curve.bic.size() == sweep.rows.size());
    for (std::size_t i = 0; i < sweep.rows.size(); ++i) {
      INFO("gmr01 K = " << sweep.rows[i][0]);
      CHECK(sel.curve.num_parameters[i] == static_cast<long long>(sweep.rows[i][2]));
      CHECK(sel.curve.log_likelihood[i] == Approx(sweep.rows[i][1]).epsilon(1e-8));
      CHECK(sel.curve.bic[i] == Approx(sweep.rows[i][3]).epsilon(1e-8));
      char name[64];
      std::snprintf(name, sizeof name, "/gmr01/bic_model_K%02d.csv", static_cast<int>(i + 1));
      const auto expected = rlfd::test::mixture_from_csv(read_csv(dir + name), 3);
      const auto fit = rlfd::fit_gmm(data, static_cast<int>(i + 1), rlfd::EmOptions<double>::pbdlib_gmm());
      rlfd::test::check_mixtures_close(fit.model, expected, 1e-8);
    }
    std::size_t best = 0;
    for (std::size_t i = 1; i < sweep.rows.size(); ++i)
      if (sweep.rows[i][3] < sweep.rows[best][3]) best = i;
    CHECK(sel.curve.best_num_components == static_cast<int>(sweep.rows[best][0]));
  }
  {
    const auto demos = demos_from_csv(read_csv(dir + "/tpgmr01/demos.csv"), read_csv(dir + "/tpgmr01/frames.csv"), 3,
                                      rlfd::SampleLayout::time_first());
    const auto fd = rlfd::frame_data(demos);
    const Csv sweep = read_csv(dir + "/tpgmr01/bic_sweep.csv");
    const auto sel = rlfd::select_tpgmm_components(fd, 1, static_cast<int>(sweep.rows.size()),
                                                   rlfd::EmOptions<double>::pbdlib_tpgmm(1e-4));
    for (std::size_t i = 0; i < sweep.rows.size(); ++i) {
      INFO("tpgmr01 K = " << sweep.rows[i][0] << ", iterations " << sel.curve.iterations[i]);
      CHECK(sel.curve.num_parameters[i] == static_cast<long long>(sweep.rows[i][2]));
      CHECK(sel.curve.log_likelihood[i] == Approx(sweep.rows[i][1]).epsilon(1e-8));
      CHECK(sel.curve.bic[i] == Approx(sweep.rows[i][3]).epsilon(1e-8));
    }
  }
}
