// k-means: reproducibility from the seed, recovery of separated clusters, the Lloyd fixed point
// (brute-force oracle, also in 1..13 dimensions for the vectorised kernels), restarts keeping the best
// inertia, empty-cluster repair, bad input.

#include "rlfd/learn/kmeans.hpp"
#include "learn_test_mixtures.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <limits>
#include <set>
#include <vector>

TEMPLATE_TEST_CASE("kmeans recovers well-separated clusters and is a Lloyd fixed point", "[learn][kmeans]", float,
                   double) {
  using Scalar = TestType;
  const auto truth = rlfd::test::random_mixture(5, 8, 14.0, 3);
  std::vector<int> labels;
  const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> x =
      rlfd::test::sample_mixture(truth, 1000, 4, &labels).cast<Scalar>();
  rlfd::KmeansOptions<Scalar> o;
  o.seed = 42;
  const auto r = rlfd::kmeans<Scalar>(x, 5, o);
  CHECK(r.converged);
  // same partition as the truth, up to a relabelling
  std::vector<int> map(5, -1);
  bool consistent = true;
  for (std::size_t j = 0; j < labels.size(); ++j) {
    int& m = map[static_cast<std::size_t>(labels[j])];
    if (m < 0) m = r.labels[j];
    consistent = consistent && m == r.labels[j];
  }
  CHECK(consistent);
  CHECK(std::set<int>(map.begin(), map.end()).size() == 5u);
  // brute force: every sample's label is its nearest centre, every centre is its members' mean
  Scalar inertia(0);
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    Scalar best = std::numeric_limits<Scalar>::max();
    int arg = -1;
    for (int k = 0; k < 5; ++k) {
      const Scalar d = (x.col(j) - r.centers.col(k)).squaredNorm();
      if (d < best) {
        best = d;
        arg = k;
      }
    }
    CHECK(arg == r.labels[static_cast<std::size_t>(j)]);
    inertia += best;
  }
  for (int k = 0; k < 5; ++k) {
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mean = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(8);
    int n = 0;
    for (Eigen::Index j = 0; j < x.cols(); ++j)
      if (r.labels[static_cast<std::size_t>(j)] == k) {
        mean += x.col(j);
        ++n;
      }
    CHECK(n == r.counts[static_cast<std::size_t>(k)]);
    const Scalar tol = Scalar(1000) * std::numeric_limits<Scalar>::epsilon();
    RLFD_CHECK_APPROX(r.centers.col(k), (mean / static_cast<Scalar>(n)).eval(), tol * Scalar(30), tol);
  }
  CHECK(static_cast<double>(r.inertia) == Approx(static_cast<double>(inertia)).epsilon(1e-4));
}

TEST_CASE("kmeans is reproducible from the seed and restarts keep the best inertia", "[learn][kmeans]") {
  const auto truth = rlfd::test::random_mixture(6, 3, 1.5, 8);  // overlapping: local optima exist
  const Eigen::MatrixXd x = rlfd::test::sample_mixture(truth, 600, 1);
  rlfd::KmeansOptions<double> o;
  o.seed = 7;
  o.restarts = 1;
  const auto a = rlfd::kmeans(x, 6, o);
  const auto b = rlfd::kmeans(x, 6, o);
  CHECK(a.labels == b.labels);
  CHECK(a.inertia == b.inertia);
  double best_single = std::numeric_limits<double>::infinity();
  for (std::uint64_t s = 0; s < 8; ++s) {
    o.seed = 100 + s;
    best_single = std::min(best_single, rlfd::kmeans(x, 6, o).inertia);
  }
  o.restarts = 8;
  o.seed = 100;
  const auto multi = rlfd::kmeans(x, 6, o);
  CHECK(multi.inertia <= best_single * (1 + 1e-12));
}

TEST_CASE("kmeans repairs empty clusters", "[learn][kmeans]") {
  // 7 samples at only 2 distinct points, K = 4: seeding must pick duplicates, clusters go empty.
  Eigen::MatrixXd x(2, 7);
  x << 0, 0, 0, 0, 0, 10, 10, 0, 0, 0, 0, 0, 10, 10;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    rlfd::KmeansOptions<double> o;
    o.seed = seed;
    const auto r = rlfd::kmeans(x, 4, o);
    for (int c : r.counts) CHECK(c >= 1);
    CHECK(std::set<int>(r.labels.begin(), r.labels.end()).size() == 4u);
    CHECK(r.centers.allFinite());
    CHECK(r.inertia == Approx(0.0).margin(1e-12));
  }
}

TEST_CASE("kmeans rejects bad input with a clear message", "[learn][kmeans]") {
  Eigen::MatrixXd x = Eigen::MatrixXd::Random(3, 10);
  CHECK_THROWS_WITH(rlfd::kmeans(x, 11), Catch::Contains("exceeds the number of samples"));
  CHECK_THROWS_WITH(rlfd::kmeans(x, 0), Catch::Contains(">= 1"));
  CHECK_THROWS_WITH(rlfd::kmeans(Eigen::MatrixXd(3, 0), 1), Catch::Contains("empty"));
  x(1, 4) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(rlfd::kmeans(x, 2), Catch::Contains("sample 4") && Catch::Contains("dimension 1"));
}

TEMPLATE_TEST_CASE(
    "kmeans in 1..13 dimensions, N not a multiple of the vector block: a Lloyd fixed point (brute force)",
    "[learn][kmeans]", float, double) {
  using Scalar = TestType;
  for (int dim : {1, 2, 3, 5, 7, 8, 13}) {
    INFO("dim = " << dim);
    const auto truth = rlfd::test::random_mixture(6, dim, 2.0, 40 + static_cast<std::uint64_t>(dim));  // overlapping
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> x =
        rlfd::test::sample_mixture(truth, 997, 3).cast<Scalar>();
    rlfd::KmeansOptions<Scalar> o;
    o.seed = 5;
    o.restarts = 2;
    o.max_iterations = 300;
    const auto r = rlfd::kmeans<Scalar>(x, 6, o);
    REQUIRE(r.converged);
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    std::vector<int> counts(6, 0);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      const int l = r.labels[static_cast<std::size_t>(j)];
      ++counts[static_cast<std::size_t>(l)];
      Scalar best = std::numeric_limits<Scalar>::max();
      for (int k = 0; k < 6; ++k) best = std::min(best, (x.col(j) - r.centers.col(k)).squaredNorm());
      // the assigned centre is the nearest (up to the rounding of the distance expansion)
      CHECK((x.col(j) - r.centers.col(l)).squaredNorm() <=
            best + Scalar(200) * eps * (x.col(j).squaredNorm() + Scalar(1)));
    }
    CHECK(counts == r.counts);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mean = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Zero(dim);
      for (Eigen::Index j = 0; j < x.cols(); ++j)
        if (r.labels[static_cast<std::size_t>(j)] == k) mean += x.col(j);
      mean /= static_cast<Scalar>(counts[static_cast<std::size_t>(k)]);
      RLFD_CHECK_APPROX(r.centers.col(k), mean, Scalar(1000) * eps * Scalar(30), Scalar(1000) * eps);
    }
  }
}
