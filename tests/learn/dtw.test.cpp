// Tests of the DTW core and its local costs (learn/dtw.hpp) against independent oracles:
// a plain full-matrix recursion written here, pbdlib's DTW results, and invariances.
#include "rlfd/learn/dtw.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/io/csv.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"
#include "support/peer_data.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using Index = Eigen::Index;
template <typename S>
using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// ---------------------------------------------------------------------------------------------
// The oracle: the textbook (N+1)×(M+1) recursion with an infinite border, row by row, and a
// backtrack that re-evaluates the minimum from the stored matrix (as pbdlib does). Same documented
// tie order as the library: diagonal, then (i-1, j), then (i, j-1), strict comparisons.
template <typename S>
struct NaiveResult {
  S cost;
  std::vector<rlfd::DtwPair> path;
};

template <typename S>
NaiveResult<S> naive_dtw(Index n, Index m, const std::function<S(Index, Index)>& local, Index band) {
  const S inf = std::numeric_limits<S>::infinity();
  Index w = band < 0 ? std::max(n, m) : std::max(band, std::abs(n - m));
  MatrixX<S> d = MatrixX<S>::Constant(n + 1, m + 1, inf);
  d(0, 0) = S(0);
  for (Index i = 1; i <= n; ++i) {
    for (Index j = 1; j <= m; ++j) {
      if (std::abs(i - j) > w) continue;
      S best = d(i - 1, j - 1);
      if (d(i - 1, j) < best) best = d(i - 1, j);
      if (d(i, j - 1) < best) best = d(i, j - 1);
      d(i, j) = local(i - 1, j - 1) + best;
    }
  }
  NaiveResult<S> r;
  r.cost = d(n, m);
  Index i = n, j = m;
  r.path.push_back({i - 1, j - 1});
  while (i > 1 || j > 1) {
    const S diag = d(i - 1, j - 1), up = d(i - 1, j), left = d(i, j - 1);
    int choice = 0;
    S best = diag;
    if (up < best) {
      best = up;
      choice = 1;
    }
    if (left < best) {
      best = left;
      choice = 2;
    }
    if (choice == 0) {
      --i;
      --j;
    } else if (choice == 1) {
      --i;
    } else {
      --j;
    }
    r.path.push_back({i - 1, j - 1});
  }
  std::reverse(r.path.begin(), r.path.end());
  return r;
}

template <typename S>
S euclid(const MatrixX<S>& a, const MatrixX<S>& b, const VectorX<S>& w, Index i, Index j) {
  S acc = S(0);
  for (Index r = 0; r < a.rows(); ++r) {
    if (w(r) == S(0)) continue;
    const S diff = a(r, i) - b(r, j);
    acc += w(r) * (diff * diff);
  }
  return std::sqrt(acc);
}

template <typename S>
MatrixX<S> random_poses(Index n, std::mt19937_64& rng, bool flip_signs) {
  std::normal_distribution<double> g(0.0, 1.0);
  MatrixX<S> x(8, n);
  for (Index s = 0; s < n; ++s) {
    x(0, s) = static_cast<S>(s);
    for (int r = 1; r < 4; ++r) x(r, s) = static_cast<S>(g(rng));
    Eigen::Vector4d q(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    if (flip_signs && (rng() & 1u)) q = -q;
    x.col(s).template segment<4>(4) = q.cast<S>();
  }
  return x;
}

std::string peer_dir() { return RLFD_PEER_DATA_DIR; }

bool file_exists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace

TEMPLATE_TEST_CASE("DTW with the Euclidean cost equals the naive recursion on random pairs", "[learn][dtw]", float,
                   double) {
  using S = TestType;
  std::mt19937_64 rng(20261213);
  std::uniform_int_distribution<int> len(1, 60), dim(1, 6), band(-1, 12);
  std::uniform_real_distribution<double> u(-2.0, 2.0), wu(0.0, 3.0);
  rlfd::DtwWorkspace<S> ws;
  std::vector<rlfd::DtwPair> path;
  int banded = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Index n = len(rng), m = (trial % 5 == 0) ? n : len(rng), d = dim(rng);
    MatrixX<S> a(d, n), b(d, m);
    for (Index k = 0; k < a.size(); ++k) a(k) = static_cast<S>(u(rng));
    for (Index k = 0; k < b.size(); ++k) b(k) = static_cast<S>(u(rng));
    VectorX<S> w(d);
    for (Index k = 0; k < d; ++k) w(k) = (rng() % 5 == 0) ? S(0) : static_cast<S>(wu(rng));
    rlfd::DtwOptions opt;
    opt.band = band(rng);
    if (opt.band >= 0) ++banded;
    const rlfd::EuclideanDtwCost<S> cost(a, b, w);
    const auto oracle = naive_dtw<S>(
        n, m, [&](Index i, Index j) { return euclid<S>(a, b, w, i, j); }, opt.band);
    INFO("trial " << trial << ": N=" << n << " M=" << m << " D=" << d << " band=" << opt.band);
    const S c_only = rlfd::dtw_cost<S>(cost, opt, ws);
    const S c_path = rlfd::dtw_path<S>(cost, opt, ws, path);
    // Same local costs and the same additions in the same order: equal to rounding (1e-12 relative
    // is the requirement for double; float is checked at its own precision).
    const double rel = std::is_same<S, double>::value ? 1e-12 : 1e-6;
    CHECK(std::abs(static_cast<double>(c_only - oracle.cost)) <= rel * static_cast<double>(oracle.cost) + 1e-30);
    CHECK(c_path == c_only);
    CHECK(path == oracle.path);
  }
  CHECK(banded > 100);
}

TEMPLATE_TEST_CASE("DTW with the pose cost (Eq. 1) equals the naive recursion with quat_angle", "[learn][dtw]", float,
                   double) {
  using S = TestType;
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> len(1, 45), band(-1, 10);
  std::uniform_real_distribution<double> wu(0.0, 1.0);
  rlfd::DtwWorkspace<S> ws;
  std::vector<rlfd::DtwPair> path;
  int identical_paths = 0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    const Index n = len(rng), m = len(rng);
    const MatrixX<S> a = random_poses<S>(n, rng, true);
    MatrixX<S> b = random_poses<S>(m, rng, true);
    if (trial % 3 == 0) {
      // Near-identical orientations: small angles are where a naive acos loses accuracy.
      for (Index s = 0; s < m; ++s) {
        Eigen::Matrix<S, 4, 1> q = a.col(std::min(s, n - 1)).template segment<4>(4);
        q(1) += static_cast<S>(1e-5 * wu(rng));
        b.col(s).template segment<4>(4) = q.normalized();
      }
    }
    VectorX<S> alpha(n), beta(n);
    for (Index s = 0; s < n; ++s) {
      alpha(s) = static_cast<S>(wu(rng));
      beta(s) = static_cast<S>(wu(rng));
    }
    rlfd::DtwOptions opt;
    opt.band = band(rng);
    const rlfd::PoseDtwCost<S> cost(a, b, alpha, beta);
    // Oracle local cost in double with the core's atan2-based angle.
    const MatrixX<double> ad = a.template cast<double>(), bd = b.template cast<double>();
    const auto local = [&](Index i, Index j) {
      const double dp = (ad.col(i).segment<3>(1) - bd.col(j).segment<3>(1)).norm();
      const double th = rlfd::quat_angle(ad.col(i).segment<4>(4), bd.col(j).segment<4>(4));
      return static_cast<double>(alpha(i)) * dp + static_cast<double>(beta(i)) * th;
    };
    const auto oracle = naive_dtw<double>(n, m, local, opt.band);
    INFO("trial " << trial << ": N=" << n << " M=" << m << " band=" << opt.band);
    const S c_path = rlfd::dtw_path<S>(cost, opt, ws, path);
    const S c_only = rlfd::dtw_cost<S>(cost, opt, ws);
    CHECK(c_path == c_only);
    const double rel = std::is_same<S, double>::value ? 1e-12 : 2e-5;
    CHECK(std::abs(static_cast<double>(c_only) - oracle.cost) <= rel * oracle.cost + 1e-30);
    // The local cost itself against the oracle, at a few cells.
    for (int probe = 0; probe < 4; ++probe) {
      const Index i = static_cast<Index>(rng() % static_cast<unsigned>(n));
      const Index j = static_cast<Index>(rng() % static_cast<unsigned>(m));
      const double expected = local(i, j);
      CHECK(std::abs(static_cast<double>(cost(i, j)) - expected) <=
            rel * expected + (std::is_same<S, double>::value ? 1e-15 : 1e-6));
    }
    if (std::is_same<S, double>::value) {
      CHECK(path == oracle.path);
    } else {
      // In float a near-tie may resolve differently; the path must still be optimal: its summed
      // local cost equals the optimum to float precision.
      double along = 0.0;
      for (const auto& p : path) along += local(p.i, p.j);
      CHECK(std::abs(along - oracle.cost) <= rel * oracle.cost + 1e-6);
    }
    if (path == oracle.path) ++identical_paths;
  }
  CHECK(identical_paths > trials * 9 / 10);
}

TEST_CASE("a plain callable works as the local cost", "[learn][dtw]") {
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(30, 0.0, 3.0);
  const Eigen::VectorXd y = Eigen::VectorXd::LinSpaced(20, 0.0, 3.0).array().square() / 3.0;
  const auto local = [&](Index i, Index j) { return std::abs(x(i) - y(j)); };
  rlfd::DtwWorkspace<double> ws;
  std::vector<rlfd::DtwPair> path;
  const double c = rlfd::dtw_path(local, 30, 20, rlfd::DtwOptions{}, ws, path);
  const auto oracle = naive_dtw<double>(30, 20, local, -1);
  CHECK(c == Approx(oracle.cost).epsilon(1e-14));
  CHECK(path == oracle.path);
  CHECK(path.front() == rlfd::DtwPair{0, 0});
  CHECK(path.back() == rlfd::DtwPair{29, 19});
}

TEST_CASE("the band: w = 0 on equal lengths is the diagonal; widening; reachability", "[learn][dtw]") {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g;
  Eigen::MatrixXd a(2, 25), b(2, 25), c(2, 32);
  for (Index k = 0; k < a.size(); ++k) a(k) = g(rng);
  for (Index k = 0; k < b.size(); ++k) b(k) = g(rng);
  for (Index k = 0; k < c.size(); ++k) c(k) = g(rng);
  rlfd::DtwOptions diagonal;
  diagonal.band = 0;
  const auto r = rlfd::dtw_euclidean<double>(a, b, diagonal);
  double sum = 0.0;
  for (Index s = 0; s < 25; ++s) sum += (a.col(s) - b.col(s)).norm();
  CHECK(r.cost == Approx(sum).epsilon(1e-14));
  REQUIRE(r.path.size() == 25u);
  for (Index s = 0; s < 25; ++s) CHECK(r.path[static_cast<std::size_t>(s)] == rlfd::DtwPair{s, s});

  // A band narrower than |N - M| = 7 is widened to 7 (pbdlib's rule) ...
  rlfd::DtwOptions narrow;
  narrow.band = 2;
  rlfd::DtwOptions seven;
  seven.band = 7;
  CHECK(rlfd::dtw_euclidean<double>(a, c, narrow).cost == rlfd::dtw_euclidean<double>(a, c, seven).cost);
  // ... or refused.
  narrow.widen_band = false;
  CHECK_THROWS_AS(rlfd::dtw_euclidean<double>(a, c, narrow), std::invalid_argument);
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, c, narrow),
                    Catch::Contains("band half-width 2") && Catch::Contains("|N - M|") && Catch::Contains("(24, 31)"));
  // The band never makes the cost smaller than unconstrained DTW.
  CHECK(rlfd::dtw_euclidean<double>(a, c, seven).cost >= rlfd::dtw_euclidean<double>(a, c).cost);
  // Every path pair lies in the band.
  for (const auto& p : rlfd::dtw_euclidean<double>(a, c, seven).path) CHECK(std::abs(p.i - p.j) <= 7);
}

TEST_CASE("single samples and one-sided single samples", "[learn][dtw]") {
  Eigen::MatrixXd one(1, 1), many(1, 5);
  one << 2.0;
  many << 1.0, 2.0, 3.0, 5.0, 2.0;
  const auto r = rlfd::dtw_euclidean<double>(one, many);
  CHECK(r.cost == Approx(1 + 0 + 1 + 3 + 0));
  REQUIRE(r.path.size() == 5u);
  for (Index j = 0; j < 5; ++j) CHECK(r.path[static_cast<std::size_t>(j)] == rlfd::DtwPair{0, j});
  const auto t = rlfd::dtw_euclidean<double>(many, one);
  CHECK(t.cost == r.cost);
  const auto s = rlfd::dtw_euclidean<double>(one, one);
  CHECK(s.cost == 0.0);
  CHECK(s.path.size() == 1u);
}

TEST_CASE("bad input gives clear errors", "[learn][dtw]") {
  Eigen::MatrixXd a = Eigen::MatrixXd::Random(3, 10), b = Eigen::MatrixXd::Random(3, 12);
  const Eigen::MatrixXd empty(3, 0);
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(empty, b), Catch::Contains("reference is empty"));
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, empty), Catch::Contains("query is empty"));
  const Eigen::MatrixXd two_rows = Eigen::MatrixXd::Random(2, 12);
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, two_rows),
                    Catch::Contains("dimension mismatch") && Catch::Contains("3 rows") && Catch::Contains("2"));
  Eigen::MatrixXd nan_b = b;
  nan_b(1, 7) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, nan_b),
                    Catch::Contains("sample 7, row 1") && Catch::Contains("nan"));
  Eigen::VectorXd bad_w(3);
  bad_w << 1.0, -1.0, 1.0;
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, b, rlfd::DtwOptions{}, bad_w), Catch::Contains("weight 1"));
  CHECK_THROWS_WITH(rlfd::dtw_euclidean<double>(a, b, rlfd::DtwOptions{}, Eigen::VectorXd::Ones(2)),
                    Catch::Contains("2 weights for dimension 3"));

  // A callable that yields NaN: named pair.
  rlfd::DtwWorkspace<double> ws;
  const auto nan_at = [](Index i, Index j) {
    return (i == 3 && j == 4) ? std::numeric_limits<double>::quiet_NaN() : 1.0;
  };
  CHECK_THROWS_WITH(rlfd::dtw_cost(nan_at, 6, 6, rlfd::DtwOptions{}, ws), Catch::Contains("pair (3, 4)"));
  const auto negative = [](Index, Index) { return -1.0; };
  CHECK_THROWS_AS(rlfd::dtw_cost(negative, 6, 6, rlfd::DtwOptions{}, ws), std::invalid_argument);
  CHECK_THROWS_WITH(rlfd::dtw_cost(negative, 0, 6, rlfd::DtwOptions{}, ws), Catch::Contains("empty"));

  // Pose input: wrong row count, zero quaternion, NaN, wrong weight sizes.
  std::mt19937_64 rng(1);
  Eigen::MatrixXd p = random_poses<double>(10, rng, false), q = random_poses<double>(9, rng, false);
  const Eigen::VectorXd w10 = Eigen::VectorXd::Constant(10, 0.5);
  CHECK_THROWS_WITH(rlfd::dtw_pose<double>(p.topRows(7), q, w10, w10), Catch::Contains("7 rows"));
  Eigen::MatrixXd zero_q = q;
  zero_q.block<4, 1>(4, 2).setZero();
  CHECK_THROWS_WITH(rlfd::dtw_pose<double>(p, zero_q, w10, w10), Catch::Contains("sample 2: the quaternion is zero"));
  Eigen::MatrixXd nan_p = p;
  nan_p(5, 4) = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH(rlfd::dtw_pose<double>(nan_p, q, w10, w10), Catch::Contains("reference, sample 4, row 5"));
  CHECK_THROWS_WITH(rlfd::dtw_pose<double>(p, q, Eigen::VectorXd::Constant(9, 0.5), w10),
                    Catch::Contains("one per reference sample (10)"));
}

TEST_CASE("quaternion sign flips change nothing", "[learn][dtw]") {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::MatrixXd a = random_poses<double>(30, rng, false), b = random_poses<double>(37, rng, false);
    Eigen::MatrixXd af = a, bf = b;
    for (Index s = 0; s < 30; ++s)
      if (rng() & 1u) af.block<4, 1>(4, s) *= -1.0;
    for (Index s = 0; s < 37; ++s)
      if (rng() & 1u) bf.block<4, 1>(4, s) *= -1.0;
    const Eigen::VectorXd alpha = Eigen::VectorXd::Random(30).cwiseAbs(), beta = Eigen::VectorXd::Random(30).cwiseAbs();
    rlfd::DtwOptions opt;
    opt.band = trial % 2 ? -1 : 10;
    const auto r = rlfd::dtw_pose<double>(a, b, alpha, beta, opt);
    const auto f = rlfd::dtw_pose<double>(af, bf, alpha, beta, opt);
    CHECK(f.cost == r.cost);
    CHECK(f.path == r.path);
    // The warped result is sign-consistent with the reference and therefore identical.
    const Eigen::MatrixXd wa = rlfd::warp_to_reference<double>(a, b, r.path, rlfd::pose_sample_layout());
    const Eigen::MatrixXd wf = rlfd::warp_to_reference<double>(af, bf, f.path, rlfd::pose_sample_layout());
    for (Index s = 0; s < 30; ++s) {
      const double sign = a.block<4, 1>(4, s).dot(af.block<4, 1>(4, s)) < 0 ? -1.0 : 1.0;
      const Eigen::Vector4d got = wf.block<4, 1>(4, s);
      const Eigen::Vector4d want = sign * wa.block<4, 1>(4, s);
      RLFD_CHECK_APPROX(got, want, 1e-14, 0);
    }
    RLFD_CHECK_APPROX(wf.topRows(4), wa.topRows(4), 0, 0);
  }
}

TEST_CASE("pose cost: identity, symmetry with constant weights, the angle at pi", "[learn][dtw]") {
  std::mt19937_64 rng(5);
  const Eigen::MatrixXd a = random_poses<double>(40, rng, true), b = random_poses<double>(33, rng, true);
  const Eigen::VectorXd w40 = Eigen::VectorXd::Constant(40, 0.3), v40 = Eigen::VectorXd::Constant(40, 0.7);
  const Eigen::VectorXd w33 = Eigen::VectorXd::Constant(33, 0.3), v33 = Eigen::VectorXd::Constant(33, 0.7);
  CHECK(rlfd::dtw_pose<double>(a, a, w40, v40).cost == 0.0);
  CHECK(rlfd::dtw_pose<double>(a, b, w40, v40).cost ==
        Approx(rlfd::dtw_pose<double>(b, a, w33, v33).cost).epsilon(1e-13));
  // Rotation by pi about x: theta = pi exactly at the top of the asin range.
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(8, 1), q = Eigen::MatrixXd::Zero(8, 1);
  p(4, 0) = 1.0;
  q(5, 0) = 1.0;
  const rlfd::PoseDtwCost<double> c(p, q, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1));
  CHECK(c(0, 0) == Approx(std::acos(-1.0)).epsilon(1e-15));
  // Non-unit quaternions are normalised.
  q(5, 0) = 3.0;
  p(4, 0) = 0.5;
  p(5, 0) = 0.5;
  const rlfd::PoseDtwCost<double> c2(p, q, Eigen::VectorXd::Zero(1), Eigen::VectorXd::Ones(1));
  CHECK(c2(0, 0) == Approx(std::acos(-1.0) / 2).epsilon(1e-15));
}

TEST_CASE("workspace forms do not allocate on repeated calls", "[learn][dtw]") {
  std::mt19937_64 rng(9);
  const Eigen::MatrixXd a = random_poses<double>(120, rng, true), b = random_poses<double>(100, rng, true);
  const Eigen::MatrixXd a2 = random_poses<double>(120, rng, true), b2 = random_poses<double>(100, rng, true);
  const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(120, 0.4), beta = Eigen::VectorXd::Constant(120, 0.6);
  rlfd::PoseDtwCost<double> cost(a, b, alpha, beta);
  rlfd::EuclideanDtwCost<double> euclid_cost(a, b);
  rlfd::DtwWorkspace<double> ws(120, 100, true);
  std::vector<rlfd::DtwPair> path;
  path.reserve(220);
  rlfd::DtwOptions opt;
  opt.band = 30;
  const double first = rlfd::dtw_path<double>(cost, opt, ws, path);
  double again = 0.0, cost_only = 0.0, other = 0.0;
  RLFD_REQUIRE_NO_ALLOC {
    again = rlfd::dtw_path<double>(cost, opt, ws, path);
    cost_only = rlfd::dtw_cost<double>(cost, rlfd::DtwOptions{}, ws);
    cost.assign(a2, b2, alpha, beta);
    other = rlfd::dtw_path<double>(cost, rlfd::DtwOptions{}, ws, path);
    euclid_cost.assign(a2, b2);
    (void)rlfd::dtw_cost<double>(euclid_cost, opt, ws);
  }
  CHECK(again == first);
  CHECK(cost_only <= first);
  CHECK(other > 0.0);
}

// ---------------------------------------------------------------------------------------------
// pbdlib's DTW (demo_DTW01 data): Euclidean local cost, band |i - j| <= max(w, |N - M|), weighted
// variant on sqrt(w)-scaled inputs, path without the final pair.
namespace {

struct PbdlibCase {
  const char* name;
  Index band;
  double w1, w2;
};

Eigen::MatrixXd demo_of(const rlfd::CsvTable& t, int demo) {
  std::vector<Index> rows;
  for (Index r = 0; r < t.values.rows(); ++r)
    if (static_cast<int>(t.values(r, 0)) == demo) rows.push_back(r);
  Eigen::MatrixXd out(2, static_cast<Index>(rows.size()));
  for (std::size_t k = 0; k < rows.size(); ++k) {
    out(0, static_cast<Index>(k)) = t.values(rows[k], t.column("x1"));
    out(1, static_cast<Index>(k)) = t.values(rows[k], t.column("x2"));
  }
  return out;
}

double info_value(const std::string& file, const std::string& key) {
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ",", 0) == 0) return std::stod(line.substr(key.size() + 1));
  }
  FAIL("no key " << key << " in " << file);
  return 0.0;
}

}  // namespace

TEST_CASE("pbdlib DTW oracle: window 50, no window, weighted, unequal lengths", "[learn][dtw][peer]") {
  const std::string dir = peer_dir().empty() ? std::string() : peer_dir() + "/pbdlib-oracle/dtw01/";
  if (dir.empty() || !file_exists(dir + "demo_DTW01_input.csv")) {
    rlfd::test::peer_data_missing("pbdlib-oracle/dtw01/demo_DTW01_input.csv");
    return;
  }
  const rlfd::CsvTable input = rlfd::read_csv(dir + "demo_DTW01_input.csv");
  const Eigen::MatrixXd s1 = demo_of(input, 1), s2 = demo_of(input, 2);
  REQUIRE(s1.cols() == 200);

  const PbdlibCase cases[] = {{"w50", 50, 1, 1}, {"winf", -1, 1, 1}, {"w50_weighted_4_0.25", 50, 4, 0.25}};
  for (const auto& c : cases) {
    INFO("case " << c.name);
    rlfd::DtwOptions opt;
    opt.band = c.band;
    Eigen::VectorXd w(2);
    w << c.w1, c.w2;
    const auto r = rlfd::dtw_euclidean<double>(s1, s2, opt, w);
    const std::string prefix = dir + "pair_" + c.name;
    const double d_end = info_value(prefix + "_info.csv", "D_end");
    CHECK(std::abs(r.cost - d_end) <= 1e-12 * d_end);
    const rlfd::CsvTable p = rlfd::read_csv(prefix + "_path.csv");
    CHECK(static_cast<double>(p.values.rows()) == info_value(prefix + "_info.csv", "path_len"));
    // pbdlib omits the final (N, M) pair; indices there are 1-based.
    REQUIRE(r.path.size() == static_cast<std::size_t>(p.values.rows()) + 1);
    bool same = true;
    for (Index k = 0; k < p.values.rows(); ++k) {
      same = same && r.path[static_cast<std::size_t>(k)] ==
                         rlfd::DtwPair{static_cast<Index>(p.values(k, 1)) - 1, static_cast<Index>(p.values(k, 2)) - 1};
    }
    CHECK(same);
    CHECK(r.path.back() == rlfd::DtwPair{199, 199});
  }

  // Unequal lengths: s1 (200) against s3 resampled to 150, window 30 (widened to 50 by both).
  const rlfd::CsvTable y_in = rlfd::read_csv(dir + "pair_unequal_y_input.csv");
  Eigen::MatrixXd y(2, y_in.values.rows());
  y.row(0) = y_in.values.col(y_in.column("y1")).transpose();
  y.row(1) = y_in.values.col(y_in.column("y2")).transpose();
  REQUIRE(y.cols() == 150);
  rlfd::DtwOptions opt;
  opt.band = 30;
  const auto r = rlfd::dtw_euclidean<double>(s1, y, opt);
  const rlfd::CsvTable p = rlfd::read_csv(dir + "pair_unequal_path.csv");
  REQUIRE(r.path.size() == static_cast<std::size_t>(p.values.rows()) + 1);
  double along = 0.0;  // pbdlib's cost: the local costs along its path, plus the final pair
  bool same = true;
  for (Index k = 0; k < p.values.rows(); ++k) {
    const Index i = static_cast<Index>(p.values(k, 1)) - 1, j = static_cast<Index>(p.values(k, 2)) - 1;
    same = same && r.path[static_cast<std::size_t>(k)] == rlfd::DtwPair{i, j};
    along += (s1.col(i) - y.col(j)).norm();
  }
  along += (s1.col(199) - y.col(149)).norm();
  CHECK(same);
  CHECK(std::abs(r.cost - along) <= 1e-12 * along);
  CHECK(r.path.back() == rlfd::DtwPair{199, 149});
}
