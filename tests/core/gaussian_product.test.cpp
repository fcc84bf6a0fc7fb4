// Tests of rlfd/core/gaussian.hpp, part 2: the product of Gaussians (Eq. 4) and its workspaces. Oracles:
// the direct formula with explicit inverses in long double, the product-of-densities identity, and
// pbdlib-matlab's productTPGMM0 results (tpgmm01/product_per_demo.csv).
#include "rlfd/core/gaussian.hpp"

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "gaussian_test_support.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"
#include "support/peer_data.hpp"

using namespace gaussian_test;

TEMPLATE_TEST_CASE("Product of Gaussians (Eq. 4) equals the direct formula with explicit inverses",
                   "[core][gaussian][product]", float, double) {
  using Scalar = TestType;
  // The product's error grows with the conditioning of the factors (cond ≤ 25 here).
  const Scalar tol = Scalar(50) * rlfd::test::default_tolerance<Scalar>();
  for (unsigned seed = 0; seed < 40; ++seed) {
    std::mt19937 rng(1000 + seed);
    const Eigen::Index d = 1 + static_cast<Eigen::Index>(seed % 8);
    const std::size_t count = 1 + seed % 4;
    std::vector<rlfd::Gaussian<Scalar>> gs;
    std::vector<LongVector> means;
    std::vector<LongMatrix> covs;
    for (std::size_t p = 0; p < count; ++p) {
      gs.emplace_back(random_vector<Scalar, Eigen::Dynamic>(rng, d, 3.0), random_spd<Scalar, Eigen::Dynamic>(rng, d));
      means.push_back(to_long(gs.back().mean()));
      covs.push_back(to_long(gs.back().covariance()));
    }
    const auto oracle = direct_product(means, covs);
    const long double mean_scale = 1.0L + oracle.first.cwiseAbs().maxCoeff();
    const long double cov_scale = oracle.second.cwiseAbs().maxCoeff();

    // Allocating convenience form.
    const rlfd::Gaussian<Scalar> prod = rlfd::gaussian_product(gs);
    RLFD_CHECK_APPROX(to_long(prod.mean()), oracle.first, tol * mean_scale, 0);
    RLFD_CHECK_APPROX(to_long(prod.covariance()), oracle.second, tol * cov_scale, 0);

    // Workspace form, by Gaussian, by (mean, covariance), and by (mean, precision).
    rlfd::GaussianProductWorkspace<Scalar> ws(d);
    REQUIRE(ws.multiply(gs.data(), gs.size()) == rlfd::GaussianProductStatus::kOk);
    RLFD_CHECK_APPROX(to_long(ws.mean()), oracle.first, tol * mean_scale, 0);
    RLFD_CHECK_APPROX(to_long(ws.covariance()), oracle.second, tol * cov_scale, 0);
    ws.reset();
    for (const auto& g : gs) ws.add(g.mean(), g.covariance());
    REQUIRE(ws.finish() == rlfd::GaussianProductStatus::kOk);
    CHECK(ws.count() == count);
    RLFD_CHECK_APPROX(to_long(ws.mean()), oracle.first, tol * mean_scale, 0);
    RLFD_CHECK_APPROX(to_long(ws.covariance()), oracle.second, tol * cov_scale, 0);
    ws.reset();
    for (const auto& g : gs) ws.add_precision(g.mean(), g.precision());
    REQUIRE(ws.finish() == rlfd::GaussianProductStatus::kOk);
    RLFD_CHECK_APPROX(to_long(ws.covariance()), oracle.second, tol * cov_scale, 0);
    const rlfd::Gaussian<Scalar> from_ws = ws.result();
    RLFD_CHECK_APPROX(to_long(from_ws.mean()), oracle.first, tol * mean_scale, 0);
  }
}

TEMPLATE_TEST_CASE("The product's density is proportional to the product of the densities", "[core][gaussian][product]",
                   float, double) {
  using Scalar = TestType;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Index d = 1 + trial % 5;
    std::vector<rlfd::Gaussian<Scalar>> gs;
    for (int p = 0; p < 3; ++p)
      gs.emplace_back(random_vector<Scalar, Eigen::Dynamic>(rng, d), random_spd<Scalar, Eigen::Dynamic>(rng, d));
    const rlfd::Gaussian<Scalar> prod = rlfd::gaussian_product(gs);
    // Σ_p log N_p(x) − log N(x) does not depend on x.
    double reference = 0.0;
    for (int k = 0; k < 6; ++k) {
      const auto x = random_vector<Scalar, Eigen::Dynamic>(rng, d);
      double value = -static_cast<double>(prod.log_density(x));
      for (const auto& g : gs) value += static_cast<double>(g.log_density(x));
      if (k == 0) reference = value;
      CHECK(value == Approx(reference).margin(500 * static_cast<double>(tol)));
    }
  }
}

TEMPLATE_TEST_CASE("Fixed-size and dynamic product workspaces agree, add_affine maps first",
                   "[core][gaussian][product]", float, double) {
  using Scalar = TestType;
  using V8 = Eigen::Matrix<Scalar, 8, 1>;
  using M8 = Eigen::Matrix<Scalar, 8, 8>;
  const Scalar tol = Scalar(50) * rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(24);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<rlfd::Gaussian<Scalar, 8>> local;
    std::vector<M8> a;
    std::vector<V8> b;
    std::vector<LongVector> means;
    std::vector<LongMatrix> covs;
    for (int p = 0; p < 3; ++p) {
      local.emplace_back(random_vector<Scalar, 8>(rng, 8), random_spd<Scalar, 8>(rng, 8));
      a.push_back(random_spd<Scalar, 8>(rng, 8, 0.5, 2.0));
      b.push_back(random_vector<Scalar, 8>(rng, 8));
      const LongMatrix al = to_long(a.back());
      means.push_back(al * to_long(local.back().mean()) + to_long(b.back()));
      covs.push_back(al * to_long(local.back().covariance()) * al.transpose());
    }
    const auto oracle = direct_product(means, covs);
    rlfd::GaussianProductWorkspace<Scalar, 8> fixed;
    rlfd::GaussianProductWorkspace<Scalar> dynamic(8);
    fixed.reset();
    dynamic.reset();
    for (int p = 0; p < 3; ++p) {
      const auto up = static_cast<std::size_t>(p);
      fixed.add_affine(a[up], b[up], local[up].mean(), local[up].covariance());
      dynamic.add_affine(a[up], b[up], local[up].mean(), local[up].covariance());
    }
    REQUIRE(fixed.finish() == rlfd::GaussianProductStatus::kOk);
    REQUIRE(dynamic.finish() == rlfd::GaussianProductStatus::kOk);
    const long double mean_scale = 1.0L + oracle.first.cwiseAbs().maxCoeff();
    const long double cov_scale = oracle.second.cwiseAbs().maxCoeff();
    RLFD_CHECK_APPROX(to_long(fixed.mean()), oracle.first, 10 * tol * mean_scale, 0);
    RLFD_CHECK_APPROX(to_long(fixed.covariance()), oracle.second, 10 * tol * cov_scale, 0);
    RLFD_CHECK_APPROX(fixed.mean(), dynamic.mean(), 10 * tol * Scalar(mean_scale), 0);
    RLFD_CHECK_APPROX(fixed.covariance(), dynamic.covariance(), 10 * tol * Scalar(cov_scale), 0);
  }
}

TEMPLATE_TEST_CASE("Product workspace reports failures with a status and a safe zero result",
                   "[core][gaussian][product]", float, double) {
  using Scalar = TestType;
  using V = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  rlfd::GaussianProductWorkspace<Scalar> ws(2);
  CHECK(ws.status() == rlfd::GaussianProductStatus::kEmpty);
  ws.reset();
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kEmpty);
  CHECK_THROWS_AS(ws.result(), std::runtime_error);

  // Sum of precisions not SPD: a zero precision, and an indefinite one.
  ws.reset();
  ws.add_precision(V::Zero(2), M::Zero(2, 2));
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kNotPositiveDefinite);
  CHECK(ws.mean().isZero(0));
  CHECK(ws.covariance().isZero(0));
  ws.reset();
  M indefinite(2, 2);
  indefinite << 1, 0, 0, -3;
  ws.add_precision(V::Zero(2), M::Identity(2, 2));
  ws.add_precision(V::Zero(2), indefinite);
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kNotPositiveDefinite);
  // A factor whose covariance is not SPD.
  ws.reset();
  ws.add(V::Zero(2), indefinite);
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kNotPositiveDefinite);
  // NaN in a factor.
  ws.reset();
  V bad = V::Zero(2);
  bad(1) = std::numeric_limits<Scalar>::quiet_NaN();
  ws.add(bad, M::Identity(2, 2));
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kNonFinite);
  CHECK(ws.mean().allFinite());
  ws.reset();
  ws.add_precision(bad, M::Identity(2, 2));
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kNonFinite);
  // Wrong dimension.
  ws.reset();
  ws.add(V::Zero(3), M::Identity(3, 3));
  CHECK(ws.finish() == rlfd::GaussianProductStatus::kDimensionMismatch);
  // It recovers after reset().
  ws.reset();
  ws.add(V::Ones(2), M::Identity(2, 2));
  ws.add(V::Ones(2), M::Identity(2, 2));
  REQUIRE(ws.finish() == rlfd::GaussianProductStatus::kOk);
  RLFD_CHECK_APPROX(ws.covariance(), (Scalar(0.5) * M::Identity(2, 2)).eval(), rlfd::test::default_tolerance<Scalar>(),
                    0);
  RLFD_CHECK_APPROX(ws.mean(), V::Ones(2).eval(), rlfd::test::default_tolerance<Scalar>(), 0);
  CHECK(std::string(rlfd::to_string(rlfd::GaussianProductStatus::kNotPositiveDefinite)).find("positive definite") !=
        std::string::npos);

  // The throwing convenience form.
  std::vector<rlfd::Gaussian<Scalar>> none;
  CHECK_THROWS_AS(rlfd::gaussian_product(none), std::invalid_argument);
  std::vector<rlfd::Gaussian<Scalar>> mixed{rlfd::Gaussian<Scalar>(2), rlfd::Gaussian<Scalar>(3)};
  CHECK_THROWS_WITH(rlfd::gaussian_product(mixed), Catch::Contains("Gaussian 1 has dimension 3"));
  CHECK_THROWS_AS(rlfd::GaussianProductWorkspace<Scalar>(-1), std::invalid_argument);
}

TEST_CASE("Product workspace and fixed-size log-density do not allocate", "[core][gaussian][product]") {
  std::mt19937 rng(25);
  std::vector<rlfd::Gaussian<double, 8>> fixed_gs;
  std::vector<rlfd::Gaussian<double>> dynamic_gs;
  for (int p = 0; p < 3; ++p) {
    fixed_gs.emplace_back(random_vector<double, 8>(rng, 8), random_spd<double, 8>(rng, 8));
    dynamic_gs.emplace_back(fixed_gs.back().mean(), fixed_gs.back().covariance());
  }
  const Eigen::Matrix<double, 8, 8> a = random_spd<double, 8>(rng, 8);
  const Eigen::Matrix<double, 8, 1> b = random_vector<double, 8>(rng, 8);
  const Eigen::MatrixXd a_dyn = a;
  const Eigen::VectorXd b_dyn = b;
  rlfd::GaussianProductWorkspace<double, 8> fixed_ws;
  rlfd::GaussianProductWorkspace<double> dynamic_ws(8);
  rlfd::GaussianProductWorkspace<float, 8> float_ws;
  const rlfd::Gaussian<float, 8> gf(fixed_gs[0].mean().cast<float>(), fixed_gs[0].covariance().cast<float>());
  rlfd::GaussianProductStatus s1{}, s2{}, s3{}, s4{}, s5{};
  double density = 0.0;
  RLFD_REQUIRE_NO_ALLOC {
    s1 = fixed_ws.multiply(fixed_gs.data(), fixed_gs.size());
    s2 = dynamic_ws.multiply(dynamic_gs.data(), dynamic_gs.size());
    fixed_ws.reset();
    for (const auto& g : fixed_gs) fixed_ws.add_affine(a, b, g.mean(), g.covariance());
    s3 = fixed_ws.finish();
    dynamic_ws.reset();
    for (const auto& g : dynamic_gs) {
      dynamic_ws.add_affine(a_dyn, b_dyn, g.mean(), g.covariance());
      dynamic_ws.add(g.mean(), g.covariance());
      dynamic_ws.add_precision(g.mean(), g.precision());
    }
    s4 = dynamic_ws.finish();
    float_ws.reset();
    float_ws.add(gf);
    float_ws.add(gf);
    s5 = float_ws.finish();
    density = fixed_gs[0].log_density(fixed_gs[1].mean());
  }
  CHECK(s1 == rlfd::GaussianProductStatus::kOk);
  CHECK(s2 == rlfd::GaussianProductStatus::kOk);
  CHECK(s3 == rlfd::GaussianProductStatus::kOk);
  CHECK(s4 == rlfd::GaussianProductStatus::kOk);
  CHECK(s5 == rlfd::GaussianProductStatus::kOk);
  CHECK(std::isfinite(density));
}

TEST_CASE("Product of Gaussians matches pbdlib's productTPGMM0 (tpgmm01)", "[core][gaussian][product][peer]") {
  const std::string dir = std::string(RLFD_PEER_DATA_DIR) + "/pbdlib-oracle/tpgmm01/";
  Csv model, frames, product;
  if (std::string(RLFD_PEER_DATA_DIR).empty() || !read_csv(dir + "model_em.csv", model) ||
      !read_csv(dir + "frames.csv", frames) || !read_csv(dir + "product_per_demo.csv", product)) {
    rlfd::test::peer_data_missing("pbdlib-oracle/tpgmm01");
    return;
  }
  using G = rlfd::Gaussian<double, 2>;
  // Learned model: (frame, state) -> local Gaussian.
  std::map<std::pair<int, int>, G> local;
  for (const auto& r : model.rows) {
    const Eigen::Vector2d mu(r[model.column("mu1")], r[model.column("mu2")]);
    Eigen::Matrix2d s;
    s << r[model.column("S11")], r[model.column("S12")], r[model.column("S21")], r[model.column("S22")];
    local.emplace(std::make_pair(static_cast<int>(r[0]), static_cast<int>(r[1])), G(mu, s));
  }
  // Frames: (demo, frame) -> A (row-major in the file), b.
  std::map<std::pair<int, int>, std::pair<Eigen::Matrix2d, Eigen::Vector2d>> frame_of;
  for (const auto& r : frames.rows) {
    Eigen::Matrix2d a;
    a << r[frames.column("A11")], r[frames.column("A12")], r[frames.column("A21")], r[frames.column("A22")];
    const Eigen::Vector2d b(r[frames.column("b1")], r[frames.column("b2")]);
    frame_of[{static_cast<int>(r[0]), static_cast<int>(r[1])}] = {a, b};
  }
  REQUIRE(product.rows.size() == 12);  // 4 demos x 3 states
  rlfd::GaussianProductWorkspace<double, 2> ws;
  for (const auto& r : product.rows) {
    const int demo = static_cast<int>(r[0]);
    const int state = static_cast<int>(r[1]);
    INFO("demo " << demo << ", state " << state);
    std::vector<G> world;
    ws.reset();
    for (int frame = 1; frame <= 2; ++frame) {
      const auto& ab = frame_of.at({demo, frame});
      const G& g = local.at({frame, state});
      world.push_back(g.transformed(ab.first, ab.second));
      ws.add_affine(ab.first, ab.second, g.mean(), g.covariance());
    }
    const G prod = rlfd::gaussian_product(world);
    REQUIRE(ws.finish() == rlfd::GaussianProductStatus::kOk);
    const Eigen::Vector2d mu_ref(r[product.column("mu1")], r[product.column("mu2")]);
    Eigen::Matrix2d s_ref;
    s_ref << r[product.column("S11")], r[product.column("S12")], r[product.column("S21")], r[product.column("S22")];
    RLFD_CHECK_APPROX(prod.mean(), mu_ref, 1e-12 * mu_ref.cwiseAbs().maxCoeff(), 1e-9);
    RLFD_CHECK_APPROX(prod.covariance(), s_ref, 1e-12 * s_ref.cwiseAbs().maxCoeff(), 1e-9);
    RLFD_CHECK_APPROX(ws.mean(), mu_ref, 1e-12 * mu_ref.cwiseAbs().maxCoeff(), 1e-9);
    RLFD_CHECK_APPROX(ws.covariance(), s_ref, 1e-12 * s_ref.cwiseAbs().maxCoeff(), 1e-9);
  }
}
