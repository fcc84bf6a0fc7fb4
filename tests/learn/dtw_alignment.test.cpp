// Tests of reference selection (Eq. 3) and alignment (learn/dtw.hpp): LASA handwriting, a synthetic
// time-warped copy, serial vs parallel, symmetric shortcut vs full computation, the warp itself.
#include "rlfd/learn/dtw.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/io/csv.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

namespace {

using Index = Eigen::Index;

std::vector<Eigen::MatrixXd> load_lasa(const std::string& shape) {
  std::vector<Eigen::MatrixXd> demos;
  for (int d = 1; d <= 7; ++d) {
    const auto t =
        rlfd::read_csv(std::string(RLFD_TEST_DATA_DIR) + "/lasa/" + shape + "_demo" + std::to_string(d) + ".csv");
    Eigen::MatrixXd x(3, t.values.rows());
    x.row(0) = t.values.col(t.column("t")).transpose();
    x.row(1) = t.values.col(t.column("x")).transpose();
    x.row(2) = t.values.col(t.column("y")).transpose();
    demos.push_back(x);
  }
  return demos;
}

// Spread of a set of equally long 2-D trajectories (rows 1, 2): the mean over sample indices n of the
// RMS distance of the demonstrations to their mean at n.
double spread(const std::vector<Eigen::MatrixXd>& demos) {
  const Index n = demos[0].cols();
  double total = 0.0;
  for (Index k = 0; k < n; ++k) {
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (const auto& d : demos) mean += d.block<2, 1>(1, k);
    mean /= static_cast<double>(demos.size());
    double sq = 0.0;
    for (const auto& d : demos) sq += (d.block<2, 1>(1, k) - mean).squaredNorm();
    total += std::sqrt(sq / static_cast<double>(demos.size()));
  }
  return total / static_cast<double>(n);
}

Eigen::MatrixXd random_poses(Index n, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd x(8, n);
  for (Index s = 0; s < n; ++s) {
    x(0, s) = 0.01 * static_cast<double>(s);
    for (int r = 1; r < 4; ++r) x(r, s) = g(rng);
    Eigen::Vector4d q(g(rng), g(rng), g(rng), g(rng));
    x.col(s).segment<4>(4) = q.normalized();
  }
  return x;
}

// Plain O(NM) DTW cost, no band, for the pose cost with the core's quat_angle.
double naive_pose_dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, const Eigen::VectorXd& alpha,
                      const Eigen::VectorXd& beta) {
  const Index n = a.cols(), m = b.cols();
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(n + 1, m + 1, std::numeric_limits<double>::infinity());
  d(0, 0) = 0.0;
  for (Index i = 1; i <= n; ++i)
    for (Index j = 1; j <= m; ++j) {
      const double c = alpha(i - 1) * (a.col(i - 1).segment<3>(1) - b.col(j - 1).segment<3>(1)).norm() +
                       beta(i - 1) * rlfd::quat_angle(a.col(i - 1).segment<4>(4), b.col(j - 1).segment<4>(4));
      d(i, j) = c + std::min({d(i - 1, j - 1), d(i - 1, j), d(i, j - 1)});
    }
  return d(n, m);
}

}  // namespace

TEST_CASE("LASA handwriting: alignment onto the chosen reference shrinks the spread", "[learn][dtw][lasa]") {
  Eigen::VectorXd w(3);
  w << 0.0, 1.0, 1.0;  // time row ignored by the cost
  rlfd::DtwBatchOptions batch;
  batch.num_threads = 2;
  double ratio_sum = 0.0;
  for (const char* shape : {"Sshape", "CShape", "GShape", "Angle", "Worm"}) {
    INFO("shape " << shape);
    const auto demos = load_lasa(shape);
    const auto choice = rlfd::select_reference_euclidean<double>(demos, w, batch);
    const auto al = rlfd::align_euclidean<double>(demos, choice.reference, w, batch, rlfd::DtwSampleLayout{0, -1});
    const double before = spread(demos);
    const double after = spread(al.aligned);
    // Figures for docs/theory.md section 4 (printed with -s).
    std::cout << "[lasa] " << shape << ": reference demo " << choice.reference + 1 << ", spread before " << before
              << ", after " << after << " (ratio " << after / before << ")\n";
    // The demonstrations also differ in shape (start points, curvature), which no warp removes; the
    // timing part of the spread goes: measured ratios after/before are 0.49 ... 0.73 (docs/theory.md).
    CHECK(after < 0.8 * before);
    ratio_sum += after / before;
    // Time of the aligned set is the reference's; the reference is unchanged by its own alignment.
    for (const auto& a : al.aligned) CHECK(a.row(0) == demos[static_cast<std::size_t>(choice.reference)].row(0));
    CHECK(al.aligned[static_cast<std::size_t>(choice.reference)] == demos[static_cast<std::size_t>(choice.reference)]);
    CHECK(al.costs[static_cast<std::size_t>(choice.reference)] == 0.0);
    // Eq. 3: the reference minimises the summed costs, and the similarity is the row sum.
    for (Index i = 0; i < 7; ++i) {
      CHECK(choice.similarity(choice.reference) <= choice.similarity(i));
      CHECK(choice.similarity(i) == Approx(choice.pairwise.row(i).sum()).epsilon(1e-14));
    }
    CHECK(choice.used_symmetry);
  }
  CHECK(ratio_sum / 5.0 < 0.65);
}

TEST_CASE("a synthetic time-warped copy of a LASA demonstration is recovered", "[learn][dtw][lasa]") {
  const auto demos = load_lasa("Sshape");
  const Eigen::MatrixXd& x = demos[2];
  const Index n = x.cols(), m = 800;
  // Warp: demo position phi(u) = u - a sin(2 pi u) / (2 pi), u in [0, 1], strictly increasing for a < 1.
  const double pi = std::acos(-1.0), a = 0.6;
  const auto phi = [&](double u) { return u - a * std::sin(2 * pi * u) / (2 * pi); };
  Eigen::MatrixXd y(3, m);
  for (Index j = 0; j < m; ++j) {
    const double pos = phi(static_cast<double>(j) / static_cast<double>(m - 1)) * static_cast<double>(n - 1);
    const Index k = std::min<Index>(static_cast<Index>(pos), n - 2);
    const double f = pos - static_cast<double>(k);
    y.col(j) = (1 - f) * x.col(k) + f * x.col(k + 1);
    y(0, j) = 0.005 * static_cast<double>(j);
  }
  Eigen::VectorXd w(3);
  w << 0.0, 1.0, 1.0;
  const auto r = rlfd::dtw_euclidean<double>(x, y, rlfd::DtwOptions{}, w);
  double worst = 0.0, mean_dev = 0.0;
  for (const auto& p : r.path) {
    const double truth = phi(static_cast<double>(p.j) / static_cast<double>(m - 1)) * static_cast<double>(n - 1);
    worst = std::max(worst, std::abs(static_cast<double>(p.i) - truth));
    mean_dev += std::abs(static_cast<double>(p.i) - truth);
  }
  mean_dev /= static_cast<double>(r.path.size());
  INFO("worst deviation " << worst << " samples, mean " << mean_dev);
  // The demonstration starts and ends at rest, where samples are nearly equal and the warp is not
  // identifiable; elsewhere the recovered warp follows the true one to within a few samples.
  CHECK(mean_dev < 2.0);
  Index inner_worst = 0;
  for (const auto& p : r.path) {
    if (p.i < 50 || p.i > n - 50) continue;
    const double truth = phi(static_cast<double>(p.j) / static_cast<double>(m - 1)) * static_cast<double>(n - 1);
    inner_worst = std::max(inner_worst, static_cast<Index>(std::ceil(std::abs(static_cast<double>(p.i) - truth))));
  }
  CHECK(inner_worst <= 4);
  // Warping the copy back onto the original reproduces it closely (the shape spans ~ 40 units).
  const Eigen::MatrixXd back = rlfd::warp_to_reference<double>(x, y, r.path, rlfd::DtwSampleLayout{0, -1});
  const double err = (back.bottomRows(2) - x.bottomRows(2)).colwise().norm().maxCoeff();
  INFO("max error after warping back: " << err);
  CHECK(err < 0.5);
  CHECK(back.row(0) == x.row(0));
}

TEST_CASE("reference selection: parallel equals serial; symmetry shortcut equals full computation", "[learn][dtw]") {
  std::mt19937_64 rng(42);
  std::vector<Eigen::MatrixXd> demos;
  for (int d = 0; d < 6; ++d) demos.push_back(random_poses(20 + 3 * d, rng));
  std::vector<Eigen::VectorXd> alpha, beta, calpha, cbeta;
  for (const auto& d : demos) {
    alpha.push_back(Eigen::VectorXd::Random(d.cols()).cwiseAbs());
    beta.push_back(Eigen::VectorXd::Random(d.cols()).cwiseAbs());
    calpha.push_back(Eigen::VectorXd::Constant(d.cols(), 0.25));
    cbeta.push_back(Eigen::VectorXd::Constant(d.cols(), 0.75));
  }
  rlfd::DtwBatchOptions serial, parallel, full;
  serial.num_threads = 1;
  parallel.num_threads = 3;
  full.num_threads = 2;
  full.exploit_symmetry = false;

  // Per-reference-time weights: not symmetric; both orders computed, each equal to the naive DTW.
  const auto s = rlfd::select_reference_pose<double>(demos, alpha, beta, serial);
  const auto p = rlfd::select_reference_pose<double>(demos, alpha, beta, parallel);
  CHECK_FALSE(s.used_symmetry);
  CHECK(s.pairwise == p.pairwise);
  CHECK(s.reference == p.reference);
  Index argmin = 0;
  Eigen::VectorXd sums = Eigen::VectorXd::Zero(6);
  for (std::size_t i = 0; i < 6; ++i)
    for (std::size_t j = 0; j < 6; ++j) {
      const double expected = i == j ? 0.0 : naive_pose_dtw(demos[i], demos[j], alpha[i], beta[i]);
      CHECK(s.pairwise(static_cast<Index>(i), static_cast<Index>(j)) == Approx(expected).epsilon(1e-12));
      sums(static_cast<Index>(i)) += expected;
    }
  for (Index i = 1; i < 6; ++i)
    if (sums(i) < sums(argmin)) argmin = i;
  CHECK(s.reference == argmin);
  CHECK((s.pairwise - s.pairwise.transpose()).cwiseAbs().maxCoeff() > 1e-6);

  // Constant weights: symmetric; the shortcut computes each pair once and agrees with the full matrix.
  const auto c = rlfd::select_reference_pose<double>(demos, calpha, cbeta, parallel);
  const auto cf = rlfd::select_reference_pose<double>(demos, calpha, cbeta, full);
  CHECK(c.used_symmetry);
  CHECK_FALSE(cf.used_symmetry);
  RLFD_CHECK_APPROX(c.pairwise, cf.pairwise, 0, 1e-13);
  CHECK(c.reference == cf.reference);

  // Errors name the demonstration.
  auto bad = demos;
  bad[3](2, 5) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rlfd::select_reference_pose<double>(bad, alpha, beta),
                    Catch::Contains("demonstration 3, sample 5, row 2"));
  auto short_w = alpha;
  short_w[4].conservativeResize(3);
  CHECK_THROWS_WITH(rlfd::select_reference_pose<double>(demos, short_w, beta), Catch::Contains("demonstration 4"));
  std::vector<Eigen::MatrixXd> mixed = {Eigen::MatrixXd::Random(2, 5), Eigen::MatrixXd::Random(3, 5)};
  CHECK_THROWS_WITH(rlfd::select_reference_euclidean<double>(mixed), Catch::Contains("demonstration 1 has 3 rows"));
  CHECK_THROWS_WITH(rlfd::select_reference_euclidean<double>(std::vector<Eigen::MatrixXd>{}),
                    Catch::Contains("no demonstrations"));
  std::vector<Eigen::MatrixXd> with_empty = {Eigen::MatrixXd::Random(2, 5), Eigen::MatrixXd(2, 0)};
  CHECK_THROWS_WITH(rlfd::select_reference_euclidean<double>(with_empty), Catch::Contains("demonstration 1 is empty"));
}

TEST_CASE("warp_to_reference averages matched samples and quaternions", "[learn][dtw]") {
  Eigen::MatrixXd ref = Eigen::MatrixXd::Zero(8, 2), demo = Eigen::MatrixXd::Zero(8, 3);
  ref.row(0) << 10.0, 11.0;
  ref(4, 0) = 1.0;
  ref(4, 1) = 1.0;
  demo.row(0) << 0.0, 1.0, 2.0;
  demo.row(1) << 1.0, 3.0, 7.0;
  const double h = std::sqrt(0.5);
  demo.col(0).segment<4>(4) << 1.0, 0.0, 0.0, 0.0;
  demo.col(1).segment<4>(4) << -h, -h, 0.0, 0.0;  // = (h, h, 0, 0) up to sign: must not cancel
  demo.col(2).segment<4>(4) << 0.0, 0.0, -1.0, 0.0;
  const std::vector<rlfd::DtwPair> path = {{0, 0}, {0, 1}, {1, 2}};
  const Eigen::MatrixXd w = rlfd::warp_to_reference<double>(ref, demo, path, rlfd::pose_sample_layout());
  CHECK(w(0, 0) == 10.0);
  CHECK(w(0, 1) == 11.0);
  CHECK(w(1, 0) == Approx(2.0));
  CHECK(w(1, 1) == Approx(7.0));
  Eigen::Vector4d q0(1.0 + h, h, 0.0, 0.0);
  q0.normalize();
  const Eigen::Vector4d got0 = w.col(0).segment<4>(4), got1 = w.col(1).segment<4>(4);
  RLFD_CHECK_APPROX(got0, q0, 1e-15, 0);
  // Single sample, sign chosen to face the reference's quaternion (w = 1 here; dot = 0 keeps it).
  CHECK(got1.norm() == Approx(1.0));
  CHECK(std::abs(got1(2)) == Approx(1.0));

  const std::vector<rlfd::DtwPair> bad = {{0, 0}, {1, 2}};
  CHECK_THROWS_WITH(rlfd::warp_to_reference<double>(ref, demo, bad, rlfd::pose_sample_layout()),
                    Catch::Contains("path pair 1"));
  const std::vector<rlfd::DtwPair> short_path = {{0, 0}, {1, 1}};
  CHECK_THROWS_WITH(rlfd::warp_to_reference<double>(ref, demo, short_path), Catch::Contains("(N-1, M-1)"));
}

TEST_CASE("align_pose: reference time base, unit quaternions, errors", "[learn][dtw]") {
  std::mt19937_64 rng(8);
  std::vector<Eigen::MatrixXd> demos;
  for (int d = 0; d < 4; ++d) demos.push_back(random_poses(15 + d, rng));
  const Eigen::VectorXd a = Eigen::VectorXd::Constant(16, 0.5);
  const auto al = rlfd::align_pose<double>(demos, 1, a, a);
  REQUIRE(al.aligned.size() == 4u);
  for (const auto& x : al.aligned) {
    CHECK(x.cols() == 16);
    CHECK(x.row(0) == demos[1].row(0));
    for (Index s = 0; s < 16; ++s) CHECK(x.col(s).segment<4>(4).norm() == Approx(1.0).epsilon(1e-14));
  }
  CHECK_THROWS_WITH(rlfd::align_pose<double>(demos, 7, a, a), Catch::Contains("reference index 7"));
  CHECK_THROWS_WITH(rlfd::align_pose<double>(demos, 0, a, a), Catch::Contains("one per reference sample (15)"));
}
