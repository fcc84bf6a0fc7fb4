// Tests of the fast pose-cost kernel of learn/dtw.hpp (learn/detail/dtw_math.hpp): strips longer than
// the kernel's chunk, every cell against an independent atan2-based angle, the arcsine polynomial
// against std::asin on a dense grid, and long DTWs against a naive full-matrix recursion.
#include "rlfd/learn/dtw.hpp"

#include "rlfd/core/quaternion.hpp"
#include "support/approx.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using Index = Eigen::Index;
template <typename S>
using MatrixX = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using VectorX = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// Random-walk poses: neighbouring samples are close, so small angles (θ → 0) are common, and
// every second sample has its quaternion sign flipped (the sign choice must not matter).
template <typename S>
MatrixX<S> walk_poses(Index n, std::mt19937_64& rng, double step) {
  std::normal_distribution<double> g(0.0, 1.0);
  MatrixX<S> x(8, n);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector4d q(1, 0, 0, 0);
  for (Index s = 0; s < n; ++s) {
    p += 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    q += step * Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    x(0, s) = static_cast<S>(s);
    x.col(s).template segment<3>(1) = p.cast<S>();
    x.col(s).template segment<4>(4) = ((s % 2 == 1) ? Eigen::Vector4d(-q) : q).cast<S>();
  }
  return x;
}

// The naive oracle: full (N+1)×(M+1) matrix, row by row, strict comparisons in the documented
// order (diagonal, (i-1, j), (i, j-1)); backtrack by re-evaluating the minimum.
struct Naive {
  double cost;
  std::vector<rlfd::DtwPair> path;
};

template <typename Local>
Naive naive_dtw(Index n, Index m, const Local& local) {
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(n + 1, m + 1, inf);
  d(0, 0) = 0.0;
  for (Index i = 1; i <= n; ++i) {
    for (Index j = 1; j <= m; ++j) {
      double best = d(i - 1, j - 1);
      if (d(i - 1, j) < best) best = d(i - 1, j);
      if (d(i, j - 1) < best) best = d(i, j - 1);
      d(i, j) = local(i - 1, j - 1) + best;
    }
  }
  Naive r{d(n, m), {}};
  Index i = n, j = m;
  r.path.push_back({i - 1, j - 1});
  while (i > 1 || j > 1) {
    const double diag = d(i - 1, j - 1), up = d(i - 1, j), left = d(i, j - 1);
    int choice = 0;
    double best = diag;
    if (up < best) {
      best = up;
      choice = 1;
    }
    if (left < best) {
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

}  // namespace

TEST_CASE("the arcsine polynomial matches std::asin densely on [0, sin(pi/4)]", "[learn][dtw][kernel]") {
  // Relative error of asin(x) for x = sin(θ/4), θ in [0, π], against long double asin: x·p(x²) by the
  // Horner form of dtw_asin_small (the kernel for scalars other than float and double; the double and
  // float kernels' polynomials are checked by the tests further down).
  double worst_horner = 0.0;
  const int samples = 200000;
  for (int k = 1; k <= samples; ++k) {
    const double x = 0.70711 * static_cast<double>(k) / samples;
    const long double ref = std::asin(static_cast<long double>(x));
    const double horner = rlfd::detail::dtw_asin_small<double>(x, x * x);
    worst_horner = std::max(worst_horner, static_cast<double>(std::fabs((horner - ref) / ref)));
  }
  INFO("Horner " << worst_horner);
  CHECK(worst_horner < 1e-15);
}

TEMPLATE_TEST_CASE("pose cost strips longer than the kernel chunk equal the cell-wise oracle", "[learn][dtw][kernel]",
                   float, double) {
  using S = TestType;
  std::mt19937_64 rng(91);
  const Index n = 2 * rlfd::detail::kDtwPoseChunk + 37, m = rlfd::detail::kDtwPoseChunk + 11;
  const MatrixX<S> a = walk_poses<S>(n, rng, 0.002), b = walk_poses<S>(m, rng, 0.002);
  std::uniform_real_distribution<double> wu(0.0, 2.0);
  VectorX<S> alpha(n), beta(n);
  for (Index s = 0; s < n; ++s) {
    alpha(s) = static_cast<S>(wu(rng));
    beta(s) = static_cast<S>(wu(rng));
  }
  const rlfd::PoseDtwCost<S> cost(a, b, alpha, beta);
  const MatrixX<double> ad = a.template cast<double>(), bd = b.template cast<double>();
  const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
  std::vector<S> strip(static_cast<std::size_t>(std::min(n, m)));
  double worst = 0.0;
  for (Index k = 0; k < n + m - 1; ++k) {
    const Index lo = std::max<Index>(0, k - m + 1), hi = std::min(n - 1, k);
    cost.fill_antidiagonal(lo, k, hi - lo + 1, strip.data());
    for (Index i = lo; i <= hi; ++i) {
      const Index j = k - i;
      // Oracle: Euclidean norm and the core's atan2-based angle, in double.
      const double dp = (ad.col(i).segment<3>(1) - bd.col(j).segment<3>(1)).norm();
      const double th = rlfd::quat_angle(ad.col(i).segment<4>(4), bd.col(j).segment<4>(4));
      const double expected = static_cast<double>(alpha(i)) * dp + static_cast<double>(beta(i)) * th;
      const double got = static_cast<double>(strip[static_cast<std::size_t>(i - lo)]);
      worst = std::max(worst, std::abs(got - expected) / (expected + 1e-300));
      // The strip and the single-cell form agree exactly (same kernel).
      REQUIRE(strip[static_cast<std::size_t>(i - lo)] == cost(i, j));
    }
  }
  INFO("worst relative error " << worst);
  // Inputs are rounded to S; the angle of nearly equal float quaternions is limited by that rounding.
  CHECK(worst < (std::is_same<S, double>::value ? 1e-12 : 1e-3));
  CHECK(worst < 1e4 * eps);
}

TEST_CASE("pose cost at tiny angles keeps full relative accuracy", "[learn][dtw][kernel]") {
  // q_b = q_a rotated by θ about a random axis, θ down to 1e-9: 2 − 2|q_a·q_b| would cancel here.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  const Index n = 300;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(8, n), b = Eigen::MatrixXd::Zero(8, n);
  std::vector<double> theta(static_cast<std::size_t>(n));
  for (Index s = 0; s < n; ++s) {
    const Eigen::Quaterniond qa = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    const double th = std::pow(10.0, -9.0 + 9.0 * static_cast<double>(s) / static_cast<double>(n));
    const Eigen::Quaterniond r(Eigen::AngleAxisd(th, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()));
    const Eigen::Quaterniond qb = qa * r;
    a.col(s).segment<4>(4) << qa.w(), qa.x(), qa.y(), qa.z();
    b.col(s).segment<4>(4) << -qb.w(), -qb.x(), -qb.y(), -qb.z();  // opposite sign: same rotation
    theta[static_cast<std::size_t>(s)] = th;
  }
  const rlfd::PoseDtwCost<double> cost(a, b, Eigen::VectorXd::Zero(n), Eigen::VectorXd::Ones(n));
  for (Index s = 0; s < n; ++s) {
    // Oracle: the rotation angle of the exactly known relative rotation (inputs rounded: a few 1e-16 absolute).
    const double th = theta[static_cast<std::size_t>(s)];
    CHECK(std::abs(cost(s, s) - th) <= 1e-7 * th + 2e-15);
  }
}

TEMPLATE_TEST_CASE("long pose DTW (strips across chunks) equals the naive recursion", "[learn][dtw][kernel]", float,
                   double) {
  using S = TestType;
  std::mt19937_64 rng(2026);
  rlfd::DtwWorkspace<S> ws;
  std::vector<rlfd::DtwPair> path;
  const Index sizes[][2] = {{600, 540}, {300, 700}};
  for (const auto& nm : sizes) {
    const Index n = nm[0], m = nm[1];
    const MatrixX<S> a = walk_poses<S>(n, rng, 0.02), b = walk_poses<S>(m, rng, 0.02);
    std::uniform_real_distribution<double> wu(0.2, 1.0);
    VectorX<S> alpha(n), beta(n);
    for (Index s = 0; s < n; ++s) {
      alpha(s) = static_cast<S>(wu(rng));
      beta(s) = static_cast<S>(wu(rng));
    }
    const rlfd::PoseDtwCost<S> cost(a, b, alpha, beta);
    const MatrixX<double> ad = a.template cast<double>(), bd = b.template cast<double>();
    const auto local = [&](Index i, Index j) {
      const double dp = (ad.col(i).segment<3>(1) - bd.col(j).segment<3>(1)).norm();
      const double th = rlfd::quat_angle(ad.col(i).segment<4>(4), bd.col(j).segment<4>(4));
      return static_cast<double>(alpha(i)) * dp + static_cast<double>(beta(i)) * th;
    };
    const Naive oracle = naive_dtw(n, m, local);
    INFO("N=" << n << " M=" << m);
    const S c_path = rlfd::dtw_path<S>(cost, rlfd::DtwOptions{}, ws, path);
    const S c_only = rlfd::dtw_cost<S>(cost, rlfd::DtwOptions{}, ws);
    CHECK(c_path == c_only);
    const double rel = std::is_same<S, double>::value ? 1e-12 : 1e-4;
    CHECK(std::abs(static_cast<double>(c_only) - oracle.cost) <= rel * oracle.cost);
    if (std::is_same<S, double>::value) {
      CHECK(path == oracle.path);
    } else {
      double along = 0.0;
      for (const auto& p : path) along += local(p.i, p.j);
      CHECK(std::abs(along - oracle.cost) <= rel * oracle.cost);
    }
  }
}

TEST_CASE("the kernels' angle polynomials match 4 asin(sqrt(q)/2) densely on (0, 2]", "[learn][dtw][kernel]") {
  // θ = 2·√q·P(q) with q the squared chord, against long double asin: the double kernel's degree-17
  // polynomial to 1e-15 relative, the float kernel's degree-6 polynomial (evaluated in float) to a few
  // float epsilons.
  double worst_double = 0.0, worst_float = 0.0;
  const int samples = 200000;
  const double eps_f = static_cast<double>(std::numeric_limits<float>::epsilon());
  for (int k = 1; k <= samples; ++k) {
    const double q = 2.0 * static_cast<double>(k) / samples;
    const long double theta = 4.0L * std::asin(std::sqrt(static_cast<long double>(q)) / 2.0L);
    const double got = 2.0 * std::sqrt(q) * rlfd::detail::dtw_angle_poly17(q);
    worst_double = std::max(worst_double, static_cast<double>(std::fabs((got - theta) / theta)));
    const float qf = static_cast<float>(q);
    const long double theta_f = 4.0L * std::asin(std::sqrt(static_cast<long double>(qf)) / 2.0L);
    const float got_f = 2.0f * std::sqrt(qf) * rlfd::detail::dtw_angle_poly_float(qf);
    worst_float = std::max(worst_float, static_cast<double>(std::fabs((got_f - theta_f) / theta_f)));
  }
  // Tiny chords: P(q) → 1, so θ → 2√q with full relative accuracy.
  for (int e = -40; e <= -2; ++e) {
    const double q = std::pow(10.0, e);
    const long double theta = 4.0L * std::asin(std::sqrt(static_cast<long double>(q)) / 2.0L);
    const double got = 2.0 * std::sqrt(q) * rlfd::detail::dtw_angle_poly17(q);
    worst_double = std::max(worst_double, static_cast<double>(std::fabs((got - theta) / theta)));
  }
  INFO("double " << worst_double << ", float " << worst_float);
  CHECK(worst_double < 1e-15);
  CHECK(worst_float < 4.0 * eps_f);
}

TEMPLATE_TEST_CASE("the chord pass equals the sign-selected chord, small angles and flipped signs included",
                   "[learn][dtw][kernel]", float, double) {
  // Oracle: s = sign(q_a·q_b) and ‖q_a − s q_b‖² in long double from the same (rounded) inputs. The kernel
  // takes min(‖q_a − q_b‖², ‖q_a + q_b‖²) instead: it must agree to a few ulps, also at θ → 0 where
  // 2 − 2|q_a·q_b| would cancel.
  using S = TestType;
  std::mt19937_64 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  const Index n = 3 * rlfd::detail::kDtwPoseChunk + 5;
  std::vector<S> a(static_cast<std::size_t>(7 * n)), b(static_cast<std::size_t>(7 * n)),
      chord(static_cast<std::size_t>(n));
  for (Index t = 0; t < n; ++t) {
    const Eigen::Quaterniond qa = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized();
    const double th = (t % 3 == 0) ? std::pow(10.0, -6.0 * static_cast<double>(t) / static_cast<double>(n))
                                   : 3.0 * static_cast<double>(t) / static_cast<double>(n);
    const Eigen::Quaterniond r(Eigen::AngleAxisd(th, Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized()));
    Eigen::Quaterniond qb = qa * r;
    if (t % 2 == 1) qb.coeffs() = -qb.coeffs();
    const double va[4] = {qa.w(), qa.x(), qa.y(), qa.z()}, vb[4] = {qb.w(), qb.x(), qb.y(), qb.z()};
    for (int c = 0; c < 4; ++c) {
      a[static_cast<std::size_t>((3 + c) * n + t)] = static_cast<S>(va[c]);
      b[static_cast<std::size_t>((3 + c) * n + t)] = static_cast<S>(vb[c]);
    }
  }
  rlfd::detail::dtw_pose_chords(a.data(), n, b.data(), n, chord.data(), n);
  const double eps = static_cast<double>(std::numeric_limits<S>::epsilon());
  double worst = 0.0;
  for (Index t = 0; t < n; ++t) {
    long double dot = 0.0L;
    for (int c = 0; c < 4; ++c) {
      dot += static_cast<long double>(a[static_cast<std::size_t>((3 + c) * n + t)]) *
             static_cast<long double>(b[static_cast<std::size_t>((3 + c) * n + t)]);
    }
    const long double s = dot < 0.0L ? -1.0L : 1.0L;
    long double expected = 0.0L;
    for (int c = 0; c < 4; ++c) {
      const long double e = static_cast<long double>(a[static_cast<std::size_t>((3 + c) * n + t)]) -
                            s * static_cast<long double>(b[static_cast<std::size_t>((3 + c) * n + t)]);
      expected += e * e;
    }
    const double got = static_cast<double>(chord[static_cast<std::size_t>(t)]);
    worst = std::max(worst, static_cast<double>(std::fabs((static_cast<long double>(got) - expected) / expected)));
  }
  INFO("worst relative error " << worst);
  CHECK(worst < 8.0 * eps);
}
