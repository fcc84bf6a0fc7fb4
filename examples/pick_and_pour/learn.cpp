// rlfd_pick_and_pour, the learning stage: DTW with learned weights, TP-GMM with K by BIC, and their files.
#include "runner.hpp"

#include "demonstrator.hpp"
#include "pipeline.hpp"

#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"

#include <chrono>
#include <string>
#include <vector>

namespace pick_and_pour {

Learned demonstrate_and_learn(const Options& opt, const Chain& chain, const Scene& scene, const PlacementRange& range,
                              Summary& summary) {
  using clock = std::chrono::steady_clock;
  const std::string out = opt.out;
  // ---------------------------------------------------------------- demonstrations
  pp::Rng demo_rng = pp::Rng::stream(opt.seed, 0xD3305ull);
  int rejected = 0;
  const std::vector<pp::DemoResult> demos =
      pp::make_demonstrations(chain, scene, opt.demos, demo_rng, range, pp::DemoSettings{}, rejected);
  summary.add("demonstrations", static_cast<long>(demos.size()));
  summary.add("rejected_placements", static_cast<long>(rejected));
  double dmin = 1e9, dmax = 0;
  for (const auto& d : demos) {
    dmin = std::min(dmin, d.events.end);
    dmax = std::max(dmax, d.events.end);
  }
  summary.add("demo_duration_min_s", dmin);
  summary.add("demo_duration_max_s", dmax);

  const std::vector<std::string> pose_columns = pp::model_columns();
  std::vector<pp::Placement> placements;
  {
    Eigen::MatrixXd events(static_cast<Eigen::Index>(demos.size()), 16);
    for (std::size_t d = 0; d < demos.size(); ++d) {
      const auto& e = demos[d].events;
      const auto r = static_cast<Eigen::Index>(d);
      events.row(r) << static_cast<double>(d + 1), demos[d].placement.can.x(), demos[d].placement.can.y(),
          demos[d].placement.bucket.x(), demos[d].placement.bucket.y(), e.approach_start, e.grasp_start, e.grasp,
          e.lift_start, e.carry_start, e.pour_start, e.pour_full, e.pour_back, e.upright, e.end,
          demos[d].pour_angle / pp::kDeg;
      placements.push_back(demos[d].placement);
      const std::string name = "demo_" + pp::two_digits(d + 1) + ".csv";
      rlfd::write_csv(out + "/demos/" + name, pose_columns, pp::transposed(demos[d].samples));
      Eigen::MatrixXd joints(demos[d].samples.cols(), 8);
      for (Eigen::Index k = 0; k < demos[d].samples.cols(); ++k) {
        joints(k, 0) = demos[d].samples(0, k);
        joints.block<1, 7>(k, 1) = demos[d].joints[static_cast<std::size_t>(k)].transpose();
      }
      rlfd::write_csv(out + "/demos/joints_" + pp::two_digits(d + 1) + ".csv",
                      {"t", "q1", "q2", "q3", "q4", "q5", "q6", "q7"}, joints);
    }
    rlfd::write_csv(
        out + "/demos/events.csv",
        {"demo", "can_x", "can_y", "bucket_x", "bucket_y", "approach_start", "grasp_start", "grasp", "lift_start",
         "carry_start", "pour_start", "pour_full", "pour_back", "upright", "end", "pour_angle_deg"},
        events);
    pp::write_frames_file(out + "/demos/frames.csv", scene, placements);
  }

  const auto t_learn = clock::now();
  pp::PipelineSettings pipeline_settings;
  const pp::LearnedTask task = pp::learn_task(scene, demos, pipeline_settings);
  const double learn_seconds = std::chrono::duration<double>(clock::now() - t_learn).count();
  const auto ref = static_cast<std::size_t>(task.dtw.reference);
  summary.add("dtw_reference_equal_weights", static_cast<long>(task.equal_reference + 1));
  summary.add("dtw_reference", static_cast<long>(ref + 1));
  summary.add("dtw_iterations", static_cast<long>(task.dtw.iterations));
  summary.add(
      "dtw_status",
      std::string(task.dtw.status == rlfd::DtwLearnedWeightsStatus::kConverged ? "converged" : "max_iterations"));
  summary.add("dtw_alpha_min", task.dtw.alpha.minCoeff());
  summary.add("dtw_alpha_mean", task.dtw.alpha.mean());
  summary.add("dtw_alpha_max", task.dtw.alpha.maxCoeff());
  summary.add("dtw_beta_mean", task.dtw.beta.mean());
  summary.add("dtw_grasp_alignment_max_error_s",
              *std::max_element(task.grasp_alignment_error.begin(), task.grasp_alignment_error.end()));
  const auto& curve = task.selection.curve;
  summary.add("tpgmm_k_range",
              std::to_string(curve.num_components.front()) + "-" + std::to_string(curve.num_components.back()));
  summary.add("tpgmm_components", static_cast<long>(task.model.num_components()));
  summary.add("tpgmm_log_likelihood", task.selection.best.result.log_likelihood);
  summary.add("tpgmm_bic", curve.bic[curve.best_index]);
  summary.add("tpgmm_em_iterations", static_cast<long>(task.selection.best.result.iterations));
  summary.add("model_duration_s", task.duration);
  summary.add("model_grasp_time_s", task.events.grasp);
  summary.add("learn_time_s", learn_seconds);

  for (std::size_t d = 0; d < demos.size(); ++d) {
    const std::string name = "demo_" + two_digits(d + 1) + ".csv";
    rlfd::write_csv(out + "/aligned_equal/" + name, pose_columns, transposed(task.equal_alignment.aligned[d]));
    rlfd::write_csv(out + "/aligned_learned/" + name, pose_columns, transposed(task.dtw.aligned[d]));
  }
  {
    const Eigen::MatrixXd& r = demos[ref].samples;
    Eigen::MatrixXd w(r.cols(), 3);
    w.col(0) = r.row(0).transpose();
    w.col(1) = task.dtw.alpha;
    w.col(2) = task.dtw.beta;
    rlfd::write_csv(out + "/weights.csv", {"t", "alpha", "beta"}, w);
    Eigen::MatrixXd it(static_cast<Eigen::Index>(task.dtw.history.size()), 4);
    for (std::size_t i = 0; i < task.dtw.history.size(); ++i)
      it.row(static_cast<Eigen::Index>(i)) << static_cast<double>(i + 1),
          static_cast<double>(task.dtw.history[i].reference + 1), task.dtw.history[i].weight_change,
          task.dtw.history[i].alpha.mean();
    rlfd::write_csv(out + "/dtw_iterations.csv", {"iteration", "reference", "weight_change", "alpha_mean"}, it);
    Eigen::MatrixXd bic(static_cast<Eigen::Index>(curve.bic.size()), 5);
    for (std::size_t i = 0; i < curve.bic.size(); ++i)
      bic.row(static_cast<Eigen::Index>(i)) << curve.num_components[i], curve.log_likelihood[i],
          static_cast<double>(curve.num_parameters[i]), curve.bic[i], curve.iterations[i];
    rlfd::write_csv(out + "/bic.csv", {"K", "log_likelihood", "parameters", "bic", "em_iterations"}, bic);
  }
  rlfd::save_model(out + "/pick_and_pour.model", pp::model_file(task));

  // GMR for every demonstration's frames and two new placements.
  const Eigen::VectorXd times =
      Eigen::VectorXd::LinSpaced(static_cast<Eigen::Index>(task.duration / 0.02) + 1, 0.0, task.duration);
  std::vector<std::pair<std::string, pp::Placement>> gmr_sets;
  for (std::size_t d = 0; d < demos.size(); ++d) gmr_sets.emplace_back("demo_" + two_digits(d + 1), demos[d].placement);
  {
    pp::Rng new_rng = pp::Rng::stream(opt.seed, 0x6E3Dull);
    for (int k = 1; k <= 2; ++k) {
      pp::Placement p;
      do {
        p = pp::draw_placement(new_rng, k == 1 ? range : range.grown(0.04));
      } while (k == 2 && range.contains(p));
      gmr_sets.emplace_back("new_" + std::to_string(k), p);
    }
  }
  for (const auto& [name, p] : gmr_sets) {
    rlfd::write_csv(out + "/gmr/" + name + ".csv", pp::gmr_columns(),
                    pp::gmr_trajectory(task.model, pp::demo_frames(scene, p), times));
    write_frames_file(out + "/gmr/frames_" + name + ".csv", scene, {p});
  }

  Learned learned;
  learned.model = task.model;
  learned.events = task.events;
  learned.duration = task.duration;
  for (const auto& set : gmr_sets) learned.gmr_sets.push_back(set.first);
  return learned;
}

}  // namespace pick_and_pour
