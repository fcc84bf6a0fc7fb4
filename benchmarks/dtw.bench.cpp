// DTW benchmarks (learn/dtw.hpp): 8-D pose DTW in cells per second, cost only and with the path, the
// reference choice (Eq. 3) for 12 demonstrations × 200 samples, and the full learned-weights loop.
// A plain row-by-row full-matrix loop with std::acos is measured alongside as the baseline.
#include "rlfd/learn/dtw.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace {

using Index = Eigen::Index;

template <typename S>
Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic> random_walk_poses(Index n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic> x(8, n);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector4d q(1, 0, 0, 0);
  for (Index s = 0; s < n; ++s) {
    p += 0.01 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    q += 0.02 * Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng));
    q.normalize();
    x(0, s) = 0.01 * static_cast<double>(s);
    x.block<3, 1>(1, s) = p;
    x.block<4, 1>(4, s) = q;
  }
  return x.cast<S>();
}

template <typename S>
void BM_PoseDtwCostOnly(benchmark::State& state) {
  const Index n = state.range(0);
  const auto a = random_walk_poses<S>(n, 1), b = random_walk_poses<S>(n, 2);
  const Eigen::Matrix<S, Eigen::Dynamic, 1> alpha = Eigen::Matrix<S, Eigen::Dynamic, 1>::Constant(n, S(0.5));
  const rlfd::PoseDtwCost<S> cost(a, b, alpha, alpha);
  rlfd::DtwWorkspace<S> ws(n, n, false);
  for (auto _ : state) benchmark::DoNotOptimize(rlfd::dtw_cost<S>(cost, rlfd::DtwOptions{}, ws));
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

template <typename S>
void BM_PoseDtwPath(benchmark::State& state) {
  const Index n = state.range(0);
  const auto a = random_walk_poses<S>(n, 1), b = random_walk_poses<S>(n, 2);
  const Eigen::Matrix<S, Eigen::Dynamic, 1> alpha = Eigen::Matrix<S, Eigen::Dynamic, 1>::Constant(n, S(0.5));
  const rlfd::PoseDtwCost<S> cost(a, b, alpha, alpha);
  rlfd::DtwWorkspace<S> ws(n, n, true);
  std::vector<rlfd::DtwPair> path;
  path.reserve(static_cast<std::size_t>(2 * n));
  for (auto _ : state) {
    benchmark::DoNotOptimize(rlfd::dtw_path<S>(cost, rlfd::DtwOptions{}, ws, path));
    benchmark::DoNotOptimize(path.data());
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

// The pose local cost alone (detail::dtw_pose_strip over every anti-diagonal strip of an N × N pair,
// no recursion): the kernel's share of a DTW.
template <typename S>
void BM_PoseCostStripsOnly(benchmark::State& state) {
  const Index n = state.range(0);
  const auto a = random_walk_poses<S>(n, 1), b = random_walk_poses<S>(n, 2);
  const Eigen::Matrix<S, Eigen::Dynamic, 1> alpha = Eigen::Matrix<S, Eigen::Dynamic, 1>::Constant(n, S(0.5));
  const rlfd::PoseDtwCost<S> cost(a, b, alpha, alpha);
  std::vector<S> strip(static_cast<std::size_t>(n));
  for (auto _ : state) {
    for (Index k = 0; k < 2 * n - 1; ++k) {
      const Index lo = std::max<Index>(0, k - n + 1), hi = std::min(n - 1, k);
      cost.fill_antidiagonal(lo, k, hi - lo + 1, strip.data());
      benchmark::DoNotOptimize(strip.data());
    }
    benchmark::ClobberMemory();
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

// Including the structure-of-arrays set-up of the cost (what one DTW of two fresh sequences costs).
void BM_PoseDtwPathWithSetup(benchmark::State& state) {
  const Index n = state.range(0);
  const auto a = random_walk_poses<double>(n, 1), b = random_walk_poses<double>(n, 2);
  const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(n, 0.5);
  rlfd::PoseDtwCost<double> cost;
  rlfd::DtwWorkspace<double> ws(n, n, true);
  std::vector<rlfd::DtwPair> path;
  for (auto _ : state) {
    cost.assign(a, b, alpha, alpha);
    benchmark::DoNotOptimize(rlfd::dtw_path<double>(cost, rlfd::DtwOptions{}, ws, path));
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

// Baseline: the plain loop a user would write first — full (N+1)×(M+1) matrix, row by row, the local
// cost with std::acos, Eigen column access.
void BM_PoseDtwPlainLoop(benchmark::State& state) {
  const Index n = state.range(0);
  const auto a = random_walk_poses<double>(n, 1), b = random_walk_poses<double>(n, 2);
  Eigen::MatrixXd d(n + 1, n + 1);
  for (auto _ : state) {
    d.setConstant(std::numeric_limits<double>::infinity());
    d(0, 0) = 0.0;
    for (Index j = 1; j <= n; ++j) {
      for (Index i = 1; i <= n; ++i) {
        const double dp = (a.col(i - 1).segment<3>(1) - b.col(j - 1).segment<3>(1)).norm();
        const double dot = std::min(1.0, std::abs(a.col(i - 1).segment<4>(4).dot(b.col(j - 1).segment<4>(4))));
        const double c = 0.5 * dp + 0.5 * 2.0 * std::acos(dot);
        d(i, j) = c + std::min(d(i - 1, j - 1), std::min(d(i - 1, j), d(i, j - 1)));
      }
    }
    benchmark::DoNotOptimize(d(n, n));
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

// The sweep alone (anti-diagonal recursion, step codes, backtrack) with a trivial local cost: the
// upper bound of the cell rate, and what remains when the local cost is cheap.
struct UnitCost {
  Index n;
  Index rows() const { return n; }
  Index cols() const { return n; }
  void fill_antidiagonal(Index i_begin, Index k, Index count, double* out) const {
    for (Index t = 0; t < count; ++t) out[t] = static_cast<double>((i_begin + 2 * t + k) & 3);
  }
};

void BM_DtwSweepOnly(benchmark::State& state) {
  const Index n = state.range(0);
  const bool with_path = state.range(1) != 0;
  const UnitCost cost{n};
  rlfd::DtwWorkspace<double> ws(n, n, with_path);
  std::vector<rlfd::DtwPair> path;
  path.reserve(static_cast<std::size_t>(2 * n));
  for (auto _ : state) {
    if (with_path) {
      benchmark::DoNotOptimize(rlfd::dtw_path<double>(cost, rlfd::DtwOptions{}, ws, path));
    } else {
      benchmark::DoNotOptimize(rlfd::dtw_cost<double>(cost, rlfd::DtwOptions{}, ws));
    }
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_EuclideanDtw2D(benchmark::State& state) {
  const Index n = state.range(0);
  const Eigen::MatrixXd a = random_walk_poses<double>(n, 1).middleRows(1, 2);
  const Eigen::MatrixXd b = random_walk_poses<double>(n, 2).middleRows(1, 2);
  const rlfd::EuclideanDtwCost<double> cost(a, b);
  rlfd::DtwWorkspace<double> ws(n, n, true);
  std::vector<rlfd::DtwPair> path;
  for (auto _ : state) benchmark::DoNotOptimize(rlfd::dtw_path<double>(cost, rlfd::DtwOptions{}, ws, path));
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

std::vector<Eigen::MatrixXd> demo_set(int count, Index n) {
  std::vector<Eigen::MatrixXd> demos;
  const Eigen::MatrixXd base = random_walk_poses<double>(n, 7);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  const double pi = std::acos(-1.0);
  for (int d = 0; d < count; ++d) {
    const double warp = 0.4 * (static_cast<double>(d) / count - 0.5);
    Eigen::MatrixXd x(8, n);
    for (Index k = 0; k < n; ++k) {
      const double v = static_cast<double>(k) / static_cast<double>(n - 1);
      const double s = v - warp * std::sin(2 * pi * v) / (2 * pi);
      const Index src = std::min<Index>(static_cast<Index>(s * static_cast<double>(n - 1)), n - 1);
      x.col(k) = base.col(src);
      x(0, k) = 0.01 * static_cast<double>(k);
      x.block<3, 1>(1, k) += 0.005 * Eigen::Vector3d(g(rng), g(rng), g(rng));
      Eigen::Vector4d q = x.block<4, 1>(4, k) + 0.01 * Eigen::Vector4d(g(rng), g(rng), g(rng), g(rng));
      x.block<4, 1>(4, k) = q.normalized();
    }
    demos.push_back(x);
  }
  return demos;
}

void BM_ReferenceChoice12x200(benchmark::State& state) {
  const auto demos = demo_set(12, 200);
  std::vector<Eigen::VectorXd> w;
  for (const auto& d : demos) w.push_back(Eigen::VectorXd::Constant(d.cols(), 0.5));
  rlfd::DtwBatchOptions options;
  options.num_threads = static_cast<int>(state.range(0));
  options.exploit_symmetry = state.range(1) != 0;
  for (auto _ : state) benchmark::DoNotOptimize(rlfd::select_reference_pose<double>(demos, w, w, options).reference);
  const double pairs = options.exploit_symmetry ? 66.0 : 132.0;
  state.counters["cells/s"] = benchmark::Counter(pairs * 200.0 * 200.0, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_LearnedWeightsLoop12x200(benchmark::State& state) {
  const auto demos = demo_set(12, 200);
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.num_components = 5;
  options.max_iterations = 10;
  options.batch.num_threads = static_cast<int>(state.range(0));
  int iterations = 0;
  for (auto _ : state) {
    const auto r = rlfd::learn_dtw_weights<double>(demos, options);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.reference);
  }
  state.counters["loop_rounds"] = iterations;
}

}  // namespace

BENCHMARK_TEMPLATE(BM_PoseDtwCostOnly, double)->Arg(200)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseDtwPath, double)->Arg(200)->Arg(1000)->Arg(2000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseDtwCostOnly, float)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseDtwPath, float)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseCostStripsOnly, double)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseCostStripsOnly, float)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseDtwPathWithSetup)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseDtwPlainLoop)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DtwSweepOnly)->Args({1000, 0})->Args({1000, 1})->ArgNames({"N", "path"})->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EuclideanDtw2D)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceChoice12x200)
    ->Args({1, 1})
    ->Args({1, 0})
    ->Args({2, 1})
    ->ArgNames({"threads", "symmetry"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LearnedWeightsLoop12x200)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();
