// rlfd_pick_and_pour: the paper's pick-and-pour experiment on the YuMi left arm, end to end.
// Scripted human-like demonstrations → DTW with learned weights → TP-GMM with K by BIC → the reactive
// controller in a kinematic closed loop (q ← q + q̇·dt) among moving obstacles, in five randomised
// scenarios, for the paper's controller and two baselines. Prints a summary as `name value` lines and
// writes the demonstrations, the model, the trials and the control cycles into --out (docs/pick-and-pour.md).

#include "runner.hpp"
#ifdef RLFD_PICK_AND_POUR_MUJOCO
#include "mujoco_plant.hpp"
#endif

#include "rlfd/io/csv.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace pp = pick_and_pour;
namespace fs = std::filesystem;

namespace {

using pp::Options;

constexpr const char* kUsage = R"(usage: rlfd_pick_and_pour [options]

The pick-and-pour experiment on the YuMi left arm: 12 scripted demonstrations, DTW with learned weights,
TP-GMM with K by BIC, then closed-loop trials of the reactive controller among moving obstacles.

  --scenario NAME|all      generalisation, moving-bucket, null-space, crossing, crowd, a comma list, or all (default all)
  --trials N               trials per scenario (default 20)
  --first-trial I          number the trials from I (default 0): --first-trial 57 --trials 1 reruns trial 57 alone
  --seed S                 seed of the demonstrations and of every trial (default 1)
  --controller NAME|all    paper, clik-only, no-avoidance, a comma list, or all (default all)
  --out DIR                output folder (default pick_and_pour_out)
  --cycles all|none|N      cycles.csv: every cycle, none, or every N-th cycle (default all)
  --dt SECONDS             control period (default 0.001; the paper's is 0.03)
  --max-delay SECONDS      a trial may run this much longer while the task clock waits (default 5)
  --jobs N                 trials run in parallel (default: one per core)
  --demos N                demonstrations (default 12)
  --sim kinematic|mujoco   the closed loop: q <- q + qdot*dt (default), or MuJoCo's dynamics with the YuMi's
                           meshes, contacts and a can of water (built where MuJoCo is found)
  --urdf FILE              --sim mujoco: the robot to load (default: the project's copy of yumi_mujoco.urdf)
success criteria (docs/pick-and-pour.md):
  --grasp-tol M            TCP to the grasp pose at the grasp time (default 0.01)
  --grasp-angle-tol DEG    orientation to the grasp orientation (default 10)
  --tilt-tol DEG           largest tilt of the carried can away from the bucket (default 30)
  --pour-tilt DEG          a tilt this large pours (default 60)
  --pour-radius M          the mouth is over the bucket within this horizontal distance of its axis (default 0.07)
  --clearance-tol M        the clearance must stay above this (default 0)
controller (the paper's k table rho0 = 0.3 m, rho1 = 0.2 m, lambda = 1; the defaults below go beyond the paper:
  --on-contact stop --recovery-time 0 --orientation relax --clock trial --limit-margin 0
  --max-acceleration off --max-correction-speed off is the paper's controller as published, --alpha 0.03
  is the library's default):
  --on-contact evade|stop  ESF_min <= 0: k = 0 and evade (default), or the paper's protective stop
  --recovery-time S        k's ramp back to 1 (default 0.02)
  --orientation keep|relax the variant CLIK keeps the orientation rows at 1 so the carried can stays upright
                           while the arm evades (default), or relaxes every task row by k (the paper)
  --clock task|trial       the model time: the task clock, which slows and stops while k falls and resumes
                           smoothly (default), or the trial's time as in the paper
  --clock-resume-time S    the task clock's ramp from stopped to full rate (default 1)
  --limit-margin DEG       within this of a joint limit, push the joint away in the null space of the task
                           (default 20; 0: off)
  --limit-gain X           that push at the limit [rad/s] (default 20)
  --saturate-limits on|off the controller solves the task again without a joint its position limit stops
                           (saturation in the null space; default off)
  --alpha S                the ESF's velocity gain, Eq. (7) (default 0.06; the paper's 0.03)
  --eta X                  eta of Eq. (12) (default 50)
  --max-acceleration A|off no joint's commanded velocity changes faster than A [rad/s^2] (default 40)
  --max-correction-speed V|off
                           the CLIK's position correction K_e e is at most V [m/s] (default 0.5)
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parse_number(const std::string& flag, const std::string& text) {
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v))
    throw UsageError(flag + ": expected a number, got '" + text + "'");
  return v;
}

long parse_integer(const std::string& flag, const std::string& text) {
  long v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr != text.data() + text.size())
    throw UsageError(flag + ": expected a whole number, got '" + text + "'");
  return v;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (i + 1 >= argc) throw UsageError(flag + ": needs a value (see --help)");
    const std::string v = argv[++i];
    if (flag == "--scenario") {
      o.scenarios.clear();
      for (const auto& name : split(v)) {
        if (name == "all") {
          o.scenarios = pp::all_scenarios();
          break;
        }
        bool found = false;
        for (auto k : pp::all_scenarios())
          if (name == pp::to_string(k)) {
            o.scenarios.push_back(k);
            found = true;
          }
        if (!found)
          throw UsageError("--scenario: unknown scenario '" + name +
                           "' (generalisation, moving-bucket, null-space, crossing, crowd, all)");
      }
    } else if (flag == "--controller") {
      o.controllers.clear();
      for (const auto& name : split(v)) {
        if (name == "all") {
          o.controllers = pp::all_controllers();
          break;
        }
        bool found = false;
        for (auto c : pp::all_controllers())
          if (name == rlfd::to_string(c)) {
            o.controllers.push_back(c);
            found = true;
          }
        if (!found)
          throw UsageError("--controller: unknown controller '" + name + "' (paper, clik-only, no-avoidance, all)");
      }
    } else if (flag == "--trials") {
      o.trials = static_cast<int>(parse_integer(flag, v));
      if (o.trials < 1) throw UsageError("--trials must be >= 1");
    } else if (flag == "--first-trial") {
      o.first_trial = static_cast<int>(parse_integer(flag, v));
      if (o.first_trial < 0) throw UsageError("--first-trial must be >= 0");
    } else if (flag == "--seed") {
      const long s = parse_integer(flag, v);
      if (s < 0) throw UsageError("--seed must be >= 0");
      o.seed = static_cast<std::uint64_t>(s);
    } else if (flag == "--out") {
      o.out = v;
    } else if (flag == "--cycles") {
      if (v == "all")
        o.cycles_every = 1;
      else if (v == "none")
        o.cycles_every = 0;
      else {
        o.cycles_every = parse_integer(flag, v);
        if (o.cycles_every < 1) throw UsageError("--cycles: all, none or a whole number >= 1, got '" + v + "'");
      }
    } else if (flag == "--dt") {
      o.dt = parse_number(flag, v);
      if (!(o.dt > 0 && o.dt <= 0.1)) throw UsageError("--dt must be in (0, 0.1] seconds");
    } else if (flag == "--jobs") {
      o.jobs = static_cast<int>(parse_integer(flag, v));
      if (o.jobs < 1) throw UsageError("--jobs must be >= 1");
    } else if (flag == "--demos") {
      o.demos = static_cast<int>(parse_integer(flag, v));
      if (o.demos < 2) throw UsageError("--demos must be >= 2");
    } else if (flag == "--sim") {
      if (v != "kinematic" && v != "mujoco") throw UsageError("--sim: kinematic or mujoco, got '" + v + "'");
      o.mujoco = v == "mujoco";
#ifndef RLFD_PICK_AND_POUR_MUJOCO
      if (o.mujoco)
        throw UsageError(
            "--sim mujoco: this build has no MuJoCo (Debian: apt-get install libmujoco-dev, then configure again)");
#endif
    } else if (flag == "--urdf") {
      o.urdf = v;
    } else if (flag == "--grasp-tol") {
      o.tol.grasp_position = parse_number(flag, v);
    } else if (flag == "--grasp-angle-tol") {
      o.tol.grasp_angle = parse_number(flag, v) * pp::kDeg;
    } else if (flag == "--tilt-tol") {
      o.tol.tilt = parse_number(flag, v) * pp::kDeg;
    } else if (flag == "--pour-tilt") {
      o.tol.pour_tilt = parse_number(flag, v) * pp::kDeg;
    } else if (flag == "--pour-radius") {
      o.tol.pour_radius = parse_number(flag, v);
    } else if (flag == "--clearance-tol") {
      o.tol.clearance = parse_number(flag, v);
    } else if (flag == "--on-contact") {
      if (v != "stop" && v != "evade") throw UsageError("--on-contact: stop or evade, got '" + v + "'");
      o.controller.evade_on_contact = v == "evade";
    } else if (flag == "--recovery-time") {
      o.controller.recovery_time = parse_number(flag, v);

    } else if (flag == "--orientation") {
      if (v != "relax" && v != "keep") throw UsageError("--orientation: relax or keep, got '" + v + "'");
      o.controller.keep_orientation = v == "keep";
    } else if (flag == "--clock") {
      if (v != "task" && v != "trial") throw UsageError("--clock: task or trial, got '" + v + "'");
      o.controller.task_clock = v == "task";
    } else if (flag == "--clock-resume-time") {
      o.controller.clock_resume_time = parse_number(flag, v);
      if (!(o.controller.clock_resume_time >= 0)) throw UsageError("--clock-resume-time must be >= 0");

    } else if (flag == "--max-delay") {
      o.max_delay = parse_number(flag, v);
      if (!(o.max_delay >= 0)) throw UsageError("--max-delay must be >= 0");
    } else if (flag == "--limit-margin") {
      o.controller.joint_limit_margin = parse_number(flag, v) * pp::kDeg;
      if (!(o.controller.joint_limit_margin >= 0)) throw UsageError("--limit-margin must be >= 0");
    } else if (flag == "--saturate-limits") {
      if (v != "on" && v != "off") throw UsageError("--saturate-limits: on or off, got '" + v + "'");
      o.controller.saturate_joint_limits = v == "on";
    } else if (flag == "--limit-gain") {
      o.controller.joint_limit_gain = parse_number(flag, v);
    } else if (flag == "--alpha") {
      o.controller.alpha = parse_number(flag, v);
    } else if (flag == "--eta") {
      o.controller.eta = parse_number(flag, v);
    } else if (flag == "--max-acceleration") {
      o.controller.joint_acceleration_limit = v == "off" ? HUGE_VAL : parse_number(flag, v);
      if (!(o.controller.joint_acceleration_limit > 0)) throw UsageError("--max-acceleration must be > 0 or off");
    } else if (flag == "--max-correction-speed") {
      o.controller.max_correction_speed = v == "off" ? HUGE_VAL : parse_number(flag, v);
      if (!(o.controller.max_correction_speed > 0)) throw UsageError("--max-correction-speed must be > 0 or off");
    } else {
      throw UsageError("unknown option '" + flag + "' (see --help)");
    }
  }
  if (o.jobs == 0) o.jobs = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  try {
    opt = parse(argc, argv);
  } catch (const UsageError& e) {
    std::cerr << "rlfd_pick_and_pour: " << e.what() << "\n";
    return 2;
  }
  try {
    using clock = std::chrono::steady_clock;
    const auto t_start = clock::now();
#ifdef RLFD_PICK_AND_POUR_MUJOCO
    if (opt.mujoco) {
      if (opt.urdf.empty()) opt.urdf = pp::default_yumi_urdf();
      const pp::MujocoPlant check(opt.urdf);  // bad scene files are refused before the learning
    }
#endif
    fs::create_directories(opt.out);
    for (const char* sub : {"demos", "aligned_equal", "aligned_learned", "gmr", "sim"})
      fs::create_directories(fs::path(opt.out) / sub);
    const std::string out = opt.out;
    pp::Summary summary;

    const pp::Chain chain;
    const pp::Scene scene;
    const pp::PlacementRange range;
    const pp::Learned learned = pp::demonstrate_and_learn(opt, chain, scene, range, summary);
    if (opt.mujoco) summary.add("sim", "mujoco " + opt.urdf);
    std::cout << summary.text << std::flush;
    pp::Summary results;
    pp::run_trials_and_write(opt, chain, scene, range, learned, summary, results, t_start);
    std::cout << results.text << std::flush;
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "rlfd_pick_and_pour: " << e.what() << "\n";
    return 1;
  }
}
