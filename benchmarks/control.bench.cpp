// The whole control cycle of the reactive controller on the YuMi left arm: a TP-GMM with K = 10
// components and P = 3 frames learned from demonstrations, the arm's 8 capsules, 1 / 8 / 64 moving
// obstacles; update_frames + step (frames moving every cycle) and step alone (frames still); float
// and double; a jitter run of 10^5 consecutive cycles (median, 99.9th percentile, maximum). The
// yardstick in the same binary is Orocos KDL's FK + tool Jacobian of the same arm
// (BM_reference_kdl_fk_tool_jacobian); docs/benchmarks.md reports each figure as a ratio to it and
// as a share of the paper's 30 ms control budget.
//
//   rlfd_bench_control --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include "rlfd/control/reactive_controller.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/robot/yumi.hpp"

#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#ifdef RLFD_HAVE_KDL
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include "kdl_yumi.hpp"
#endif

namespace {

using Arm = rlfd::YumiLeftArm;
using Vec7 = Eigen::Matrix<double, 7, 1>;
constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kPaperBudgetUs = 30000.0;  // the paper's control period, 30 ms

Vec7 degrees(double a, double b, double c, double d, double e, double f, double g) {
  return (Vec7() << a, b, c, d, e, f, g).finished() * kDeg;
}

/// Six demonstrations of a reach of the YuMi's TCP between two joint configurations that vary per
/// demonstration; frames: the base, a "can" frame at the start pose and a "bucket" frame at the end
/// pose. The TP-GMM (K = 10, P = 3) fitted to them by EM with time-bin initialisation.
const rlfd::TaskParameterizedGmm<double>& learned_model() {
  static const rlfd::TaskParameterizedGmm<double> model = [] {
    rlfd::SerialChain<Arm> chain;
    rlfd::SerialChain<Arm>::Data d;
    std::mt19937 rng(17);
    std::normal_distribution<double> n(0.0, 1.0);
    const int demos = 6, samples = 200;
    std::vector<Eigen::MatrixXd> fd(3, Eigen::MatrixXd(8, demos * samples));
    for (int k = 0; k < demos; ++k) {
      Vec7 qa = degrees(0, -130, 135, 30, 0, 40, 0), qb = degrees(-25, -95, 110, 5, 35, 55, 20);
      for (int i = 0; i < 7; ++i) {
        qa(i) += 5 * kDeg * n(rng);
        qb(i) += 5 * kDeg * n(rng);
      }
      chain.forward_kinematics(qa, d);
      const auto can = rlfd::TaskFrame<double, 8>::from_pose(d.p_tool, rlfd::rotation_to_quat(d.R_tool));
      chain.forward_kinematics(qb, d);
      const auto bucket = rlfd::TaskFrame<double, 8>::from_pose(d.p_tool, rlfd::rotation_to_quat(d.R_tool));
      const rlfd::TaskFrame<double, 8> frames[3] = {rlfd::TaskFrame<double, 8>(), can, bucket};
      Eigen::Vector4d q_prev(1, 0, 0, 0);
      for (int s = 0; s < samples; ++s) {
        const double t = s / double(samples - 1);
        const double phase = t * t * (3 - 2 * t);  // smooth start and stop
        chain.forward_kinematics(Vec7(qa + phase * (qb - qa)), d);
        Eigen::Matrix<double, 8, 1> x;
        x(0) = t;
        x.segment<3>(1) = d.p_tool;
        Eigen::Vector4d q = rlfd::rotation_to_quat(d.R_tool);
        if (q.dot(q_prev) < 0) q = -q;
        q_prev = q;
        x.tail<4>() = q;
        for (int p = 0; p < 3; ++p) {
          Eigen::Matrix<double, 8, 1> local = frames[p].to_local(x);
          if (p > 0 && local(4) < 0) local.tail<4>() = -local.tail<4>();
          fd[static_cast<std::size_t>(p)].col(k * samples + s) = local;
        }
      }
    }
    rlfd::EmOptions<double> o;
    o.init = rlfd::EmInit::kTimeBins;
    o.regularization = 1e-6;
    return rlfd::fit_tpgmm(fd, 10, o).model;
  }();
  return model;
}

template <typename S>
std::vector<rlfd::Obstacle<S>> obstacles(int n, std::mt19937& rng) {
  // Spheres of 2–6 cm in the arm's workspace, moving at up to 0.5 m/s.
  std::uniform_real_distribution<double> x(0.15, 0.6), y(-0.1, 0.5), z(0.0, 0.6), r(0.02, 0.06), v(-0.5, 0.5);
  std::vector<rlfd::Obstacle<S>> out(static_cast<std::size_t>(n));
  for (auto& o : out) {
    o.center = Eigen::Matrix<S, 3, 1>(S(x(rng)), S(y(rng)), S(z(rng)));
    o.radius = S(r(rng));
    o.velocity = Eigen::Matrix<S, 3, 1>(S(v(rng)), S(v(rng)), S(v(rng)));
  }
  return out;
}

/// A running scene: the obstacles move on, bouncing off the workspace box; the can and bucket frames
/// wobble (as a tracked object does); the model time runs from 0 to 1 and back.
template <typename S>
struct Scene {
  using Controller = rlfd::ReactiveController<Arm, S>;
  std::vector<rlfd::Obstacle<S>> obs;
  std::vector<typename Controller::Frame> frames;
  rlfd::TaskFrame<double, 8> can0, bucket0;
  typename Controller::JointVector q;
  double t = 0, dir = 1, clock = 0;

  explicit Scene(int n) {
    std::mt19937 rng(99);
    obs = obstacles<S>(n, rng);
    rlfd::SerialChain<Arm> chain;
    rlfd::SerialChain<Arm>::Data d;
    chain.forward_kinematics(degrees(0, -130, 135, 30, 0, 40, 0), d);
    can0 = rlfd::TaskFrame<double, 8>::from_pose(d.p_tool, rlfd::rotation_to_quat(d.R_tool));
    chain.forward_kinematics(degrees(-25, -95, 110, 5, 35, 55, 20), d);
    bucket0 = rlfd::TaskFrame<double, 8>::from_pose(d.p_tool, rlfd::rotation_to_quat(d.R_tool));
    frames.assign(3, typename Controller::Frame());
    set_frames(0.0);
    q = degrees(0, -130, 135, 30, 0, 40, 0).cast<S>();
  }
  void set_frames(double s) {
    const Eigen::Vector3d wobble(0.02 * std::sin(7 * s), 0.02 * std::cos(5 * s), 0.01 * std::sin(3 * s));
    set(1, can0, wobble, Eigen::Vector3d(0, 0, 0.1 * std::sin(2 * s)));
    set(2, bucket0, -wobble, Eigen::Vector3d(0.05 * std::cos(4 * s), 0, 0));
  }
  /// frames[p] = frame0 moved by `shift` and turned by exp(turn) about its origin.
  void set(int p, const rlfd::TaskFrame<double, 8>& frame0, const Eigen::Vector3d& shift, const Eigen::Vector3d& turn) {
    const Eigen::Vector4d q0 = rlfd::rotation_to_quat(frame0.A.block<3, 3>(1, 1));
    auto& out = frames[static_cast<std::size_t>(p)];
    const Eigen::Vector3d position = frame0.b.segment<3>(1) + shift;
    const auto turned = rlfd::TaskFrame<double, 8>::from_pose(position, rlfd::quat_multiply(rlfd::quat_exp(turn), q0));
    out.A = turned.A.cast<S>();
    out.b = turned.b.cast<S>();
  }
  /// The tracked poses of the can and the bucket for kPoseRing consecutive cycles, as a camera
  /// pipeline delivers them (position and unit quaternion), precomputed so that the timed cycle holds
  /// only what a controller does with them: TaskFrame::from_pose for each, update_frames, step.
  static constexpr int kPoseRing = 4096;
  std::vector<Eigen::Matrix<S, 3, 1>> ring_position;
  std::vector<Eigen::Matrix<S, 4, 1>> ring_orientation;
  std::size_t ring_index = 0;
  void record_pose_ring(double dt) {
    ring_position.clear();
    ring_orientation.clear();
    for (int i = 0; i < kPoseRing; ++i) {
      set_frames(i * dt);
      for (int p = 1; p < 3; ++p) {
        const auto& f = frames[static_cast<std::size_t>(p)];
        ring_position.push_back(f.b.template segment<3>(1));
        ring_orientation.push_back(f.A.template block<4, 1>(4, 4));  // L(q) e_0 = q
      }
    }
    set_frames(0.0);
  }
  /// The frames of the next cycle from the pose ring.
  void next_frames_from_poses() {
    const std::size_t i = ring_index++ % kPoseRing;
    for (std::size_t p = 1; p < 3; ++p)
      frames[p] = rlfd::TaskFrame<S, 8>::from_pose(ring_position[2 * i + p - 1], ring_orientation[2 * i + p - 1]);
  }
  void advance(double dt) {
    clock += dt;
    t += dir * dt / 4.0;  // the task takes 4 s
    if (t > 1) dir = -1;
    if (t < 0) dir = 1;
    for (auto& o : obs) {
      o.center += o.velocity * S(dt);
      for (int k = 0; k < 3; ++k) {
        const double lo = k == 0 ? 0.15 : k == 1 ? -0.1 : 0.0, hi = k == 0 ? 0.6 : k == 1 ? 0.5 : 0.6;
        if ((o.center(k) < S(lo) && o.velocity(k) < S(0)) || (o.center(k) > S(hi) && o.velocity(k) > S(0)))
          o.velocity(k) = -o.velocity(k);
      }
    }
  }
};

template <typename S>
rlfd::ReactiveController<Arm, S> make_controller(bool skip = false) {
  rlfd::ReactiveControllerSettings<S> s;
  s.obstacle_capacity = 64;
  s.skip_negligible_components = skip;
  return rlfd::ReactiveController<Arm, S>(learned_model(), s);
}

/// One cycle: (update_frames when moving) + step, the joints integrated so the arm keeps moving.
/// skip_products 1 turns on skip_negligible_components (off by default: every component's product on
/// every frame change, the full Eq. 4).
template <typename S>
void BM_controller_step(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool moving = state.range(1) != 0;
  auto controller = make_controller<S>(state.range(2) != 0);
  Scene<S> scene(n);
  controller.update_frames(scene.frames);
  const double dt = 0.001;
  scene.record_pose_ring(dt);
  long stops = 0, variant = 0, formed = 0;
  for (auto _ : state) {
    if (moving) {
      scene.next_frames_from_poses();
      controller.update_frames(scene.frames);
    }
    const auto& cmd = controller.step(S(scene.t), scene.q, scene.obs.data(), n, S(dt));
    scene.q += cmd.qdot * S(dt);
    stops += cmd.mode == rlfd::ControlMode::kStop;
    variant += cmd.mode == rlfd::ControlMode::kVariant;
    formed += controller.tp_gmr().components_formed();
    benchmark::DoNotOptimize(cmd.qdot.data());
    scene.advance(dt);
  }
  state.counters["products_formed"] = static_cast<double>(formed) / static_cast<double>(state.iterations());
  state.counters["share_of_30ms"] = benchmark::Counter(1e-6 / kPaperBudgetUs * static_cast<double>(state.iterations()),
                                                       benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["stop_cycles"] = static_cast<double>(stops) / static_cast<double>(state.iterations());
  state.counters["variant_cycles"] = static_cast<double>(variant) / static_cast<double>(state.iterations());
}
BENCHMARK_TEMPLATE(BM_controller_step, double)
    ->ArgNames({"obstacles", "moving_frames", "skip_products"})
    ->ArgsProduct({{1, 8, 64}, {1, 0}, {0}})
    ->Args({8, 1, 1});
BENCHMARK_TEMPLATE(BM_controller_step, float)
    ->ArgNames({"obstacles", "moving_frames", "skip_products"})
    ->ArgsProduct({{1, 8, 64}, {1, 0}, {0}})
    ->Args({8, 1, 1});

/// Counters of per-cycle times [µs]: median, 99th and 99.9th percentiles, maximum, p99.9 / median, and the
/// share of cycles slower than 3× the median.
void report_cycle_times(benchmark::State& state, std::vector<double> us) {
  std::sort(us.begin(), us.end());
  const auto at = [&](double quantile) {
    return us[static_cast<std::size_t>(quantile * static_cast<double>(us.size()))];
  };
  const double median = us[us.size() / 2];
  state.counters["median_us"] = median;
  state.counters["p99_us"] = at(0.99);
  state.counters["p999_us"] = at(0.999);
  state.counters["max_us"] = us.back();
  state.counters["p999_over_median"] = at(0.999) / median;
  const auto slow = std::upper_bound(us.begin(), us.end(), 3 * median);
  state.counters["share_over_3x_median"] = static_cast<double>(us.end() - slow) / static_cast<double>(us.size());
}

/// 10^5 consecutive cycles of the moving scene (frames moving, 8 obstacles), each timed with
/// steady_clock: median, 99.9th percentile and maximum [µs] as counters (the benchmark's own time is
/// the whole run).
template <typename S>
void BM_controller_jitter(benchmark::State& state) {
  constexpr int kCycles = 100000;
  std::vector<double> us(kCycles);
  for (auto _ : state) {
    auto controller = make_controller<S>();
    Scene<S> scene(8);
    scene.record_pose_ring(0.001);
    for (int i = 0; i < kCycles; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      scene.next_frames_from_poses();
      controller.update_frames(scene.frames);
      const auto& cmd = controller.step(S(scene.t), scene.q, scene.obs.data(), 8, S(0.001));
      benchmark::DoNotOptimize(cmd.qdot.data());
      const auto t1 = std::chrono::steady_clock::now();
      us[static_cast<std::size_t>(i)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
      scene.q += cmd.qdot * S(0.001);
      scene.advance(0.001);
    }
  }
  report_cycle_times(state, us);
}
BENCHMARK_TEMPLATE(BM_controller_jitter, double)->Iterations(1)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_controller_jitter, float)->Iterations(1)->Unit(benchmark::kMillisecond);

/// The machine's own jitter, the floor for BM_controller_jitter: 10^5 cycles timed the same way, each
/// doing exactly the same work (the controller reset, the frames switched between two fixed sets so that
/// the product is formed every cycle, the same q and obstacles). Whatever spreads these timings is not the
/// controller's work: timer interrupts, the hypervisor, cache and frequency effects.
template <typename S>
void BM_reference_jitter_constant_work(benchmark::State& state) {
  constexpr int kCycles = 100000;
  std::vector<double> us(kCycles);
  for (auto _ : state) {
    auto controller = make_controller<S>();
    Scene<S> scene(8);
    scene.record_pose_ring(0.001);
    std::vector<typename Scene<S>::Controller::Frame> frames[2];
    for (auto& f : frames) {
      scene.next_frames_from_poses();
      f = scene.frames;
    }
    for (int i = 0; i < kCycles; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      controller.reset();
      controller.update_frames(frames[i % 2]);
      const auto& cmd = controller.step(S(0.5), scene.q, scene.obs.data(), 8, S(0.001));
      benchmark::DoNotOptimize(cmd.qdot.data());
      const auto t1 = std::chrono::steady_clock::now();
      us[static_cast<std::size_t>(i)] = std::chrono::duration<double, std::micro>(t1 - t0).count();
    }
  }
  report_cycle_times(state, us);
}
BENCHMARK_TEMPLATE(BM_reference_jitter_constant_work, double)->Iterations(1)->Unit(benchmark::kMillisecond);

#ifdef RLFD_HAVE_KDL
/// The yardstick: Orocos KDL's FK + tool Jacobian of the same YuMi arm.
void BM_reference_kdl_fk_tool_jacobian(benchmark::State& state) {
  const KDL::Chain chain = rlfd_bench::kdl_chain<Arm>();
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  std::mt19937 rng(5);
  std::vector<KDL::JntArray> qs;
  for (int k = 0; k < 64; ++k) {
    KDL::JntArray a(7);
    for (unsigned i = 0; i < 7; ++i) {
      std::uniform_real_distribution<double> u(Arm::q_min[i], Arm::q_max[i]);
      a(i) = u(rng);
    }
    qs.push_back(a);
  }
  KDL::Frame f;
  KDL::Jacobian J(7);
  std::size_t i = 0;
  for (auto _ : state) {
    const KDL::JntArray& q = qs[i++ % qs.size()];
    fk.JntToCart(q, f);
    jac.JntToJac(q, J);
    benchmark::DoNotOptimize(f);
    benchmark::DoNotOptimize(J.data);
  }
}
BENCHMARK(BM_reference_kdl_fk_tool_jacobian);
#endif

}  // namespace

namespace {

/// Where a still-frame cycle goes (double, 8 obstacles, the same scene): 0 = GMR at t with derivative
/// (product cached), 1 = FK + frame velocities + tool Jacobian, 2 = whole-arm ESF (kinematics given),
/// 3 = DLS factor + Eq. (15) solve, 4 = new frames and the product of Gaussians (Eq. 4) with the GMR
/// refresh, 5 = the new frames alone (the scene's frame poses and set_frame), 6 = the scene's frame poses.
void BM_controller_parts(benchmark::State& state) {
  const int part = static_cast<int>(state.range(0));
  rlfd::TpReproductionOptions<double> ro;
  ro.gmr.quaternion_output = 3;
  ro.orthogonal_frames = true;
  rlfd::TpGmr<double, 8, 1, 7> gmr(learned_model(), {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = gmr.make_workspace();
  rlfd::SerialChain<Arm> chain;
  rlfd::SerialChain<Arm>::Data data;
  rlfd::SerialChain<Arm>::Jacobian J;
  rlfd::AvoidanceParams<double> ap;
  ap.rho0 = 0.3;
  ap.esf_min_horizon = 0.3;
  rlfd::WholeArmAvoidance<Arm> avoidance(ap, 64);
  rlfd::DlsSolver<double, 7> dls;
  rlfd::ClikParams<double> cp;
  Scene<double> scene(8);
  for (int p = 0; p < 3; ++p) gmr.set_frame(p, scene.frames[static_cast<std::size_t>(p)]);
  Eigen::Matrix<double, 7, 1> mean, dmean;
  Eigen::Matrix<double, 7, 7> cov;
  Eigen::Matrix<double, 1, 1> t;
  const Vec7 qdot = Vec7::Constant(0.1);
  chain.forward_kinematics(scene.q, data);
  chain.frame_velocities(qdot, data);
  chain.tool_jacobian(data, J);
  Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Constant(0.01);
  for (auto _ : state) {
    switch (part) {
      case 0:
        t(0) = scene.t;
        benchmark::DoNotOptimize(gmr.predict(t, mean, cov, dmean, ws));
        break;
      case 1:
        chain.forward_kinematics(scene.q, data);
        chain.frame_velocities(qdot, data);
        chain.tool_jacobian(data, J);
        benchmark::DoNotOptimize(J.data());
        break;
      case 2: benchmark::DoNotOptimize(avoidance.evaluate(chain, data, scene.obs.data(), 8)); break;
      case 3: {
        dls.factor(J, cp);
        const Vec7 q = dls.command(v, qdot, 0.5);
        benchmark::DoNotOptimize(q.data());
        break;
      }
      case 4:
        scene.set_frames(scene.clock);
        for (int p = 0; p < 3; ++p) gmr.set_frame(p, scene.frames[static_cast<std::size_t>(p)]);
        benchmark::DoNotOptimize(gmr.update());
        break;
      case 5:
        scene.set_frames(scene.clock);
        for (int p = 0; p < 3; ++p)
          benchmark::DoNotOptimize(gmr.set_frame(p, scene.frames[static_cast<std::size_t>(p)]));
        break;
      default:
        scene.set_frames(scene.clock);
        benchmark::DoNotOptimize(scene.frames[1].A.data());
        break;
    }
    scene.advance(0.001);
  }
}
BENCHMARK(BM_controller_parts)->ArgName("part")->DenseRange(0, 6);

}  // namespace
