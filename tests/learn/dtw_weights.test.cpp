// Tests of the learned-weights loop (learn/dtw.hpp, learn_dtw_weights): the paper's Fig. 5 effect on
// synthetic pose demonstrations, the loop's bookkeeping, a result whose reference, similarity, weights,
// alignment and paths belong together, invariance to quaternion signs, errors.
#include "rlfd/learn/dtw_weights.hpp"
#include "rlfd/learn/dtw.hpp"

#include "rlfd/core/quaternion.hpp"
#include "support/approx.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace {

using Index = Eigen::Index;

rlfd::Quaternion<double> axis_angle(const Eigen::Vector3d& axis, double angle) {
  return rlfd::quat_exp((axis.normalized() * angle).eval());
}

// Five demonstrations of one task with different timing. Orientation is tightly constrained in the
// first half of the task (all demonstrations agree to ~0.01 rad) and free in the second half (each
// demonstration turns by its own rotation vector, up to ±0.8 rad about each axis: Eq. 2 averages the
// precision over the three orientation dimensions, so freedom about one axis alone would hardly show).
// Positions vary by ~1 cm throughout.
std::vector<Eigen::MatrixXd> synthetic_demos(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double pi = std::acos(-1.0);
  std::vector<Eigen::MatrixXd> demos;
  for (int d = 0; d < 5; ++d) {
    const Index n = 90 + 12 * d;
    const double warp = 0.5 * u(rng);
    const Eigen::Vector3d offset(0.01 * g(rng), 0.01 * g(rng), 0.01 * g(rng));
    const Eigen::Vector3d tilt(0.8 * u(rng), 0.8 * u(rng), 0.8 * u(rng));
    Eigen::MatrixXd x(8, n);
    for (Index k = 0; k < n; ++k) {
      const double v = static_cast<double>(k) / static_cast<double>(n - 1);
      const double s = v - warp * std::sin(2 * pi * v) / (2 * pi);  // task phase, warped per demo
      x(0, k) = 0.02 * static_cast<double>(k);
      x.block<3, 1>(1, k) = 0.5 * Eigen::Vector3d(std::cos(pi * s), std::sin(pi * s), 0.3 * s) + offset +
                            0.002 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      rlfd::Quaternion<double> q = axis_angle(Eigen::Vector3d::UnitZ(), 0.5 * s);
      const Eigen::Vector3d free_rotation = s > 0.5 ? (2.0 * (s - 0.5) * tilt).eval() : Eigen::Vector3d::Zero().eval();
      q = rlfd::quat_multiply(q, rlfd::quat_exp(free_rotation));
      q = rlfd::quat_multiply(q, rlfd::quat_exp((0.01 * Eigen::Vector3d(g(rng), g(rng), g(rng))).eval()));
      x.block<4, 1>(4, k) = q;
    }
    demos.push_back(x);
  }
  return demos;
}

// Eq. (3)'s score of reference r from a naive full-matrix DTW recursion with the pose cost of Eq. (1),
// c(i, j) = alpha_i |p_i - p_j| + beta_i theta(q_i, q_j), theta by quat_angle (the oracle of the kernel).
double naive_similarity(const std::vector<Eigen::MatrixXd>& demos, std::size_t r, const Eigen::VectorXd& alpha,
                        const Eigen::VectorXd& beta) {
  const Eigen::MatrixXd& a = demos[r];
  double sum = 0.0;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    if (d == r) continue;
    const Eigen::MatrixXd& b = demos[d];
    const Index n = a.cols(), m = b.cols();
    Eigen::MatrixXd D(n, m);
    for (Index i = 0; i < n; ++i) {
      for (Index j = 0; j < m; ++j) {
        const double c = alpha(i) * (a.block<3, 1>(1, i) - b.block<3, 1>(1, j)).norm() +
                         beta(i) * rlfd::quat_angle(a.block<4, 1>(4, i), b.block<4, 1>(4, j));
        double best = 0.0;
        if (i > 0 && j > 0) {
          best = std::min({D(i - 1, j - 1), D(i - 1, j), D(i, j - 1)});
        } else if (i > 0) {
          best = D(i - 1, j);
        } else if (j > 0) {
          best = D(i, j - 1);
        }
        D(i, j) = c + best;
      }
    }
    sum += D(n - 1, m - 1);
  }
  return sum;
}

}  // namespace

TEST_CASE("learned weights favour orientation where orientation is constrained (Fig. 5 effect)",
          "[learn][dtw][weights]") {
  const auto demos = synthetic_demos(17);
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.num_components = 4;
  options.batch.num_threads = 2;
  const auto r = rlfd::learn_dtw_weights<double>(demos, options);

  REQUIRE(r.iterations >= 1);
  REQUIRE(r.history.size() == static_cast<std::size_t>(r.iterations));
  const Index n_ref = demos[static_cast<std::size_t>(r.reference)].cols();
  REQUIRE(r.alpha.size() == n_ref);
  REQUIRE(r.beta.size() == n_ref);
  RLFD_CHECK_APPROX((r.alpha + r.beta).eval(), Eigen::VectorXd::Ones(n_ref), 1e-14, 0);
  CHECK(r.alpha.minCoeff() >= 0.0);
  CHECK(r.beta.minCoeff() >= 0.0);
  REQUIRE(r.aligned.size() == demos.size());
  for (const auto& a : r.aligned) CHECK(a.cols() == n_ref);

  // Orientation weight in the constrained phase (reference phase < 0.4) against the free one (> 0.7).
  const Eigen::MatrixXd& ref = demos[static_cast<std::size_t>(r.reference)];
  double beta_constrained = 0.0, beta_free = 0.0;
  int nc = 0, nf = 0;
  for (Index k = 0; k < n_ref; ++k) {
    const double s = (ref(0, k) - ref(0, 0)) / (ref(0, n_ref - 1) - ref(0, 0));
    if (s < 0.4) {
      beta_constrained += r.beta(k);
      ++nc;
    } else if (s > 0.7) {
      beta_free += r.beta(k);
      ++nf;
    }
  }
  beta_constrained /= nc;
  beta_free /= nf;
  INFO("mean beta: constrained phase " << beta_constrained << ", free phase " << beta_free << "; iterations "
                                       << r.iterations << ", reference " << r.reference);
  CHECK(beta_constrained > 0.2);
  CHECK(beta_constrained > 5.0 * beta_free);

  // The first round starts from equal weights: its reference is Eq. (3) with alpha = beta = 1/2.
  std::vector<Eigen::VectorXd> half;
  for (const auto& d : demos) half.push_back(Eigen::VectorXd::Constant(d.cols(), 0.5));
  rlfd::DtwBatchOptions serial;
  serial.num_threads = 1;
  const auto first = rlfd::select_reference_pose<double>(demos, half, half, serial);
  CHECK(r.history[0].reference == first.reference);
  RLFD_CHECK_APPROX(r.history[0].similarity, first.similarity, 0, 1e-12);

  // Stopping rule.
  if (r.status == rlfd::DtwLearnedWeightsStatus::kConverged) {
    REQUIRE(r.history.size() >= 2u);
    CHECK(r.history.back().reference == r.history[r.history.size() - 2].reference);
    CHECK(r.history.back().weight_change < options.weight_tolerance);
  } else {
    CHECK(r.iterations == options.max_iterations);
  }
  CHECK(r.similarity(r.reference) == r.similarity.minCoeff());
  if (r.history.back().reference == r.reference) CHECK(r.alpha == r.history.back().alpha);
  for (const auto& h : r.history) CHECK(h.gmr_fallbacks == 0);
}

TEST_CASE(
    "learned weights: reference, similarity, weights, alignment and paths belong together when the loop "
    "stops on max_iterations",
    "[learn][dtw][weights]") {
  const auto demos = synthetic_demos(17);
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.num_components = 4;
  options.batch.num_threads = 1;
  for (int cap : {1, 2}) {
    options.max_iterations = cap;
    const auto r = rlfd::learn_dtw_weights<double>(demos, options);
    INFO("max_iterations " << cap << ", reference " << r.reference);
    REQUIRE(r.status == rlfd::DtwLearnedWeightsStatus::kMaxIterations);
    REQUIRE(r.iterations == cap);
    const auto rs = static_cast<std::size_t>(r.reference);
    // The weights are the last round's Eq. (2), not the ones that round started from.
    if (r.history.back().reference == r.reference) CHECK(r.alpha == r.history.back().alpha);
    CHECK((r.alpha.array() - 0.5).abs().maxCoeff() > 0.05);

    // The alignment and paths are align_pose with exactly those weights.
    const auto again = rlfd::align_pose<double>(demos, r.reference, r.alpha, r.beta, options.batch);
    REQUIRE(again.paths.size() == r.paths.size());
    for (std::size_t d = 0; d < demos.size(); ++d) {
      CHECK(again.paths[d] == r.paths[d]);
      CHECK(again.aligned[d] == r.aligned[d]);
    }
    // ... which differ from the alignment with the weights the last round started from (equal weights for
    // one round), so that the check above tells the two apart.
    if (cap == 1) {
      const Eigen::VectorXd half = Eigen::VectorXd::Constant(r.alpha.size(), 0.5);
      const auto equal = rlfd::align_pose<double>(demos, r.reference, half, half, options.batch);
      bool differs = false;
      for (std::size_t d = 0; d < demos.size(); ++d) differs = differs || equal.paths[d] != r.paths[d];
      CHECK(differs);
    }

    // The similarity is Eq. (3) with those weights (the reference's own row against a naive DTW), and the
    // reference is its minimiser.
    CHECK(r.similarity(r.reference) == Approx(naive_similarity(demos, rs, r.alpha, r.beta)).epsilon(1e-10));
    CHECK(r.similarity(r.reference) == r.similarity.minCoeff());
  }
}

TEST_CASE("learned weights do not depend on quaternion signs; the cap is honoured", "[learn][dtw][weights]") {
  const auto demos = synthetic_demos(5);
  auto flipped = demos;
  std::mt19937_64 rng(99);
  for (auto& d : flipped)
    for (Index k = 0; k < d.cols(); ++k)
      if (rng() & 1u) d.block<4, 1>(4, k) *= -1.0;
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.num_components = 3;
  options.max_iterations = 2;
  options.batch.num_threads = 1;
  const auto a = rlfd::learn_dtw_weights<double>(demos, options);
  const auto b = rlfd::learn_dtw_weights<double>(flipped, options);
  CHECK(a.iterations <= 2);
  CHECK(a.reference == b.reference);
  CHECK(a.iterations == b.iterations);
  RLFD_CHECK_APPROX(a.alpha, b.alpha, 1e-10, 1e-10);
  RLFD_CHECK_APPROX(a.similarity, b.similarity, 0, 1e-12);
}

TEST_CASE("learned weights: bad input is refused with a clear message", "[learn][dtw][weights]") {
  auto demos = synthetic_demos(3);
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.max_iterations = 0;
  CHECK_THROWS_WITH(rlfd::learn_dtw_weights<double>(demos, options), Catch::Contains("max_iterations"));
  auto backwards = demos;
  backwards[2](0, 10) = backwards[2](0, 9);
  CHECK_THROWS_WITH(rlfd::learn_dtw_weights<double>(backwards),
                    Catch::Contains("demonstration 2, sample 10") && Catch::Contains("time does not increase"));
  auto nan = demos;
  nan[1](6, 3) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(rlfd::learn_dtw_weights<double>(nan), Catch::Contains("demonstration 1, sample 3, row 6"));
  auto seven_rows = demos;
  seven_rows[0] = demos[0].topRows(7);
  CHECK_THROWS_WITH(rlfd::learn_dtw_weights<double>(seven_rows), Catch::Contains("demonstration 0 has 7 rows"));
}
