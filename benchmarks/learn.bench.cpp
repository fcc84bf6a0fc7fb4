// Learning-stage benchmarks: GMM EM (K = 10, 12 demos x 200 samples x 8 dims), the BIC sweep K = 1..15,
// TP-GMM EM with P = 3, the product of Gaussians for new frames (K = 10, P = 3, D = 8; fixed Dim = 8 and
// dynamic; the SoA fast path and the generic kernel), one GMR step, the online TP-GMR step with still and
// with moving frames, and the roofline of the SoA product (lane FMA, sqrt and division throughput).

#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <benchmark/benchmark.h>
#include <Eigen/Geometry>

#include <cmath>
#include <vector>

namespace {

constexpr int kDemos = 12;
constexpr int kSamples = 200;

// 8-D demonstrations [t, x, y, z, qw, qx, qy, qz]: smooth curves varying per demonstration, with noise.
Eigen::MatrixXd make_demos() {
  rlfd::detail::Rng rng(2024);
  Eigen::MatrixXd x(8, kDemos * kSamples);
  for (int m = 0; m < kDemos; ++m) {
    const double a = 0.8 + 0.4 * rng.uniform(), ph = 0.3 * rng.uniform(), off = 0.1 * rng.normal();
    for (int k = 0; k < kSamples; ++k) {
      const double t = static_cast<double>(k) / (kSamples - 1);
      const int j = m * kSamples + k;
      x(0, j) = t;
      x(1, j) = a * std::sin(3.0 * t + ph) + 0.01 * rng.normal();
      x(2, j) = a * std::cos(2.0 * t) + off + 0.01 * rng.normal();
      x(3, j) = 0.5 * t * t + 0.2 * off + 0.01 * rng.normal();
      const Eigen::Vector3d axis = Eigen::Vector3d(std::sin(t + ph), std::cos(t), 0.5).normalized();
      const Eigen::Quaterniond q(Eigen::AngleAxisd(1.5 * t * a, axis));
      x(4, j) = q.w() + 0.005 * rng.normal();
      x(5, j) = q.x() + 0.005 * rng.normal();
      x(6, j) = q.y() + 0.005 * rng.normal();
      x(7, j) = q.z() + 0.005 * rng.normal();
    }
  }
  return x;
}

const Eigen::MatrixXd& demos() {
  static const Eigen::MatrixXd d = make_demos();
  return d;
}

// sklearn-comparable settings: tol 1e-3 on the average log-likelihood, reg_covar 1e-6, one k-means init.
rlfd::EmOptions<double> sklearn_like() {
  rlfd::EmOptions<double> o;
  o.tolerance = 1e-3;
  o.regularization = 1e-6;
  o.init_regularization = 1e-6;
  o.min_iterations = 1;
  o.max_iterations = 100;
  o.kmeans_restarts = 1;
  return o;
}

// An 8-D rigid frame A = blockdiag(1, R, L(q)), b = [0, p, 0].
void rigid_frame(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& p, Eigen::Matrix<double, 8, 8>& a,
                 Eigen::Matrix<double, 8, 1>& b) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(angle, axis.normalized()));
  a.setZero();
  a(0, 0) = 1.0;
  a.block<3, 3>(1, 1) = q.toRotationMatrix();
  Eigen::Matrix4d l;
  l << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), -q.z(), q.y(), q.y(), q.z(), q.w(), -q.x(), q.z(), -q.y(), q.x(),
      q.w();
  a.block<4, 4>(4, 4) = l;
  b.setZero();
  b.segment<3>(1) = p;
}

std::vector<Eigen::MatrixXd> make_frame_data(int frames) {
  const Eigen::MatrixXd& x = demos();
  std::vector<Eigen::MatrixXd> out(static_cast<std::size_t>(frames), Eigen::MatrixXd(8, x.cols()));
  rlfd::detail::Rng rng(7);
  for (int m = 0; m < kDemos; ++m)
    for (int p = 0; p < frames; ++p) {
      Eigen::Matrix<double, 8, 8> a;
      Eigen::Matrix<double, 8, 1> b;
      rigid_frame(rng.uniform() * 3.0, Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()),
                  Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()), a, b);
      const Eigen::Matrix<double, 8, 8> ainv = a.inverse();
      out[static_cast<std::size_t>(p)].middleCols(m * kSamples, kSamples) =
          ainv * (x.middleCols(m * kSamples, kSamples).colwise() - b);
    }
  return out;
}

void BM_GmmFitK10(benchmark::State& state) {
  const Eigen::MatrixXd& x = demos();
  const auto o = sklearn_like();
  int iterations = 0;
  for (auto _ : state) {
    auto fit = rlfd::fit_gmm(x, 10, o);
    iterations = fit.result.iterations;
    benchmark::DoNotOptimize(fit.model.priors.data());
  }
  state.counters["em_iterations"] = iterations;
}
BENCHMARK(BM_GmmFitK10)->Unit(benchmark::kMillisecond);

// EM iterations alone (from a fixed start, exactly 48 iterations as scikit-learn's fit).
void BM_GmmEm48Iterations(benchmark::State& state) {
  const Eigen::MatrixXd& x = demos();
  auto o = sklearn_like();
  const auto start = rlfd::fit_gmm(x, 10, o).model;
  o.tolerance = 0.0;
  o.min_iterations = 48;
  o.max_iterations = 48;
  for (auto _ : state) {
    auto fit = rlfd::fit_gmm(x, start, o);
    benchmark::DoNotOptimize(fit.model.priors.data());
  }
}
BENCHMARK(BM_GmmEm48Iterations)->Unit(benchmark::kMillisecond);

void BM_BicSweep1to15(benchmark::State& state) {
  const Eigen::MatrixXd& x = demos();
  const auto o = sklearn_like();
  int best = 0;
  for (auto _ : state) {
    auto sel = rlfd::select_gmm_components(x, 1, 15, o);
    best = sel.curve.best_num_components;
    benchmark::DoNotOptimize(sel.best.model.priors.data());
  }
  state.counters["best_K"] = best;
}
BENCHMARK(BM_BicSweep1to15)->Unit(benchmark::kMillisecond);

// TP-GMM EM, P = 3 frames (24 stacked dimensions), K = 10, time-based init, 50 EM iterations (k-means
// on these well-separated stacked views lands on a fixed point after 2 iterations, which says nothing).
void BM_TpgmmFitP3K10(benchmark::State& state) {
  static const auto fd = make_frame_data(3);
  auto o = sklearn_like();
  o.init = rlfd::EmInit::kTimeBins;
  o.tolerance = 0.0;
  o.max_iterations = 50;
  int iterations = 0;
  for (auto _ : state) {
    auto fit = rlfd::fit_tpgmm(fd, 10, o);
    iterations = fit.result.iterations;
    benchmark::DoNotOptimize(fit.model.priors.data());
  }
  state.counters["em_iterations"] = iterations;
}
BENCHMARK(BM_TpgmmFitP3K10)->Unit(benchmark::kMillisecond);

rlfd::TaskParameterizedGmm<double> learned_tpgmm() {
  static const auto model = rlfd::fit_tpgmm(make_frame_data(3), 10, sklearn_like()).model;
  return model;
}

// Product of Gaussians for new frames: 3 frames change every call (K = 10, D = 8); `fast_path` false forces
// the generic kernel (the path every frame kind takes), the yardstick of the SoA fast path in the same binary.
template <typename Product>
void run_product_new_frames(benchmark::State& state, bool fast_path) {
  Product prod(learned_tpgmm(), state.range(0) != 0);
  prod.set_fast_path_enabled(fast_path);
  Eigen::Matrix<double, 8, 8> a[2][3];
  Eigen::Matrix<double, 8, 1> b[2][3];
  for (int s = 0; s < 2; ++s)
    for (int p = 0; p < 3; ++p)
      rigid_frame(0.3 * (s + 1) + p, Eigen::Vector3d(1.0, 0.2 * p, 0.5 * s), Eigen::Vector3d(0.1 * p, s, 0.3), a[s][p],
                  b[s][p]);
  int s = 0;
  for (auto _ : state) {
    for (int p = 0; p < 3; ++p) prod.set_frame(p, a[s][p], b[s][p]);
    benchmark::DoNotOptimize(prod.update());
    s ^= 1;
  }
}

void BM_ProductNewFramesK10P3(benchmark::State& state) {
  run_product_new_frames<rlfd::TpgmmProduct<double, 8>>(state, true);
}
BENCHMARK(BM_ProductNewFramesK10P3)->ArgName("orthogonal")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ProductNewFramesK10P3Generic(benchmark::State& state) {
  run_product_new_frames<rlfd::TpgmmProduct<double, 8>>(state, false);
}
BENCHMARK(BM_ProductNewFramesK10P3Generic)->ArgName("orthogonal")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The same with the dynamic-size instantiation TpgmmProduct<double> (Eigen::Dynamic), for comparison.
void BM_ProductNewFramesK10P3Dynamic(benchmark::State& state) {
  run_product_new_frames<rlfd::TpgmmProduct<double>>(state, true);
}
BENCHMARK(BM_ProductNewFramesK10P3Dynamic)->ArgName("orthogonal")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Online TP-GMR step when all three frames move every cycle: product (Eq. 4), GMR refresh, GMR at t.
void BM_TpGmrMovingFramesStepK10P3(benchmark::State& state) {
  rlfd::TpReproductionOptions<double> ro;
  ro.orthogonal_frames = true;
  ro.gmr.quaternion_output = 3;
  rlfd::TpGmr<double, 8, 1, 7> tpgmr(learned_tpgmm(), {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = tpgmr.make_workspace();
  Eigen::Matrix<double, 8, 8> a[2][3];
  Eigen::Matrix<double, 8, 1> b[2][3];
  for (int s = 0; s < 2; ++s)
    for (int p = 0; p < 3; ++p)
      rigid_frame(0.3 * (s + 1) + p, Eigen::Vector3d(1.0, 0.2 * p, 0.5 * s), Eigen::Vector3d(0.1 * p, s, 0.3), a[s][p],
                  b[s][p]);
  Eigen::Matrix<double, 1, 1> t;
  Eigen::Matrix<double, 7, 1> mean;
  Eigen::Matrix<double, 7, 7> cov;
  double tt = 0.0;
  int s = 0;
  for (auto _ : state) {
    for (int p = 0; p < 3; ++p) tpgmr.set_frame(p, a[s][p], b[s][p]);
    t(0) = tt;
    benchmark::DoNotOptimize(tpgmr.predict(t, mean, cov, ws));
    tt += 0.001;
    if (tt > 1.0) tt = 0.0;
    s ^= 1;
  }
}
BENCHMARK(BM_TpGmrMovingFramesStepK10P3)->Unit(benchmark::kMicrosecond);

// GMR at one time step: t -> 7-D pose on the product mixture (K = 10).
void BM_GmrStepK10(benchmark::State& state) {
  rlfd::TpgmmProduct<double, 8> prod(learned_tpgmm());
  prod.update();
  const rlfd::Gmr<double, 1, 7> gmr(prod.product(), {0}, {1, 2, 3, 4, 5, 6, 7});
  auto ws = gmr.make_workspace();
  Eigen::Matrix<double, 1, 1> t;
  Eigen::Matrix<double, 7, 1> mean;
  Eigen::Matrix<double, 7, 7> cov;
  double tt = 0.0;
  for (auto _ : state) {
    t(0) = tt;
    benchmark::DoNotOptimize(gmr.predict(t, mean, cov, ws));
    benchmark::DoNotOptimize(mean.data());
    tt += 0.001;
    if (tt > 1.0) tt = 0.0;
  }
}
BENCHMARK(BM_GmrStepK10)->Unit(benchmark::kNanosecond);

// The online step of the reproduction with still frames: cached product, GMR with the quaternion re-normalised.
void BM_TpGmrCachedStepK10P3(benchmark::State& state) {
  rlfd::TpReproductionOptions<double> ro;
  ro.orthogonal_frames = true;
  ro.gmr.quaternion_output = 3;
  rlfd::TpGmr<double, 8, 1, 7> tpgmr(learned_tpgmm(), {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = tpgmr.make_workspace();
  Eigen::Matrix<double, 1, 1> t;
  Eigen::Matrix<double, 7, 1> mean;
  Eigen::Matrix<double, 7, 7> cov;
  double tt = 0.0;
  for (auto _ : state) {
    t(0) = tt;
    benchmark::DoNotOptimize(tpgmr.predict(t, mean, cov, ws));
    tt += 0.001;
    if (tt > 1.0) tt = 0.0;
  }
}
BENCHMARK(BM_TpGmrCachedStepK10P3)->Unit(benchmark::kNanosecond);

// Roofline of the SoA product (docs/benchmarks.md): the throughput of the operations that bound it, on the
// same lane type (4 doubles, one AVX2 register; on znver1 split into two 128-bit halves).
using RooflineLane = Eigen::Array<double, 4, 1>;

// Independent lane FMAs with register operands (8 chains, more than the FMA latency needs): the peak.
void BM_RooflineLaneFmaRegister(benchmark::State& state) {
  RooflineLane acc[8];
  for (int j = 0; j < 8; ++j) acc[j] = RooflineLane::Constant(1e-3 * j);
  const RooflineLane x = RooflineLane::Constant(0.999999), y = RooflineLane::Constant(1e-9);
  for (auto _ : state) {
    for (int it = 0; it < 64; ++it)
      for (int j = 0; j < 8; ++j) acc[j] = acc[j] * x + y;
    benchmark::DoNotOptimize(acc);
  }
  state.counters["lane_fma"] =
      benchmark::Counter(64.0 * 8.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RooflineLaneFmaRegister);

// Lane FMAs reading one operand from L1 with a broadcast coefficient, the kernel's dominant form
// (48 lanes = one frame's Λ and η, 8 register accumulators, 8 coefficients).
void BM_RooflineLaneFmaL1(benchmark::State& state) {
  RooflineLane data[48];
  double coef[8];
  for (int i = 0; i < 48; ++i) data[i] = RooflineLane::Constant(1e-3 * i);
  for (int j = 0; j < 8; ++j) coef[j] = 1.0 - 1e-4 * j;
  RooflineLane acc[8];
  for (int j = 0; j < 8; ++j) acc[j] = RooflineLane::Zero();
  for (auto _ : state) {
    benchmark::DoNotOptimize(data);
    for (int r = 0; r < 6; ++r)
      for (int j = 0; j < 8; ++j) acc[j] += coef[j] * data[8 * r + j];
    benchmark::DoNotOptimize(acc);
  }
  state.counters["lane_fma"] =
      benchmark::Counter(48.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RooflineLaneFmaL1);

// One lane pivot of the Cholesky: sqrt then reciprocal (8 independent lanes).
void BM_RooflineLaneSqrtDiv(benchmark::State& state) {
  RooflineLane d[8];
  for (int j = 0; j < 8; ++j) d[j] = RooflineLane::Constant(2.0 + j);
  const RooflineLane one = RooflineLane::Constant(1.0);
  for (auto _ : state) {
    for (int it = 0; it < 16; ++it)
      for (int j = 0; j < 8; ++j) d[j] = d[j].sqrt().inverse() + one;
    benchmark::DoNotOptimize(d);
  }
  state.counters["lane_sqrt_div"] =
      benchmark::Counter(16.0 * 8.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RooflineLaneSqrtDiv);

}  // namespace
