#pragma once
// The learning pipeline of the paper through the library's public headers: DTW with learned weights
// (reference choice, Eq. 3; alignment; weights from the GMR inverse covariance, Eq. 2) → TP-GMM by EM
// with K chosen by BIC → the model the reactive controller reproduces (product of Gaussians, Eq. 4,
// then GMR from time).
//
// Time: the model's time input is the reference demonstration's clock in seconds (every aligned
// demonstration is on that time base), so the controller's t is seconds since the start of the task.

#include "demonstrator.hpp"
#include "task.hpp"

#include "rlfd/core/demonstration.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/io/model_io.hpp"
#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/dtw_weights.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/learn/tpgmm_product.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace pick_and_pour {

/// Settings of the learning pipeline.
struct PipelineSettings {
  int dtw_components = 5;       ///< K of the time-input GMM inside the learned-weights loop
  int dtw_max_iterations = 10;  ///< rounds of that loop at most
  int k_min = 4, k_max = 20;    ///< the BIC sweep of the TP-GMM
  /// The TP-GMM learns from every `stride`-th aligned sample: consecutive samples of a smooth motion are
  /// nearly the same point, and BIC, which counts each as independent evidence, would otherwise keep
  /// asking for more components.
  int tpgmm_stride = 2;
  double regularization = 1e-6;  ///< EM's diagonal regularisation (m², quaternion units², s²)
  int threads = 0;               ///< DTW worker threads (0: one per core)
};

/// What the pipeline learned, and what each stage chose.
struct LearnedTask {
  rlfd::DtwLearnedWeightsResult<double> dtw;   ///< reference, weights α(t), β(t), aligned demos
  rlfd::DtwAlignment<double> equal_alignment;  ///< the alignment with equal weights (α = β = ½) for comparison
  Eigen::Index equal_reference = 0;            ///< the reference chosen with equal weights
  rlfd::TpgmmSelection<double> selection;      ///< the BIC curve and the chosen fit
  rlfd::TaskParameterizedGmm<double> model;    ///< the learned TP-GMM (8-D, frames base, can, bucket)
  DemoEvents events;                           ///< the task's events on the model's clock (the reference's)
  double duration = 0;                         ///< the model's time span [s]
  double regularization = 0;                   ///< EM's regularisation
  /// |reference's grasp time − where DTW put each demonstration's grasp| [s], per demonstration.
  std::vector<double> grasp_alignment_error;
};

/// The model's column names.
inline std::vector<std::string> model_columns() { return {"t", "x", "y", "z", "qw", "qx", "qy", "qz"}; }

/// The TP-GMM's frames of a demonstration (base, can, bucket).
inline std::vector<Frame> demo_frames(const Scene& scene, const Placement& p) {
  const auto f = task_frames(scene, p.can, p.bucket);
  return std::vector<Frame>(f.begin(), f.end());
}

/// Runs the pipeline on the demonstrations.
inline LearnedTask learn_task(const Scene& scene, const std::vector<DemoResult>& demos,
                              const PipelineSettings& s = {}) {
  LearnedTask out;
  std::vector<Eigen::MatrixXd> raw;
  for (const auto& d : demos) raw.push_back(d.samples);

  // 1. DTW with learned weights (Eqs. 1–3 iterated).
  rlfd::DtwLearnedWeightsOptions<double> dtw_options;
  dtw_options.num_components = s.dtw_components;
  dtw_options.max_iterations = s.dtw_max_iterations;
  dtw_options.batch.num_threads = s.threads;
  out.dtw = rlfd::learn_dtw_weights<double>(raw, dtw_options);
  out.equal_reference = out.dtw.history.front().reference;
  const Eigen::VectorXd half =
      Eigen::VectorXd::Constant(raw[static_cast<std::size_t>(out.equal_reference)].cols(), 0.5);
  out.equal_alignment = rlfd::align_pose<double>(raw, out.equal_reference, half, half, dtw_options.batch);

  const auto ref = static_cast<std::size_t>(out.dtw.reference);
  out.events = demos[ref].events;
  out.duration = demos[ref].events.end;
  const double dt_ref = demos[ref].samples(0, 1) - demos[ref].samples(0, 0);
  for (std::size_t d = 0; d < demos.size(); ++d) {
    // The reference sample matched with the demonstration's grasp sample (the first one on the path).
    const auto j_grasp = static_cast<Eigen::Index>(std::lround(demos[d].events.grasp / dt_ref));
    double t_matched = out.duration;
    for (const auto& pair : out.dtw.paths[d]) {
      if (pair.j >= j_grasp) {
        t_matched = demos[ref].samples(0, pair.i);
        break;
      }
    }
    out.grasp_alignment_error.push_back(std::abs(t_matched - out.events.grasp));
  }

  // 2. TP-GMM on the aligned demonstrations in their frames, K by BIC.
  std::vector<rlfd::Demonstration<double, 8>> aligned;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const Eigen::MatrixXd& a = out.dtw.aligned[d];
    Eigen::MatrixXd sub(8, (a.cols() + s.tpgmm_stride - 1) / s.tpgmm_stride);
    for (Eigen::Index k = 0; k < sub.cols(); ++k) sub.col(k) = a.col(k * s.tpgmm_stride);
    aligned.emplace_back(sub, demo_frames(scene, demos[d].placement), rlfd::SampleLayout::pose8(),
                         "aligned demonstration " + std::to_string(d + 1));
  }
  rlfd::EmOptions<double> em;
  em.init = rlfd::EmInit::kTimeBins;
  em.time_row = 0;
  em.regularization = s.regularization;
  em.init_regularization = s.regularization;
  out.selection = rlfd::select_tpgmm_components<double>(rlfd::frame_data(aligned), s.k_min, s.k_max, em);
  out.model = out.selection.best.model;
  out.regularization = s.regularization;
  return out;
}

/// The model file of a learned task (the library's format, io/model_io.hpp).
inline rlfd::ModelFile model_file(const LearnedTask& task) {
  rlfd::ModelSettings settings;
  settings.columns = model_columns();
  settings.input_dims = {0};
  settings.input_min = {0.0};
  settings.input_max = {task.duration};
  settings.frame_layout = rlfd::FrameLayout::kPose;
  settings.regularization = task.regularization;
  return rlfd::to_model_file(task.model, settings);
}

/// GMR of the learned model for one set of frames over `times`: rows [t, x, y, z, qw, qx, qy, qz,
/// S_x_x, ..., S_qz_qz] (mean and the diagonal of the 7×7 output covariance), as `rlfd reproduce` writes.
inline Eigen::MatrixXd gmr_trajectory(const rlfd::TaskParameterizedGmm<double>& model, const std::vector<Frame>& frames,
                                      const Eigen::VectorXd& times) {
  const rlfd::GaussianMixture<double> mixture = rlfd::product_of_frames(model, frames);
  rlfd::GmrOptions<double> options;
  options.quaternion_output = 3;
  const rlfd::Gmr<double> gmr(mixture, {0}, {1, 2, 3, 4, 5, 6, 7}, options);
  auto ws = gmr.make_workspace();
  Eigen::MatrixXd rows(times.size(), 15);
  Eigen::VectorXd x(1), mean(7);
  Eigen::MatrixXd cov(7, 7);
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    x(0) = times(k);
    gmr.predict(x, mean, cov, ws);
    rows(k, 0) = times(k);
    rows.row(k).segment(1, 7) = mean.transpose();
    rows.row(k).segment(8, 7) = cov.diagonal().transpose();
  }
  return rows;
}

/// Column names of gmr_trajectory's rows.
inline std::vector<std::string> gmr_columns() {
  std::vector<std::string> names = model_columns();
  for (const char* c : {"x", "y", "z", "qw", "qx", "qy", "qz"}) names.push_back(std::string("S_") + c + "_" + c);
  return names;
}

}  // namespace pick_and_pour
