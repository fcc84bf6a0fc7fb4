#pragma once
// The parts of rlfd_pick_and_pour that its translation units share: the options, the summary lines,
// small helpers, and the two stages (learn.cpp: the pipeline and its files; trials.cpp: the trials,
// their files and the summary). Split so that the stages compile in parallel.

#include "controller_settings.hpp"
#include "criteria.hpp"
#include "output.hpp"
#include "task.hpp"

#include "rlfd/io/csv.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <exception>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace pick_and_pour {
namespace pp = ::pick_and_pour;

/// The command line.
struct Options {
  std::vector<pp::ScenarioKind> scenarios = pp::all_scenarios();
  std::vector<rlfd::ControlPolicy> controllers = pp::all_controllers();
  int trials = 20;
  int first_trial = 0;  // trials are numbered first_trial, first_trial + 1, ...
  std::uint64_t seed = 1;
  std::string out = "pick_and_pour_out";
  long cycles_every = 1;  // 0: none
  double dt = 0.001;
  double max_delay = 5.0;
  int jobs = 0;
  int demos = 12;
  pp::Tolerances tol;
  pp::ControllerOptions controller;
  bool mujoco = false;  // --sim mujoco: the trials in MuJoCo (mujoco_simulation.hpp)
  std::string urdf;     // --urdf: the robot MuJoCo loads (default: the project's copy)
  pp::PhysicalTolerances physical;
};

/// `name value` lines, kept in order for stdout and summary.txt.
struct Summary {
  std::string text;
  void add(const std::string& name, double v) { text += name + " " + rlfd::format_number(v) + "\n"; }
  void add(const std::string& name, long v) { text += name + " " + std::to_string(v) + "\n"; }
  void add(const std::string& name, const std::string& v) { text += name + " " + v + "\n"; }
};

/// Runs fn(i) for i in [0, n) on `jobs` threads.
inline void parallel_for(int n, int jobs, const std::function<void(int)>& fn) {
  std::atomic<int> next{0};
  std::vector<std::thread> threads;
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (int i = next++; i < n; i = next++) {
      try {
        fn(i);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
      }
    }
  };
  for (int j = 1; j < std::min(jobs, n); ++j) threads.emplace_back(work);
  work();
  for (auto& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

inline std::string two_digits(std::size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "%02zu", i);
  return b;
}

inline double median_of(std::vector<float> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

inline double quantile_of(std::vector<float> v, double q) {
  if (v.empty()) return 0;
  const auto k = v.begin() + static_cast<std::ptrdiff_t>(
                                 std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size()))));
  std::nth_element(v.begin(), k, v.end());
  return *k;
}

inline void write_frames_file(const std::string& path, const pp::Scene& scene,
                              const std::vector<pp::Placement>& placements) {
  Eigen::MatrixXd rows(static_cast<Eigen::Index>(placements.size() * 3), 9);
  Eigen::Index r = 0;
  for (std::size_t d = 0; d < placements.size(); ++d) {
    const pp::Pose poses[3] = {pp::Pose{}, pp::object_pose(scene, placements[d].can),
                               pp::object_pose(scene, placements[d].bucket)};
    for (int f = 0; f < 3; ++f, ++r) {
      rows(r, 0) = static_cast<double>(d + 1);
      rows(r, 1) = f + 1;
      rows.block<1, 3>(r, 2) = poses[f].p.transpose();
      rows.block<1, 4>(r, 5) = poses[f].q.transpose();
    }
  }
  rlfd::write_csv(path, {"demo", "frame", "x", "y", "z", "qw", "qx", "qy", "qz"}, rows);
}

inline Eigen::MatrixXd transposed(const Eigen::MatrixXd& samples) { return samples.transpose(); }

/// What the learning stage hands to the trials.
struct Learned {
  rlfd::TaskParameterizedGmm<double> model;  ///< the learned TP-GMM
  DemoEvents events;                         ///< the task's events on the model's clock
  double duration = 0;                       ///< the model's time span [s]
  std::vector<std::string> gmr_sets;  ///< names of the GMR trajectories written (gmr/NAME.csv, gmr/frames_NAME.csv)
};

/// learn.cpp: the demonstrations and the pipeline on them; writes the demonstrations, the aligned
/// demonstrations, the weights, the BIC curve, the model and the GMR trajectories into opt.out and adds
/// what each stage chose to `summary`.
Learned demonstrate_and_learn(const Options& opt, const Chain& chain, const Scene& scene, const PlacementRange& range,
                              Summary& summary);

/// trials.cpp: every trial of every scenario for every controller; writes trials.csv, timing.csv,
/// cycles.csv, sim/, summary.txt and table.md, and adds the results to `results`.
void run_trials_and_write(const Options& opt, const Chain& chain, const Scene& scene, const PlacementRange& range,
                          const Learned& learned, const Summary& summary, Summary& results,
                          std::chrono::steady_clock::time_point t_start);

}  // namespace pick_and_pour
