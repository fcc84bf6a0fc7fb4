// Benchmarks of the core math: the product of P = 3 Gaussians in 8-D (Eq. 4, the per-component cost of
// the online TP-GMM product), fixed-size and dynamic; quaternion angle, log and exp; mapping a frame-local
// Gaussian into the world. The yardsticks (reference_eigen_*) do the same with plain Eigen: the precisions
// summed and one LLT, Eigen::Quaterniond's product and angular distance.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

#include <random>
#include <vector>

#include "rlfd/core/gaussian.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"

namespace {

template <typename Scalar, int Dim>
Eigen::Matrix<Scalar, Dim, Dim> random_spd(std::mt19937& rng, Eigen::Index d) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::MatrixXd m(d, d);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = normal(rng);
  Eigen::MatrixXd s = m * m.transpose() + static_cast<double>(d) * Eigen::MatrixXd::Identity(d, d);
  return s.cast<Scalar>();
}

template <typename Scalar, int Dim>
Eigen::Matrix<Scalar, Dim, 1> random_vector(std::mt19937& rng, Eigen::Index d) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Matrix<Scalar, Dim, 1> v(d);
  for (Eigen::Index i = 0; i < d; ++i) v(i) = Scalar(normal(rng));
  return v;
}

rlfd::Quaternion<double> random_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  return rlfd::Quaternion<double>(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
}

// Product of P = 3 world Gaussians given with their precisions (the cached case: frames still).
template <typename Scalar, int Dim>
void BM_GaussianProduct3(benchmark::State& state) {
  std::mt19937 rng(1);
  std::vector<rlfd::Gaussian<Scalar, Dim>> gs;
  for (int p = 0; p < 3; ++p) gs.emplace_back(random_vector<Scalar, Dim>(rng, 8), random_spd<Scalar, Dim>(rng, 8));
  rlfd::GaussianProductWorkspace<Scalar, Dim> ws(8);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ws.multiply(gs.data(), gs.size()));
    benchmark::DoNotOptimize(ws.mean().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK_TEMPLATE(BM_GaussianProduct3, double, 8)->Name("product_P3_D8/fixed/double");
BENCHMARK_TEMPLATE(BM_GaussianProduct3, double, Eigen::Dynamic)->Name("product_P3_D8/dynamic/double");
BENCHMARK_TEMPLATE(BM_GaussianProduct3, float, 8)->Name("product_P3_D8/fixed/float");

// Product of P = 3 frame-local Gaussians mapped through their frames first (the moving-frames case):
// A Σ Aᵀ, its Cholesky factor and inverse per factor, then Eq. (4).
template <typename Scalar, int Dim>
void BM_GaussianProduct3Affine(benchmark::State& state) {
  std::mt19937 rng(2);
  std::vector<rlfd::Gaussian<Scalar, Dim>> gs;
  std::vector<rlfd::TaskFrame<Scalar, Dim>> frames;
  for (int p = 0; p < 3; ++p) {
    gs.emplace_back(random_vector<Scalar, Dim>(rng, 8), random_spd<Scalar, Dim>(rng, 8));
    frames.push_back(rlfd::TaskFrame<Scalar, Dim>::from_pose(random_vector<Scalar, 3>(rng, 3),
                                                             random_quaternion(rng).cast<Scalar>()));
  }
  rlfd::GaussianProductWorkspace<Scalar, Dim> ws(8);
  for (auto _ : state) {
    ws.reset();
    for (std::size_t p = 0; p < 3; ++p) ws.add_affine(frames[p].A, frames[p].b, gs[p].mean(), gs[p].covariance());
    benchmark::DoNotOptimize(ws.finish());
    benchmark::DoNotOptimize(ws.mean().data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK_TEMPLATE(BM_GaussianProduct3Affine, double, 8)->Name("product_P3_D8_with_frames/fixed/double");
BENCHMARK_TEMPLATE(BM_GaussianProduct3Affine, double, Eigen::Dynamic)->Name("product_P3_D8_with_frames/dynamic/double");

// Setup-path convenience: a Gaussian (validation, Cholesky, precision) mapped into the world by a frame.
void BM_TaskFrameToWorldGaussian(benchmark::State& state) {
  std::mt19937 rng(3);
  const rlfd::Gaussian<double, 8> g(random_vector<double, 8>(rng, 8), random_spd<double, 8>(rng, 8));
  const auto frame = rlfd::TaskFrame<double, 8>::from_pose(random_vector<double, 3>(rng, 3), random_quaternion(rng));
  for (auto _ : state) {
    auto world = frame.to_world(g);
    benchmark::DoNotOptimize(world.mean().data());
  }
}
BENCHMARK(BM_TaskFrameToWorldGaussian)->Name("task_frame_to_world_gaussian/D8/double");

void BM_TaskFrameToLocalVector(benchmark::State& state) {
  std::mt19937 rng(4);
  const auto frame = rlfd::TaskFrame<double, 8>::from_pose(random_vector<double, 3>(rng, 3), random_quaternion(rng));
  Eigen::Matrix<double, 8, 1> x = random_vector<double, 8>(rng, 8);
  for (auto _ : state) {
    benchmark::DoNotOptimize(x);
    Eigen::Matrix<double, 8, 1> local = frame.to_local(x);
    benchmark::DoNotOptimize(local.data());
  }
}
BENCHMARK(BM_TaskFrameToLocalVector)->Name("task_frame_to_local_vector/D8/double");

void BM_QuatAngle(benchmark::State& state) {
  std::mt19937 rng(5);
  rlfd::Quaternion<double> a = random_quaternion(rng);
  rlfd::Quaternion<double> b = random_quaternion(rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(rlfd::quat_angle(a, b));
  }
}
BENCHMARK(BM_QuatAngle)->Name("quat_angle/double");

void BM_QuatLog(benchmark::State& state) {
  std::mt19937 rng(6);
  rlfd::Quaternion<double> q = random_quaternion(rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(q);
    Eigen::Vector3d v = rlfd::quat_log(q);
    benchmark::DoNotOptimize(v.data());
  }
}
BENCHMARK(BM_QuatLog)->Name("quat_log/double");

void BM_QuatExp(benchmark::State& state) {
  Eigen::Vector3d v(0.3, -0.4, 0.5);
  for (auto _ : state) {
    benchmark::DoNotOptimize(v);
    rlfd::Quaternion<double> q = rlfd::quat_exp(v);
    benchmark::DoNotOptimize(q.data());
  }
}
BENCHMARK(BM_QuatExp)->Name("quat_exp/double");

void BM_QuatMultiply(benchmark::State& state) {
  std::mt19937 rng(7);
  rlfd::Quaternion<double> a = random_quaternion(rng);
  rlfd::Quaternion<double> b = random_quaternion(rng);
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    rlfd::Quaternion<double> c = rlfd::quat_multiply(a, b);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_QuatMultiply)->Name("quat_multiply/double");

// Yardstick of the product: Eq. (4) written plainly with fixed-size Eigen from the same precisions,
// Λ = Σ_p Λ_p, η = Σ_p Λ_p μ_p, one LLT of Λ, Σ = Λ⁻¹ and μ = Σ η.
void BM_ReferenceEigenProduct(benchmark::State& state) {
  std::mt19937 rng(1);
  Eigen::Matrix<double, 8, 8> precision[3];
  Eigen::Matrix<double, 8, 1> mean[3];
  for (int p = 0; p < 3; ++p) {
    mean[p] = random_vector<double, 8>(rng, 8);
    precision[p] = random_spd<double, 8>(rng, 8).inverse();
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(precision);
    Eigen::Matrix<double, 8, 8> lambda = precision[0] + precision[1] + precision[2];
    Eigen::Matrix<double, 8, 1> eta = precision[0] * mean[0] + precision[1] * mean[1] + precision[2] * mean[2];
    const Eigen::LLT<Eigen::Matrix<double, 8, 8>> llt(lambda);
    Eigen::Matrix<double, 8, 8> sigma = llt.solve(Eigen::Matrix<double, 8, 8>::Identity());
    Eigen::Matrix<double, 8, 1> mu = sigma * eta;
    benchmark::DoNotOptimize(sigma.data());
    benchmark::DoNotOptimize(mu.data());
  }
}
BENCHMARK(BM_ReferenceEigenProduct)->Name("reference_eigen_product_P3_D8");

void BM_ReferenceEigenQuatMultiply(benchmark::State& state) {
  std::mt19937 rng(7);
  const rlfd::Quaternion<double> qa = random_quaternion(rng), qb = random_quaternion(rng);
  Eigen::Quaterniond a(qa(0), qa(1), qa(2), qa(3)), b(qb(0), qb(1), qb(2), qb(3));
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    Eigen::Quaterniond c = a * b;
    benchmark::DoNotOptimize(c.coeffs().data());
  }
}
BENCHMARK(BM_ReferenceEigenQuatMultiply)->Name("reference_eigen_quat_multiply");

void BM_ReferenceEigenQuatAngle(benchmark::State& state) {
  std::mt19937 rng(5);
  const rlfd::Quaternion<double> qa = random_quaternion(rng), qb = random_quaternion(rng);
  Eigen::Quaterniond a(qa(0), qa(1), qa(2), qa(3)), b(qb(0), qb(1), qb(2), qb(3));
  for (auto _ : state) {
    benchmark::DoNotOptimize(a);
    benchmark::DoNotOptimize(b);
    benchmark::DoNotOptimize(a.angularDistance(b));
  }
}
BENCHMARK(BM_ReferenceEigenQuatAngle)->Name("reference_eigen_quat_angle");

}  // namespace
