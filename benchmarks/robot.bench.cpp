// Robot kinematics: rlfd's compile-time SerialChain on the YuMi left arm, against Orocos KDL
// (ChainFkSolverPos_recursive + ChainJntToJacSolver) on the same chain, in the same binary.
//
//   rlfd_bench_robot --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "rlfd/robot/yumi.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

#ifdef RLFD_HAVE_KDL
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/frames.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "kdl_yumi.hpp"
#endif

namespace {

using Model = rlfd::YumiLeftArm;
constexpr int kConfigs = 64;  // cycle through several configurations (no constant folding)

template <typename Scalar>
std::vector<Eigen::Matrix<Scalar, 7, 1>> configurations() {
  std::mt19937 rng(42u);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  std::vector<Eigen::Matrix<Scalar, 7, 1>> qs(kConfigs);
  for (auto& q : qs)
    for (int i = 0; i < 7; ++i) q(i) = Scalar(u(rng));
  return qs;
}

template <typename Scalar>
void BM_rlfd_fk(benchmark::State& state) {
  using Chain = rlfd::SerialChain<Model, Scalar>;
  const Chain chain;
  typename Chain::Data data;
  const auto qs = configurations<Scalar>();
  std::size_t i = 0;
  for (auto _ : state) {
    chain.forward_kinematics(qs[i++ % kConfigs], data);
    benchmark::DoNotOptimize(data);
  }
}

template <typename Scalar>
void BM_rlfd_fk_tool_jacobian(benchmark::State& state) {
  using Chain = rlfd::SerialChain<Model, Scalar>;
  const Chain chain;
  typename Chain::Data data;
  typename Chain::Jacobian J;
  const auto qs = configurations<Scalar>();
  std::size_t i = 0;
  for (auto _ : state) {
    chain.forward_kinematics(qs[i++ % kConfigs], data);
    chain.tool_jacobian(data, J);
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(data);
  }
}

/// FK + for each of the 8 capsules its base-frame segment and the point Jacobian at its far end
/// (what the safety field needs per link: the closest point moves with J_point).
template <typename Scalar>
void BM_rlfd_fk_capsule_jacobians(benchmark::State& state) {
  using Chain = rlfd::SerialChain<Model, Scalar>;
  const Chain chain;
  typename Chain::Data data;
  std::array<typename Chain::LinearJacobian, Chain::num_capsules> J;
  const auto qs = configurations<Scalar>();
  std::size_t i = 0;
  for (auto _ : state) {
    chain.forward_kinematics(qs[i++ % kConfigs], data);
    for (int c = 0; c < Chain::num_capsules; ++c) {
      typename Chain::Vector3 a, b;
      chain.capsule_segment(data, c, a, b);
      chain.point_jacobian(data, chain.capsule_frame(c), b, J[static_cast<std::size_t>(c)]);
    }
    benchmark::DoNotOptimize(J);
    benchmark::DoNotOptimize(data);
  }
}

void BM_rlfd_dynamic_fk_capsule_jacobians(benchmark::State& state) {
  rlfd::DynamicChainSpec spec;
  spec.dh.assign(Model::dh.begin(), Model::dh.end());
  spec.base = Model::base;
  spec.tool = Model::tool;
  spec.capsules.assign(Model::capsules.begin(), Model::capsules.end());
  const rlfd::DynamicSerialChain<double> chain(spec);
  auto data = chain.make_data();
  std::vector<Eigen::Matrix<double, 3, Eigen::Dynamic>> J(8, Eigen::Matrix<double, 3, Eigen::Dynamic>(3, 7));
  std::vector<Eigen::VectorXd> qs;
  for (const auto& q : configurations<double>()) qs.emplace_back(q);
  std::size_t i = 0;
  for (auto _ : state) {
    chain.forward_kinematics(qs[i++ % kConfigs], data);
    for (int c = 0; c < chain.num_capsules(); ++c) {
      Eigen::Vector3d a, b;
      chain.capsule_segment(data, c, a, b);
      chain.point_jacobian(data, chain.capsule_frame(c), b, J[static_cast<std::size_t>(c)]);
    }
    benchmark::DoNotOptimize(J.data());
    benchmark::DoNotOptimize(data);
  }
}

BENCHMARK_TEMPLATE(BM_rlfd_fk, double);
BENCHMARK_TEMPLATE(BM_rlfd_fk_tool_jacobian, double);
BENCHMARK_TEMPLATE(BM_rlfd_fk_capsule_jacobians, double);
BENCHMARK_TEMPLATE(BM_rlfd_fk_tool_jacobian, float);
BENCHMARK_TEMPLATE(BM_rlfd_fk_capsule_jacobians, float);
BENCHMARK(BM_rlfd_dynamic_fk_capsule_jacobians);

#ifdef RLFD_HAVE_KDL

KDL::Chain kdl_yumi() { return rlfd_bench::kdl_chain<Model>(); }

std::vector<KDL::JntArray> kdl_configurations() {
  std::vector<KDL::JntArray> out;
  for (const auto& q : configurations<double>()) {
    KDL::JntArray a(7);
    for (int i = 0; i < 7; ++i) a(static_cast<unsigned>(i)) = q(i);
    out.push_back(a);
  }
  return out;
}

/// Sanity check once: KDL and rlfd agree on this chain (else the comparison is meaningless).
void check_kdl_agrees() {
  static bool done = false;
  if (done) return;
  done = true;
  const KDL::Chain chain = kdl_yumi();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  const rlfd::SerialChain<Model> ours;
  rlfd::SerialChain<Model>::Data data;
  rlfd::SerialChain<Model>::Jacobian J;
  const auto qs = configurations<double>();
  const auto kq = kdl_configurations();
  double worst = 0.0;
  for (std::size_t i = 0; i < qs.size(); ++i) {
    KDL::Frame f;
    KDL::Jacobian kj(7);
    fk.JntToCart(kq[i], f);
    jac.JntToJac(kq[i], kj);
    ours.forward_kinematics(qs[i], data);
    ours.tool_jacobian(data, J);
    for (int r = 0; r < 3; ++r) {
      worst = std::max(worst, std::abs(f.p(r) - data.p_tool(r)));
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(f.M(r, c) - data.R_tool(r, c)));
    }
    for (int r = 0; r < 6; ++r)
      for (int c = 0; c < 7; ++c)
        worst = std::max(worst, std::abs(kj(static_cast<unsigned>(r), static_cast<unsigned>(c)) - J(r, c)));
  }
  if (worst > 1e-12) {
    std::fprintf(stderr, "KDL and rlfd disagree on the YuMi chain by %g\n", worst);
    std::exit(1);
  }
}

void BM_kdl_fk_tool_jacobian(benchmark::State& state) {
  check_kdl_agrees();
  const KDL::Chain chain = kdl_yumi();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  const auto qs = kdl_configurations();
  KDL::Frame f;
  KDL::Jacobian J(7);
  std::size_t i = 0;
  for (auto _ : state) {
    const KDL::JntArray& q = qs[i++ % kConfigs];
    fk.JntToCart(q, f);
    jac.JntToJac(q, J);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(J.data);
  }
}

/// KDL's way to the same outputs as BM_rlfd_fk_capsule_jacobians: all frames in one FK pass, then
/// for each capsule the Jacobian of its frame, moved to the capsule end point (changeRefPoint).
void BM_kdl_fk_capsule_jacobians(benchmark::State& state) {
  check_kdl_agrees();
  const KDL::Chain chain = kdl_yumi();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  const auto qs = kdl_configurations();
  std::vector<KDL::Frame> frames(chain.getNrOfSegments());
  std::vector<KDL::Jacobian> J(8, KDL::Jacobian(7));
  std::size_t i = 0;
  for (auto _ : state) {
    const KDL::JntArray& q = qs[i++ % kConfigs];
    fk.JntToCart(q, frames);
    for (std::size_t c = 0; c < 8; ++c) {
      const rlfd::CapsuleSpec& cap = Model::capsules[c];
      const KDL::Frame& F = frames[static_cast<std::size_t>(cap.frame)];  // end of segment `frame`
      const KDL::Vector b = F * KDL::Vector(cap.p1[0], cap.p1[1], cap.p1[2]);
      jac.JntToJac(q, J[c], cap.frame + 1);
      J[c].changeRefPoint(b - F.p);
    }
    benchmark::DoNotOptimize(frames.data());
    benchmark::DoNotOptimize(J.data());
  }
}

BENCHMARK(BM_kdl_fk_tool_jacobian);
BENCHMARK(BM_kdl_fk_capsule_jacobians);

#endif  // RLFD_HAVE_KDL

}  // namespace
