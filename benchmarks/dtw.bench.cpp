// DTW benchmarks (learn/dtw.hpp): 8-D pose DTW in cells per second, cost only and with the path, the
// reference choice (Eq. 3) for 12 demonstrations × 200 samples, and the full learned-weights loop.
// A plain row-by-row full-matrix loop with std::acos is measured alongside as the baseline, an
// alternative local-cost kernel (sign-selected chord, degree-18 Estrin polynomial) beside the library's,
// and roofline kernels that bound what this core can do: square-root, division and multiply-add throughput over an array, and
// "two square roots per cell" over the same strips as a DTW.
#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/dtw_weights.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <type_traits>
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

// An alternative pose local-cost kernel, for comparison with the library's (dtw_math.hpp): pass 1 takes
// the positions and the chord with the quaternion sign selected by the dot product; pass 2 the degree-18
// arcsine polynomial in Estrin order. The library takes min(|a - b|^2, |a + b|^2) and a degree-17 polynomial
// instead.
namespace sign_select {
template <typename S>
void chords(const S* RLFD_DTW_RESTRICT a, Index na, const S* RLFD_DTW_RESTRICT b, Index nb, S* RLFD_DTW_RESTRICT pos,
            S* RLFD_DTW_RESTRICT chord2, Index count) {
  for (Index t = 0; t < count; ++t) {
    const S dx = a[t] - b[t], dy = a[na + t] - b[nb + t], dz = a[2 * na + t] - b[2 * nb + t];
    pos[t] = a[7 * na + t] * std::sqrt(dx * dx + dy * dy + dz * dz);
    const S aw = a[3 * na + t], ax = a[4 * na + t], ay = a[5 * na + t], az = a[6 * na + t];
    const S bw = b[3 * nb + t], bx = b[4 * nb + t], by = b[5 * nb + t], bz = b[6 * nb + t];
    const S dot = aw * bw + ax * bx + ay * by + az * bz;
    const S s = dot < S(0) ? S(-1) : S(1);
    const S ew = aw - s * bw, ex = ax - s * bx, ey = ay - s * by, ez = az - s * bz;
    chord2[t] = ew * ew + ex * ex + ey * ey + ez * ez;
  }
}
// The degree-18 double polynomial in the squared chord, Estrin's scheme (the library uses
// dtw_angle_poly17).
inline double angle_poly_estrin(double q) noexcept {
  const double q2 = q * q;
  const double q4 = q2 * q2;
  const double q8 = q4 * q4;
  const double q16 = q8 * q8;
  const double p01 = 1.0 + (0.1666666666666497 / 4) * q;
  const double p23 = (0.075000000004057196 / 16) + (0.04464285675907486 / 64) * q;
  const double p45 = (0.030381963565484827 / 256) + (0.02237157990068922 / 1024) * q;
  const double p67 = (0.017364374557432543 / 4096) + (0.013802207247292439 / 16384) * q;
  const double p89 = (0.013202906833121586 / 65536) - (0.0026862034129028472 / 262144) * q;
  const double p1011 = (0.079168459763407792 / 1048576) - (0.29869977683041082 / 4194304) * q;
  const double p1213 = (1.0138034222522634 / 16777216) - (2.503779241424219 / 67108864) * q;
  const double p1415 = (4.6640272633227848 / 268435456) - (6.2560905273032983 / 1073741824) * q;
  const double p1617 = (5.7800858272069497 / 4294967296.0) - (3.2900368993903819 / 17179869184.0) * q;
  const double p1618 = p1617 + (0.89183951706264319 / 68719476736.0) * q2;
  const double s0 = p01 + p23 * q2;
  const double s1 = p45 + p67 * q2;
  const double s2 = p89 + p1011 * q2;
  const double s3 = p1213 + p1415 * q2;
  const double r0 = s0 + s1 * q4;
  const double r1 = s2 + s3 * q4;
  return (r0 + r1 * q8) + p1618 * q16;
}

template <typename S>
void angles(const S* RLFD_DTW_RESTRICT beta2, const S* RLFD_DTW_RESTRICT chord2, S* RLFD_DTW_RESTRICT out,
            Index count) {
  for (Index t = 0; t < count; ++t) {
    const S q2 = chord2[t];
    if constexpr (std::is_same<S, double>::value) {
      out[t] += beta2[t] * (std::sqrt(q2) * angle_poly_estrin(q2));
    } else {
      float r = 0.12406470636078001f / 65536;
      r = r * q2 - 0.13619706308046992f / 16384;
      r = r * q2 + 0.10761063445760564f / 4096;
      r = r * q2 - 0.00710229167624546f / 1024;
      r = r * q2 + 0.03583166480858418f / 256;
      r = r * q2 + 0.04408961748811548f / 64;
      r = r * q2 + 0.07502768454501518f / 16;
      r = r * q2 + 0.1666661400467301f / 4;
      r = r * q2 + 1.000000001630493f;
      out[t] += beta2[t] * (std::sqrt(q2) * r);
    }
  }
}
template <typename S>
void strip(const S* a, Index na, const S* b, Index nb, S* out, Index count) {
  S chord2[rlfd::detail::kDtwPoseChunk];
  for (Index t0 = 0; t0 < count; t0 += rlfd::detail::kDtwPoseChunk) {
    const Index len = std::min(count - t0, rlfd::detail::kDtwPoseChunk);
    chords(a + t0, na, b + t0, nb, out + t0, chord2, len);
    angles(a + 9 * na + t0, chord2, out + t0, len);
  }
}
// The same 10-row / 7-row structure of arrays as PoseDtwCost builds (constant weights 1/2).
template <typename S>
struct PoseSoa {
  Index n;
  std::vector<S> a, b;
  explicit PoseSoa(Index n_) : n(n_), a(static_cast<std::size_t>(10 * n_)), b(static_cast<std::size_t>(7 * n_)) {
    const auto x = random_walk_poses<S>(n, 1), y = random_walk_poses<S>(n, 2);
    for (Index r = 0; r < 7; ++r) {
      for (Index k = 0; k < n; ++k) {
        a[static_cast<std::size_t>(r * n + k)] = x(r + 1, k);
        b[static_cast<std::size_t>(r * n + (n - 1 - k))] = y(r + 1, k);
      }
    }
    for (Index k = 0; k < n; ++k) {
      a[static_cast<std::size_t>(7 * n + k)] = S(0.5);
      a[static_cast<std::size_t>(8 * n + k)] = S(0.5);
      a[static_cast<std::size_t>(9 * n + k)] = S(1);
    }
  }
};
}  // namespace sign_select

// The alternative kernel over every anti-diagonal strip (compare BM_PoseCostStripsOnly).
template <typename S>
void BM_PoseCostStripsSignSelect(benchmark::State& state) {
  const Index n = state.range(0);
  const sign_select::PoseSoa<S> soa(n);
  std::vector<S> strip(static_cast<std::size_t>(n));
  for (auto _ : state) {
    for (Index k = 0; k < 2 * n - 1; ++k) {
      const Index lo = std::max<Index>(0, k - n + 1), hi = std::min(n - 1, k);
      sign_select::strip(soa.a.data() + lo, n, soa.b.data() + (n - 1 - (k - lo)), n, strip.data(), hi - lo + 1);
      benchmark::DoNotOptimize(strip.data());
    }
    benchmark::ClobberMemory();
  }
  state.counters["cells/s"] =
      benchmark::Counter(static_cast<double>(n * n), benchmark::Counter::kIsIterationInvariantRate);
}

/// Rooflines 1 and 2: the throughput of one element-wise operation over a 1024-element array in L1
/// (vectorised), "time/elem" = CPU time per element.
template <typename S, typename Op>
void roofline_elementwise(benchmark::State& state, const Op& op) {
  const Index n = 1024;
  std::vector<S> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
  for (Index t = 0; t < n; ++t) x[static_cast<std::size_t>(t)] = S(0.001) * static_cast<S>(t + 1);
  for (auto _ : state) {
    const S* RLFD_DTW_RESTRICT in = x.data();
    S* RLFD_DTW_RESTRICT out = y.data();
    for (Index t = 0; t < n; ++t) out[t] = op(in[t]);
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.counters["time/elem"] = benchmark::Counter(
      static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Roofline 1: square-root throughput (vsqrtpd / vsqrtps).
template <typename S>
void BM_RooflineSqrt(benchmark::State& state) {
  roofline_elementwise<S>(state, [](S v) { return std::sqrt(v); });
}

// Roofline 2: division throughput (vdivpd / vdivps) over the same array.
template <typename S>
void BM_RooflineDiv(benchmark::State& state) {
  roofline_elementwise<S>(state, [](S v) { return S(1) / (v + S(1)); });
}

// Roofline 3: floating-point operation throughput: 16 independent multiply-adds plus 3 adds per element
// in registers (19 lane-operations per element). "time/elem" / 19 = time per lane-operation.
template <typename S>
void BM_RooflineFma(benchmark::State& state) {
  const Index n = 1024;
  std::vector<S> x(static_cast<std::size_t>(n)), y(static_cast<std::size_t>(n));
  for (Index t = 0; t < n; ++t) x[static_cast<std::size_t>(t)] = S(0.0005) * static_cast<S>(t + 1);
  for (auto _ : state) {
    const S* RLFD_DTW_RESTRICT in = x.data();
    S* RLFD_DTW_RESTRICT out = y.data();
    for (Index t = 0; t < n; ++t) {
      const S v = in[t];
      S c0 = v * S(0.99) + S(0.1), c1 = v * S(0.98) + S(0.2), c2 = v * S(0.97) + S(0.3), c3 = v * S(0.96) + S(0.4);
      for (int k = 0; k < 3; ++k) {
        c0 = c0 * v + S(0.1);
        c1 = c1 * v + S(0.2);
        c2 = c2 * v + S(0.3);
        c3 = c3 * v + S(0.4);
      }
      out[t] = (c0 + c1) + (c2 + c3);
    }
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  state.counters["time/elem"] = benchmark::Counter(
      static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// Roofline 4: the lower-bound kernel "two square roots per cell" over every anti-diagonal strip of an
// N × N pair, reading the same structure of arrays as the pose kernel: out = α·√(Δx²) + β·√(qw_a·qw_b)
// (the minimum data movement plus the two roots; no polynomial, no chord). No exact pose cost can run
// faster than this on a core whose square-root unit is the bound.
template <typename S>
void BM_RooflineTwoSqrtPerCell(benchmark::State& state) {
  const Index n = state.range(0);
  const sign_select::PoseSoa<S> soa(n);
  std::vector<S> strip(static_cast<std::size_t>(n));
  for (auto _ : state) {
    for (Index k = 0; k < 2 * n - 1; ++k) {
      const Index lo = std::max<Index>(0, k - n + 1), hi = std::min(n - 1, k), count = hi - lo + 1;
      const S* RLFD_DTW_RESTRICT a = soa.a.data() + lo;
      const S* RLFD_DTW_RESTRICT b = soa.b.data() + (n - 1 - (k - lo));
      S* RLFD_DTW_RESTRICT out = strip.data();
      for (Index t = 0; t < count; ++t) {
        const S dx = a[t] - b[t];
        out[t] = a[7 * n + t] * std::sqrt(dx * dx) + a[9 * n + t] * std::sqrt(a[3 * n + t] * b[3 * n + t] + S(1));
      }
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
template <typename S>
struct UnitCost {
  Index n;
  Index rows() const { return n; }
  Index cols() const { return n; }
  void fill_antidiagonal(Index i_begin, Index k, Index count, S* out) const {
    for (Index t = 0; t < count; ++t) out[t] = static_cast<S>((i_begin + 2 * t + k) & 3);
  }
};

template <typename S>
void BM_DtwSweepOnly(benchmark::State& state) {
  const Index n = state.range(0);
  const bool with_path = state.range(1) != 0;
  const UnitCost<S> cost{n};
  rlfd::DtwWorkspace<S> ws(n, n, with_path);
  std::vector<rlfd::DtwPair> path;
  path.reserve(static_cast<std::size_t>(2 * n));
  for (auto _ : state) {
    if (with_path) {
      benchmark::DoNotOptimize(rlfd::dtw_path<S>(cost, rlfd::DtwOptions{}, ws, path));
    } else {
      benchmark::DoNotOptimize(rlfd::dtw_cost<S>(cost, rlfd::DtwOptions{}, ws));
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
BENCHMARK_TEMPLATE(BM_PoseCostStripsSignSelect, double)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_PoseCostStripsSignSelect, float)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RooflineTwoSqrtPerCell, double)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RooflineTwoSqrtPerCell, float)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_RooflineSqrt, double);
BENCHMARK_TEMPLATE(BM_RooflineSqrt, float);
BENCHMARK_TEMPLATE(BM_RooflineDiv, double);
BENCHMARK_TEMPLATE(BM_RooflineDiv, float);
BENCHMARK_TEMPLATE(BM_RooflineFma, double);
BENCHMARK_TEMPLATE(BM_RooflineFma, float);
BENCHMARK(BM_PoseDtwPathWithSetup)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PoseDtwPlainLoop)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_DtwSweepOnly, double)
    ->Args({1000, 0})
    ->Args({1000, 1})
    ->ArgNames({"N", "path"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_DtwSweepOnly, float)
    ->Args({1000, 0})
    ->Args({1000, 1})
    ->ArgNames({"N", "path"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EuclideanDtw2D)->Arg(1000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceChoice12x200)
    ->Args({1, 1})
    ->Args({1, 0})
    ->Args({2, 1})
    ->ArgNames({"threads", "symmetry"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_LearnedWeightsLoop12x200)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
