#pragma once
/// \file
/// Task-parameterised GMM (TP-GMM): P task frames, the data seen in each frame as A_p⁻¹(x − b_p), one
/// component = one Gaussian per frame sharing a prior. EM with the likelihood π_i ∏_p N(X_p | μ_i^p, Σ_i^p);
/// reproduction for new frames is learn/tpgmm_product.hpp (the product of the frame Gaussians, Eq. 4) and
/// learn/tp_gmr.hpp (TP-GMR).

#include "rlfd/core/demonstration.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/detail/em_engine.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/gmm.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rlfd {

/// A TP-GMM: K components, each a prior π_i and one Gaussian N(μ_i^p, Σ_i^p) per task frame p (frame-local).
template <typename Scalar, int Dim = Eigen::Dynamic>
struct TaskParameterizedGmm {
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;

  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> priors;  ///< K
  std::vector<std::vector<Vector>> means;           ///< means[i][p]
  std::vector<std::vector<Matrix>> covariances;     ///< covariances[i][p]

  TaskParameterizedGmm() = default;
  /// K components, P frames, dimension D: zero means, identity covariances, uniform priors.
  TaskParameterizedGmm(int num_components, int num_frames, int dim)
      : priors(Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Constant(num_components,
                                                                  Scalar(1) / static_cast<Scalar>(num_components))),
        means(static_cast<std::size_t>(num_components),
              std::vector<Vector>(static_cast<std::size_t>(num_frames), Vector::Zero(dim))),
        covariances(static_cast<std::size_t>(num_components),
                    std::vector<Matrix>(static_cast<std::size_t>(num_frames), Matrix::Identity(dim, dim))) {}
  /// Conversion between fixed and dynamic dimension (throws std::invalid_argument on a size mismatch).
  template <int OtherDim, typename = std::enable_if_t<OtherDim != Dim>>
  explicit TaskParameterizedGmm(const TaskParameterizedGmm<Scalar, OtherDim>& other) : priors(other.priors) {
    if (Dim != Eigen::Dynamic && other.dim() != Dim)
      throw std::invalid_argument("TaskParameterizedGmm: cannot convert dimension " + std::to_string(other.dim()) +
                                  " to " + std::to_string(Dim));
    for (std::size_t i = 0; i < other.means.size(); ++i) {
      means.emplace_back(other.means[i].begin(), other.means[i].end());
      covariances.emplace_back(other.covariances[i].begin(), other.covariances[i].end());
    }
  }

  int num_components() const noexcept { return static_cast<int>(priors.size()); }
  int num_frames() const noexcept { return means.empty() ? 0 : static_cast<int>(means[0].size()); }
  int dim() const noexcept {
    return (means.empty() || means[0].empty()) ? (Dim == Eigen::Dynamic ? 0 : Dim)
                                               : static_cast<int>(means[0][0].size());
  }

  /// The frame-p marginal as an ordinary mixture (shared priors, frame-p Gaussians).
  GaussianMixture<Scalar, Dim> frame_mixture(int p) const {
    GaussianMixture<Scalar, Dim> g;
    g.priors = priors;
    for (int i = 0; i < num_components(); ++i) {
      g.means.push_back(means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)]);
      g.covariances.push_back(covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)]);
    }
    return g;
  }

  /// Throws std::invalid_argument (naming component and frame) unless the model is consistent and valid.
  void validate(const char* who = "TaskParameterizedGmm") const {
    const int k = num_components(), p = num_frames();
    if (k < 1 || p < 1)
      throw std::invalid_argument(std::string(who) + ": the model needs at least one component and one frame");
    if (static_cast<int>(means.size()) != k || static_cast<int>(covariances.size()) != k)
      throw std::invalid_argument(std::string(who) + ": priors, means and covariances disagree on K");
    for (int i = 0; i < k; ++i)
      if (static_cast<int>(means[static_cast<std::size_t>(i)].size()) != p ||
          static_cast<int>(covariances[static_cast<std::size_t>(i)].size()) != p)
        throw std::invalid_argument(std::string(who) + ": component " + std::to_string(i) + " does not have " +
                                    std::to_string(p) + " frames");
    for (int f = 0; f < p; ++f) {
      const std::string w = std::string(who) + " (frame " + std::to_string(f) + ")";
      frame_mixture(f).validate(w.c_str());
    }
  }
};

/// Short name.
template <typename Scalar, int Dim = Eigen::Dynamic>
using TpGmm = TaskParameterizedGmm<Scalar, Dim>;

/// A learned TP-GMM and the numerical outcome of EM.
template <typename Scalar>
struct TpgmmFit {
  TaskParameterizedGmm<Scalar> model;
  EmResult<Scalar> result;
};

namespace detail {

template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> stack_frame_data(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& frame_data, const char* who) {
  if (frame_data.empty()) throw std::invalid_argument(std::string(who) + ": no task frames (frame_data is empty)");
  const Eigen::Index d = frame_data[0].rows(), n = frame_data[0].cols();
  for (std::size_t p = 1; p < frame_data.size(); ++p)
    if (frame_data[p].rows() != d || frame_data[p].cols() != n)
      throw std::invalid_argument(std::string(who) + ": frame " + std::to_string(p) + " data is " +
                                  std::to_string(frame_data[p].rows()) + "x" + std::to_string(frame_data[p].cols()) +
                                  ", frame 0 data is " + std::to_string(d) + "x" + std::to_string(n));
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> x(d * static_cast<Eigen::Index>(frame_data.size()), n);
  for (std::size_t p = 0; p < frame_data.size(); ++p) x.middleRows(static_cast<Eigen::Index>(p) * d, d) = frame_data[p];
  return x;
}

template <typename Scalar>
StackedMixture<Scalar> stacked_from_tpgmm(const TaskParameterizedGmm<Scalar>& g) {
  StackedMixture<Scalar> s;
  s.resize(g.num_components(), g.num_frames(), g.dim());
  s.priors = g.priors;
  for (int i = 0; i < s.K; ++i)
    for (int p = 0; p < s.P; ++p) {
      s.means.col(i).segment(static_cast<Eigen::Index>(p) * s.D, s.D) =
          g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
      s.cov(i, p) = g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
    }
  return s;
}

template <typename Scalar>
TaskParameterizedGmm<Scalar> tpgmm_from_stacked(const StackedMixture<Scalar>& s) {
  TaskParameterizedGmm<Scalar> g(s.K, s.P, s.D);
  g.priors = s.priors;
  for (int i = 0; i < s.K; ++i)
    for (int p = 0; p < s.P; ++p) {
      g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] =
          s.means.col(i).segment(static_cast<Eigen::Index>(p) * s.D, s.D);
      g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = s.cov(i, p);
    }
  return g;
}

}  // namespace detail

/// The TP-GMM training data from demonstrations: element p is the D×ΣN matrix of every demonstration's
/// samples seen from its frame p, A_p⁻¹(x − b_p) (constant or per-time-step frames), demonstrations
/// concatenated in order. Throws std::invalid_argument when demonstrations disagree on D or P.
template <typename Scalar, int Dim>
std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> frame_data(
    const std::vector<Demonstration<Scalar, Dim>>& demos) {
  if (demos.empty()) throw std::invalid_argument("frame_data: no demonstrations");
  const std::size_t p_count = demos[0].num_frames();
  const Eigen::Index d = demos[0].samples().rows();
  Eigen::Index total = 0;
  for (std::size_t m = 0; m < demos.size(); ++m) {
    if (demos[m].num_frames() != p_count)
      throw std::invalid_argument("frame_data: demonstration " + std::to_string(m) + " has " +
                                  std::to_string(demos[m].num_frames()) + " task frames, demonstration 0 has " +
                                  std::to_string(p_count));
    if (demos[m].samples().rows() != d)
      throw std::invalid_argument("frame_data: demonstration " + std::to_string(m) + " has dimension " +
                                  std::to_string(demos[m].samples().rows()) + ", demonstration 0 has " +
                                  std::to_string(d));
    total += demos[m].num_samples();
  }
  if (p_count == 0) throw std::invalid_argument("frame_data: the demonstrations have no task frames");
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> out(
      p_count, Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>(d, total));
  Eigen::Index col = 0;
  for (const auto& demo : demos) {
    for (std::size_t p = 0; p < p_count; ++p) out[p].middleCols(col, demo.num_samples()) = demo.local_samples(p);
    col += demo.num_samples();
  }
  return out;
}

/// Fits a K-component TP-GMM by EM to frame data (frame_data[p] is D×N, the same samples seen from frame p).
/// Initialisation as in EmOptions (k-means on the stacked frame views, time bins over frame 0's time_row,
/// or — with the overload below — a given model). Throws std::invalid_argument on bad input (mismatched
/// frame counts or sizes, empty data, K > N, NaN — naming frame, sample and dimension).
template <typename Scalar>
TpgmmFit<Scalar> fit_tpgmm(const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& frame_data_in,
                           int num_components, const EmOptions<Scalar>& options = {}) {
  const auto x = detail::stack_frame_data(frame_data_in, "fit_tpgmm");
  const detail::EmSettings<Scalar> settings = detail::settings_from(options);
  for (std::size_t p = 0; p < frame_data_in.size(); ++p) {
    const std::string who = "fit_tpgmm (frame " + std::to_string(p) + ")";
    detail::validate_em_inputs(frame_data_in[p], num_components, settings, who.c_str());
  }
  const int p_count = static_cast<int>(frame_data_in.size());
  const int d = static_cast<int>(frame_data_in[0].rows());
  detail::StackedMixture<Scalar> model;
  model.resize(num_components, p_count, d);
  switch (options.init) {
    case EmInit::kKmeans:
      detail::init_kmeans(x, options.seed, options.kmeans_restarts, options.init_regularization, model);
      break;
    case EmInit::kTimeBins:
    case EmInit::kTimeBinsPbdlib:
      if (options.time_row < 0 || options.time_row >= d)
        throw std::invalid_argument("fit_tpgmm: time_row " + std::to_string(options.time_row) +
                                    " outside the dimension " + std::to_string(d));
      detail::init_time_bins(x, options.time_row, options.init == EmInit::kTimeBinsPbdlib, options.init_regularization,
                             model);
      break;
    case EmInit::kGiven:
      throw std::invalid_argument(
          "fit_tpgmm: EmInit::kGiven needs the overload fit_tpgmm(frame_data, initial_model, options)");
  }
  TpgmmFit<Scalar> fit;
  fit.result = detail::run_em(x, model, settings);
  fit.model = detail::tpgmm_from_stacked(model);
  return fit;
}

/// Fits a TP-GMM by EM starting from `initial` (K, P and D are taken from it).
template <typename Scalar>
TpgmmFit<Scalar> fit_tpgmm(const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& frame_data_in,
                           const TaskParameterizedGmm<Scalar>& initial, const EmOptions<Scalar>& options = {}) {
  initial.validate("fit_tpgmm: initial model");
  const auto x = detail::stack_frame_data(frame_data_in, "fit_tpgmm");
  if (static_cast<int>(frame_data_in.size()) != initial.num_frames() || frame_data_in[0].rows() != initial.dim())
    throw std::invalid_argument("fit_tpgmm: the initial model has " + std::to_string(initial.num_frames()) +
                                " frames of dimension " + std::to_string(initial.dim()) + ", the data " +
                                std::to_string(frame_data_in.size()) + " frames of dimension " +
                                std::to_string(frame_data_in[0].rows()));
  const detail::EmSettings<Scalar> settings = detail::settings_from(options);
  for (std::size_t p = 0; p < frame_data_in.size(); ++p) {
    const std::string who = "fit_tpgmm (frame " + std::to_string(p) + ")";
    detail::validate_em_inputs(frame_data_in[p], initial.num_components(), settings, who.c_str());
  }
  detail::StackedMixture<Scalar> model = detail::stacked_from_tpgmm(initial);
  TpgmmFit<Scalar> fit;
  fit.result = detail::run_em(x, model, settings);
  fit.model = detail::tpgmm_from_stacked(model);
  return fit;
}

/// Fits a TP-GMM to demonstrations (their samples seen from each of their task frames, see frame_data()).
template <typename Scalar, int Dim>
TpgmmFit<Scalar> fit_tpgmm(const std::vector<Demonstration<Scalar, Dim>>& demos, int num_components,
                           const EmOptions<Scalar>& options = {}) {
  return fit_tpgmm(frame_data(demos), num_components, options);
}

/// Total log-likelihood Σ_n ln Σ_i π_i ∏_p N(X_p,n | μ_i^p, Σ_i^p) of frame data under a TP-GMM.
template <typename Scalar>
Scalar log_likelihood(const TaskParameterizedGmm<Scalar>& model,
                      const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& frame_data_in) {
  model.validate("log_likelihood");
  const auto x = detail::stack_frame_data(frame_data_in, "log_likelihood");
  if (static_cast<int>(frame_data_in.size()) != model.num_frames() || frame_data_in[0].rows() != model.dim())
    throw std::invalid_argument("log_likelihood: data frames/dimension do not match the model");
  const auto stacked = detail::stacked_from_tpgmm(model);
  detail::EmEngine<Scalar> engine(x, model.num_frames(), model.dim(), model.num_components());
  Scalar avg(0);
  std::string message;
  if (!engine.expectation(stacked, avg, message)) return -Eigen::NumTraits<Scalar>::infinity();
  return avg * static_cast<Scalar>(x.cols());
}

}  // namespace rlfd
