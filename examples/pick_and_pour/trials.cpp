// rlfd_pick_and_pour, the trials: scenario scripts, closed-loop runs of every controller, their files
// and the summary.
#include "runner.hpp"

#include "controller_policy.hpp"
#include "criteria.hpp"
#include "demonstrator.hpp"
#include "scenarios.hpp"
#include "simulation.hpp"
#ifdef RLFD_PICK_AND_POUR_MUJOCO
#include "mujoco_trials.hpp"
#endif

#include "rlfd/io/csv.hpp"

#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace pick_and_pour {

void run_trials_and_write(const Options& opt, const Chain& chain, const Scene& scene, const PlacementRange& range,
                          const Learned& learned, const Summary& summary, Summary& results,
                          std::chrono::steady_clock::time_point t_start) {
  using clock = std::chrono::steady_clock;
  const std::string out = opt.out;
  const Learned& task = learned;
  const pp::JointVector q0 = pp::home_configuration(chain, scene);
  const pp::TaskTiming timing{task.events.grasp};
  pp::SimSettings sim;
  sim.dt = opt.dt;
  sim.max_delay = opt.max_delay;
  sim.tolerances = opt.tol;
  pp::ScenarioSettings scenario_settings;
  scenario_settings.range = range;
  auto nominal = [&](const pp::TrialSetup& t) {
    pp::TrialSetup still = t;
    still.objects.clear();
    pp::NominalRun run;
    pp::ControllerPolicy policy(task.model, scene, rlfd::ControlPolicy::kNoAvoidance, opt.controller);
    pp::run_trial(
        still, policy, chain, scene, q0, timing, sim, [](const pp::CycleRecord&) {}, &run);
    return run;
  };
  const auto t_setup = clock::now();
  std::vector<pp::TrialSetup> setups(opt.scenarios.size() * static_cast<std::size_t>(opt.trials));
  parallel_for(static_cast<int>(setups.size()), opt.jobs, [&](int i) {
    const auto s = static_cast<std::size_t>(i) / static_cast<std::size_t>(opt.trials);
    setups[static_cast<std::size_t>(i)] =
        pp::make_trial(opt.scenarios[s], opt.first_trial + i % opt.trials, opt.seed, chain, scene, task.events,
                       task.duration, scenario_settings, nominal);
  });
  const double setup_seconds = std::chrono::duration<double>(clock::now() - t_setup).count();
  int max_spheres = 0;
  for (const auto& s : setups) max_spheres = std::max(max_spheres, s.num_spheres());

  // Files for `rlfd simulate` (the first trial of each scenario; static frames only) and `rlfd reproduce`.
  {
    std::string sh =
        "#!/bin/sh\n# Runs the rlfd tool on this folder's files (RLFD=path/to/rlfd). rlfd simulate holds the frames "
        "still\n"
        "# and does not grasp the can, so it reproduces a trial up to the grasp, and the arm's part of it after.\n"
        "set -e\ncd \"$(dirname \"$0\")/..\"\nRLFD=${RLFD:-rlfd}\n";
    for (const auto& name : learned.gmr_sets)
      sh += "\"$RLFD\" reproduce pick_and_pour.model --frames gmr/frames_" + name +
            ".csv --steps 500 --out sim/reproduce_" + name + ".csv\n";
    std::string q0_text;
    for (int j = 0; j < 7; ++j) q0_text += (j ? "," : "") + rlfd::format_number(q0(j));
    for (std::size_t s = 0; s < opt.scenarios.size(); ++s) {
      const pp::TrialSetup& t = setups[s * static_cast<std::size_t>(opt.trials)];
      const std::string name = pp::to_string(t.scenario);
      write_frames_file(out + "/sim/frames_" + name + ".csv", scene, {t.placement});
      std::string args = "\"$RLFD\" simulate pick_and_pour.model --frames sim/frames_" + name + ".csv --q0 " + q0_text +
                         " --dt " + rlfd::format_number(opt.dt) + " --duration " + rlfd::format_number(t.duration);
      if (!t.objects.empty()) {
        std::vector<std::array<double, 6>> rows;
        int id = 0;
        for (const auto& obj : t.objects)
          for (int i = 0; i < obj.num_spheres(); ++i, ++id)
            for (std::size_t w = 0; w < obj.path.times.size(); ++w) {
              const pp::Vector3 c = obj.path.points[w] + obj.offsets[static_cast<std::size_t>(i)];
              rows.push_back({obj.path.times[w], static_cast<double>(id), c.x(), c.y(), c.z(),
                              obj.radii[static_cast<std::size_t>(i)]});
            }
        Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), 6);
        for (std::size_t r = 0; r < rows.size(); ++r)
          for (int c = 0; c < 6; ++c) m(static_cast<Eigen::Index>(r), c) = rows[r][static_cast<std::size_t>(c)];
        rlfd::write_csv(out + "/sim/obstacles_" + name + ".csv", {"t", "id", "x", "y", "z", "radius"}, m);
        args += " --obstacles sim/obstacles_" + name + ".csv";
      }
      if (t.bucket.moves())
        sh += "# " + name + ": the bucket moves in this trial; rlfd simulate keeps it at its start\n";
      for (auto c : opt.controllers)
        sh += args + " --controller " + rlfd::to_string(c) + " --out sim/simulate_" + name + "_" + rlfd::to_string(c) +
              ".csv\n";
    }
    pp::TextFile f(out + "/sim/commands.sh");
    f.write(sh);
    f.close();
  }

  // Tasks: every trial for every controller, in the order of the files.
  struct Task {
    std::size_t setup;
    rlfd::ControlPolicy controller;
  };
  std::vector<Task> tasks;
  for (std::size_t s = 0; s < opt.scenarios.size(); ++s)
    for (auto c : opt.controllers)
      for (int i = 0; i < opt.trials; ++i)
        tasks.push_back({s * static_cast<std::size_t>(opt.trials) + static_cast<std::size_t>(i), c});

  std::vector<std::string> trial_columns = {"scenario",        "controller",         "seed",
                                            "trial",           "inside_range",       "can_x",
                                            "can_y",           "bucket_x",           "bucket_y",
                                            "bucket_end_x",    "bucket_end_y",       "objects",
                                            "spheres",         "max_speed",          "success",
                                            "grasp_ok",        "upright_ok",         "pour_ok",
                                            "clearance_ok",    "grasp_error",        "grasp_angle_error_deg",
                                            "max_tilt_deg",    "max_spill_tilt_deg", "max_pour_tilt_deg",
                                            "pour_distance",   "min_clearance",      "first_contact_t",
                                            "min_esf",         "time_outside_tube",  "time_task",
                                            "time_null_space", "time_variant",       "time_stop",
                                            "failures",        "final_error",        "task_delay"};
  // --sim mujoco: the physical criteria (mujoco_simulation.hpp).
  if (opt.mujoco)
    for (const char* c : {"physical_success", "held", "max_slip", "spilled", "in_bucket", "contact_free",
                          "contact_cycles", "first_physical_contact_t", "min_mesh_clearance", "min_capsule_clearance",
                          "min_mesh_minus_capsule", "worst_mesh", "min_mpr_minus_capsule"})
      trial_columns.push_back(c);
  pp::TextFile trials_file(out + "/trials.csv");
  trials_file.write(pp::csv_header(trial_columns));
  pp::TextFile timing_file(out + "/timing.csv");
  timing_file.write(
      pp::csv_header({"scenario", "controller", "trial", "cycles", "step_time_median_us", "step_time_max_us"}));
  std::unique_ptr<pp::TextFile> cycles_file;
  if (opt.cycles_every > 0) {
    std::vector<std::string> cols = {"scenario", "controller", "trial", "t",        "q1",       "q2",      "q3",
                                     "q4",       "q5",         "q6",    "q7",       "x",        "y",       "z",
                                     "qw",       "qx",         "qy",    "qz",       "xn",       "yn",      "zn",
                                     "can_x",    "can_y",      "can_z", "bucket_x", "bucket_y", "bucket_z"};
    for (int i = 1; i <= max_spheres; ++i)
      for (const char* c : {"_x", "_y", "_z", "_r"}) cols.push_back("o" + std::to_string(i) + c);
    for (const char* c : {"mode", "k", "esf_min", "clearance", "t_model"}) cols.push_back(c);
    if (opt.mujoco)
      for (const char* c : {"capsule_clearance", "mesh_clearance", "water_in_can", "water_in_bucket", "water_outside",
                            "held", "slip", "contacts", "mesh_minus_capsule"})
        cols.push_back(c);
    cycles_file = std::make_unique<pp::TextFile>(out + "/cycles.csv");
    cycles_file->write(pp::csv_header(cols));
  }

  struct Done {
    pp::TrialResult result;
    std::string cycles;
    pp::PhysicalOutcome physics;  // --sim mujoco
    std::string worst_mesh;
  };
  // Per (scenario, controller): outcomes and step times, for the summary.
  struct Group {
    std::vector<pp::TrialOutcome> outcomes;
    std::vector<double> speeds;
    std::vector<double> min_esf;
    std::vector<double> delays;
    std::vector<float> step_us;
    long failures = 0;
    std::vector<pp::PhysicalOutcome> physics;  // --sim mujoco
  };
  std::map<std::pair<int, int>, Group> groups;
  const auto t_trials = clock::now();
  const int chunk = std::max(1, opt.jobs) * 4;
  for (std::size_t first = 0; first < tasks.size(); first += static_cast<std::size_t>(chunk)) {
    const std::size_t count = std::min(tasks.size() - first, static_cast<std::size_t>(chunk));
    std::vector<Done> done(count);
    parallel_for(static_cast<int>(count), opt.jobs, [&](int j) {
      const Task& tk = tasks[first + static_cast<std::size_t>(j)];
      const pp::TrialSetup& setup = setups[tk.setup];
#ifdef RLFD_PICK_AND_POUR_MUJOCO
      if (opt.mujoco) {
        const std::string name = std::string(pp::to_string(setup.scenario)) + "," + rlfd::to_string(tk.controller) +
                                 "," + std::to_string(setup.index);
        pp::MujocoTask m =
            pp::run_mujoco_task(opt, learned, chain, scene, q0, sim, setup, tk.controller, name, max_spheres);
        Done& md = done[static_cast<std::size_t>(j)];
        md.result = std::move(m.result);
        md.cycles = std::move(m.cycles);
        md.physics = m.physics;
        md.worst_mesh = std::move(m.worst_mesh);
        return;
      }
#endif
      pp::ControllerPolicy policy(task.model, scene, tk.controller, opt.controller);
      Done& d = done[static_cast<std::size_t>(j)];
      long cycle = 0;
      pp::CsvRow row;
      const std::string prefix = std::string(pp::to_string(setup.scenario)) + "," + rlfd::to_string(tk.controller) +
                                 "," + std::to_string(setup.index);
      d.result = pp::run_trial(setup, policy, chain, scene, q0, timing, sim, [&](const pp::CycleRecord& r) {
        if (opt.cycles_every == 0 || cycle++ % opt.cycles_every != 0) return;
        row.str(prefix).num(r.t, 9);
        for (int k = 0; k < 7; ++k) row.num(r.q(k), 7);
        for (int k = 0; k < 3; ++k) row.num(r.p_tool(k), 7);
        for (int k = 0; k < 4; ++k) row.num(r.q_tool(k), 7);
        for (int k = 0; k < 3; ++k) row.num(r.target(k), 7);
        for (int k = 0; k < 3; ++k) row.num(r.can(k), 7);
        for (int k = 0; k < 3; ++k) row.num(r.bucket(k), 7);
        for (int i = 0; i < max_spheres; ++i) {
          if (i < static_cast<int>(r.obstacles->size())) {
            const auto& o = (*r.obstacles)[static_cast<std::size_t>(i)];
            row.num(o.center.x(), 7).num(o.center.y(), 7).num(o.center.z(), 7).num(o.radius, 7);
          } else {
            row.empty().empty().empty().empty();
          }
        }
        row.integer(r.mode)
            .num(r.k, 7)
            .num(r.esf_min > 1e300 ? std::numeric_limits<double>::infinity() : r.esf_min, 7)
            .num(r.clearance, 7);
        row.num(r.t_model, 9);
        row.append_to(d.cycles);
      });
    });
    for (std::size_t j = 0; j < count; ++j) {
      const Task& tk = tasks[first + j];
      const pp::TrialSetup& s = setups[tk.setup];
      const pp::TrialResult& r = done[j].result;
      const pp::TrialOutcome& o = r.outcome;
      pp::CsvRow row;
      const pp::Vector2 bucket_end = s.bucket.points.back();
      row.str(pp::to_string(s.scenario))
          .str(rlfd::to_string(tk.controller))
          .integer(static_cast<long>(opt.seed))
          .integer(s.index);
      row.flag(s.inside_range)
          .num(s.placement.can.x())
          .num(s.placement.can.y())
          .num(s.placement.bucket.x())
          .num(s.placement.bucket.y());
      row.num(bucket_end.x())
          .num(bucket_end.y())
          .integer(static_cast<long>(s.objects.size()))
          .integer(s.num_spheres())
          .num(s.max_speed);
      row.flag(o.success()).flag(o.grasp_ok).flag(o.upright_ok).flag(o.pour_ok).flag(o.clearance_ok);
      row.num(o.grasp.position_error).num(o.grasp.angle_error / pp::kDeg).num(o.max_tilt_carried / pp::kDeg);
      row.num(o.max_spill_tilt / pp::kDeg).num(o.max_pour_tilt / pp::kDeg).num(o.pour_distance).num(o.min_clearance);
      row.num(o.first_contact_time).num(r.min_esf > 1e300 ? std::numeric_limits<double>::infinity() : r.min_esf);
      row.num(o.time_outside_tube).num(o.mode_time[0]).num(o.mode_time[1]).num(o.mode_time[2]).num(o.mode_time[3]);
      row.integer(r.failures).num(r.final_position_error).num(r.task_delay);
      if (opt.mujoco) {
        const pp::PhysicalOutcome& ph = done[j].physics;
        row.flag(ph.success()).flag(ph.held).num(ph.max_slip).num(ph.spilled).num(ph.in_bucket).flag(ph.contact_free);
        row.integer(ph.contact_cycles)
            .num(ph.first_contact_time)
            .num(ph.min_mesh_clearance)
            .num(ph.min_capsule_clearance);
        row.num(ph.min_mesh_minus_capsule).str(done[j].worst_mesh).num(ph.min_mpr_minus_capsule);
      }
      trials_file.write(row.take());
      pp::CsvRow trow;
      trow.str(pp::to_string(s.scenario))
          .str(rlfd::to_string(tk.controller))
          .integer(s.index)
          .integer(static_cast<long>(r.step_us.size()));
      trow.num(median_of(r.step_us), 4)
          .num(r.step_us.empty() ? 0.0 : *std::max_element(r.step_us.begin(), r.step_us.end()), 4);
      timing_file.write(trow.take());
      if (cycles_file) cycles_file->write(done[j].cycles);
      Group& g = groups[{static_cast<int>(s.scenario), static_cast<int>(tk.controller)}];
      g.outcomes.push_back(o);
      g.speeds.push_back(s.max_speed);
      g.min_esf.push_back(r.min_esf);
      g.delays.push_back(r.task_delay);
      g.step_us.insert(g.step_us.end(), r.step_us.begin(), r.step_us.end());
      g.failures += r.failures;
      if (opt.mujoco) g.physics.push_back(done[j].physics);
    }
  }
  trials_file.close();
  timing_file.close();
  if (cycles_file) cycles_file->close();
  const double trial_seconds = std::chrono::duration<double>(clock::now() - t_trials).count();

  // ---------------------------------------------------------------- summary
  std::string table =
      "| scenario | controller | trials | success | grasp | upright | pour | collisions | min clearance [m] | "
      "median min clearance [m] | outside tube [s] | variant [s] | stop [s] | task delay mean / max [s] | step median "
      "[µs] | step p99 [µs] | step max [µs] |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (auto kind : opt.scenarios)
    for (auto c : opt.controllers) {
      Group& g = groups[{static_cast<int>(kind), static_cast<int>(c)}];
      const std::string p = std::string(pp::to_string(kind)) + "." + rlfd::to_string(c) + ".";
      const double n = static_cast<double>(g.outcomes.size());
      long ok = 0, grasp = 0, upright = 0, pour = 0, collisions = 0;
      double min_clear = std::numeric_limits<double>::infinity(), tube = 0, variant = 0, stop = 0, null_space = 0;
      std::vector<float> clearances;
      for (const auto& o : g.outcomes) {
        ok += o.success();
        grasp += o.grasp_ok;
        upright += o.upright_ok;
        pour += o.pour_ok;
        collisions += !o.clearance_ok;
        min_clear = std::min(min_clear, o.min_clearance);
        clearances.push_back(static_cast<float>(o.min_clearance));
        tube += o.time_outside_tube / n;
        null_space += o.mode_time[1] / n;
        variant += o.mode_time[2] / n;
        stop += o.mode_time[3] / n;
      }
      const double median_clear = median_of(clearances);
      double delay_mean = 0, delay_max = 0;
      for (double d : g.delays) {
        delay_mean += d / n;
        delay_max = std::max(delay_max, d);
      }
      const double st_med = median_of(g.step_us), st_p99 = quantile_of(g.step_us, 0.99);
      const double st_max = g.step_us.empty() ? 0.0 : *std::max_element(g.step_us.begin(), g.step_us.end());
      results.add(p + "trials", static_cast<long>(g.outcomes.size()));
      results.add(p + "success_rate", static_cast<double>(ok) / n);
      results.add(p + "grasp_rate", static_cast<double>(grasp) / n);
      results.add(p + "upright_rate", static_cast<double>(upright) / n);
      results.add(p + "pour_rate", static_cast<double>(pour) / n);
      results.add(p + "collisions", collisions);
      results.add(p + "min_clearance", min_clear);
      results.add(p + "median_min_clearance", median_clear);
      results.add(p + "time_outside_tube_mean_s", tube);
      results.add(p + "time_null_space_mean_s", null_space);
      results.add(p + "time_variant_mean_s", variant);
      results.add(p + "time_stop_mean_s", stop);
      results.add(p + "controller_failures", g.failures);
      results.add(p + "task_delay_mean_s", delay_mean);
      results.add(p + "task_delay_max_s", delay_max);
      results.add(p + "step_time_median_us", st_med);
      results.add(p + "step_time_p99_us", st_p99);
      results.add(p + "step_time_max_us", st_max);
      char line[512];
      std::snprintf(
          line, sizeof line,
          "| %s | %s | %d | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %ld | %s | %s | %.2f | %.2f | %.2f | %.2f / %.2f | "
          "%.2f | %.2f | %.0f |\n",
          pp::to_string(kind), rlfd::to_string(c), static_cast<int>(n), 100.0 * static_cast<double>(ok) / n,
          100.0 * static_cast<double>(grasp) / n, 100.0 * static_cast<double>(upright) / n,
          100.0 * static_cast<double>(pour) / n, collisions,
          std::isfinite(min_clear) ? rlfd::format_number(std::round(min_clear * 1e4) / 1e4).c_str() : "—",
          std::isfinite(median_clear) ? rlfd::format_number(std::round(median_clear * 1e4) / 1e4).c_str() : "—", tube,
          variant, stop, delay_mean, delay_max, st_med, st_p99, st_max);
      table += line;
    }

  if (opt.mujoco) {
    // The physical criteria beside the kinematic ones of the same trials (the rows above).
    table +=
        "\n| scenario | controller | trials | physical success | kinematic success | both | held | spill ok | bucket "
        "ok | "
        "contact-free | mean spilled | mean in bucket | min mesh clearance [m] | min capsule clearance [m] | min mesh "
        "− capsule [m] |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (auto kind : opt.scenarios)
      for (auto c : opt.controllers) {
        Group& g = groups[{static_cast<int>(kind), static_cast<int>(c)}];
        const std::string p = std::string(pp::to_string(kind)) + "." + rlfd::to_string(c) + ".physical_";
        const double n = static_cast<double>(g.physics.size());
        long ok = 0, kin = 0, both = 0, held = 0, spill = 0, bucket = 0, free = 0;
        double spilled = 0, in_bucket = 0, mesh = std::numeric_limits<double>::infinity(), caps = mesh, diff = mesh;
        for (std::size_t i = 0; i < g.physics.size(); ++i) {
          const pp::PhysicalOutcome& o = g.physics[i];
          ok += o.success();
          kin += g.outcomes[i].success();
          both += o.success() && g.outcomes[i].success();
          held += o.held;
          spill += o.spill_ok;
          bucket += o.bucket_ok;
          free += o.contact_free;
          spilled += o.spilled / n;
          in_bucket += o.in_bucket / n;
          mesh = std::min(mesh, o.min_mesh_clearance);
          caps = std::min(caps, o.min_capsule_clearance);
          diff = std::min(diff, o.min_mesh_minus_capsule);
        }
        results.add(p + "success_rate", static_cast<double>(ok) / n);
        results.add(p + "held_rate", static_cast<double>(held) / n);
        results.add(p + "spill_ok_rate", static_cast<double>(spill) / n);
        results.add(p + "bucket_ok_rate", static_cast<double>(bucket) / n);
        results.add(p + "contacts", static_cast<long>(g.physics.size()) - free);
        results.add(p + "spilled_mean", spilled);
        results.add(p + "in_bucket_mean", in_bucket);
        results.add(p + "min_mesh_clearance", mesh);
        results.add(p + "min_capsule_clearance", caps);
        results.add(p + "min_mesh_minus_capsule", diff);
        auto metres = [](double v) {
          return std::isfinite(v) ? rlfd::format_number(std::round(v * 1e4) / 1e4) : std::string("—");
        };
        char line[512];
        std::snprintf(line, sizeof line,
                      "| %s | %s | %d | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.1f %% | %.3f | "
                      "%.3f | %s | %s | %s |\n",
                      pp::to_string(kind), rlfd::to_string(c), static_cast<int>(n), 100.0 * static_cast<double>(ok) / n,
                      100.0 * static_cast<double>(kin) / n, 100.0 * static_cast<double>(both) / n,
                      100.0 * static_cast<double>(held) / n, 100.0 * static_cast<double>(spill) / n,
                      100.0 * static_cast<double>(bucket) / n, 100.0 * static_cast<double>(free) / n, spilled,
                      in_bucket, metres(mesh).c_str(), metres(caps).c_str(), metres(diff).c_str());
        table += line;
      }
  }

  // Success and clearance against obstacle speed (the scenarios whose speeds span 0.05–1 m/s).
  const double bins[] = {0.0, 0.25, 0.5, 0.75, 1.0 + 1e-9};
  std::string speed_table =
      "\n| controller | obstacle speed [m/s] | trials | success | collisions | median min clearance [m] | min "
      "clearance [m] |\n"
      "|---|---|---|---|---|---|---|\n";
  for (auto c : opt.controllers)
    for (int b = 0; b < 4; ++b) {
      long n = 0, ok = 0, collisions = 0;
      double min_clear = std::numeric_limits<double>::infinity();
      std::vector<float> clearances;
      for (auto kind : opt.scenarios) {
        if (kind != pp::ScenarioKind::crossing && kind != pp::ScenarioKind::crowd) continue;
        const Group& g = groups[{static_cast<int>(kind), static_cast<int>(c)}];
        for (std::size_t i = 0; i < g.outcomes.size(); ++i) {
          if (!(g.speeds[i] > bins[b] && g.speeds[i] <= bins[b + 1])) continue;
          ++n;
          ok += g.outcomes[i].success();
          collisions += !g.outcomes[i].clearance_ok;
          min_clear = std::min(min_clear, g.outcomes[i].min_clearance);
          clearances.push_back(static_cast<float>(g.outcomes[i].min_clearance));
        }
      }
      if (n == 0) continue;
      char range_name[32];
      std::snprintf(range_name, sizeof range_name, "%.2f-%.2f", b == 0 ? 0.05 : bins[b], std::min(1.0, bins[b + 1]));
      const std::string p = std::string("speed.") + rlfd::to_string(c) + "." + range_name + ".";
      results.add(p + "trials", n);
      results.add(p + "success_rate", static_cast<double>(ok) / static_cast<double>(n));
      results.add(p + "collisions", collisions);
      results.add(p + "median_min_clearance", median_of(clearances));
      results.add(p + "min_clearance", min_clear);
      char line[256];
      std::snprintf(line, sizeof line, "| %s | %s | %ld | %.1f %% | %ld | %.4f | %.4f |\n", rlfd::to_string(c),
                    range_name, n, 100.0 * static_cast<double>(ok) / static_cast<double>(n), collisions,
                    median_of(clearances), min_clear);
      speed_table += line;
    }
  if (opt.mujoco) {
    speed_table +=
        "\n| controller | obstacle speed [m/s] | trials | physical success | physical contacts | min mesh clearance "
        "[m] |\n"
        "|---|---|---|---|---|---|\n";
    for (auto c : opt.controllers)
      for (int b = 0; b < 4; ++b) {
        long n = 0, ok = 0, contacts = 0;
        double mesh = std::numeric_limits<double>::infinity();
        for (auto kind : opt.scenarios) {
          if (kind != pp::ScenarioKind::crossing && kind != pp::ScenarioKind::crowd) continue;
          const Group& g = groups[{static_cast<int>(kind), static_cast<int>(c)}];
          for (std::size_t i = 0; i < g.physics.size(); ++i) {
            if (!(g.speeds[i] > bins[b] && g.speeds[i] <= bins[b + 1])) continue;
            ++n;
            ok += g.physics[i].success();
            contacts += !g.physics[i].contact_free;
            mesh = std::min(mesh, g.physics[i].min_mesh_clearance);
          }
        }
        if (n == 0) continue;
        char range_name[32];
        std::snprintf(range_name, sizeof range_name, "%.2f-%.2f", b == 0 ? 0.05 : bins[b], std::min(1.0, bins[b + 1]));
        const std::string p = std::string("speed.") + rlfd::to_string(c) + "." + range_name + ".physical_";
        results.add(p + "success_rate", static_cast<double>(ok) / static_cast<double>(n));
        results.add(p + "contacts", contacts);
        char line[256];
        std::snprintf(line, sizeof line, "| %s | %s | %ld | %.1f %% | %ld | %.4f |\n", rlfd::to_string(c), range_name,
                      n, 100.0 * static_cast<double>(ok) / static_cast<double>(n), contacts, mesh);
        speed_table += line;
      }
  }
  results.add("trial_setup_time_s", setup_seconds);
  results.add("trial_time_s", trial_seconds);
  results.add("jobs", static_cast<long>(opt.jobs));
  results.add("total_time_s", std::chrono::duration<double>(clock::now() - t_start).count());
  results.add("out", out);
  {
    pp::TextFile f(out + "/summary.txt");
    f.write(summary.text + results.text);
    f.close();
    pp::TextFile t(out + "/table.md");
    t.write(table + speed_table);
    t.close();
  }
}

}  // namespace pick_and_pour
