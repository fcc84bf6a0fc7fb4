#pragma once
/// \file
/// Gaussian mixture model with full covariances, learned by EM (E-step in log space, M-step with matrix
/// products, diagonal regularisation, k-means++ / time-based / given initialisation).

#include "rlfd/learn/detail/em_engine.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/em.hpp"
#include "rlfd/learn/gaussian_mixture.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// A learned mixture and the numerical outcome of EM.
template <typename Scalar>
struct GmmFit {
  GaussianMixture<Scalar> model;
  EmResult<Scalar> result;
};

namespace detail {

template <typename Scalar>
EmSettings<Scalar> settings_from(const EmOptions<Scalar>& o) {
  return {o.regularization, o.tolerance, o.min_iterations, o.max_iterations};
}

template <typename Scalar>
StackedMixture<Scalar> stacked_from_gmm(const GaussianMixture<Scalar>& g) {
  StackedMixture<Scalar> s;
  s.resize(g.num_components(), 1, g.dim());
  s.priors = g.priors;
  for (int i = 0; i < s.K; ++i) {
    s.means.col(i) = g.means[static_cast<std::size_t>(i)];
    s.cov(i, 0) = g.covariances[static_cast<std::size_t>(i)];
  }
  return s;
}

template <typename Scalar>
GaussianMixture<Scalar> gmm_from_stacked(const StackedMixture<Scalar>& s) {
  GaussianMixture<Scalar> g(s.K, s.D);
  g.priors = s.priors;
  for (int i = 0; i < s.K; ++i) {
    g.means[static_cast<std::size_t>(i)] = s.means.col(i);
    g.covariances[static_cast<std::size_t>(i)] = s.cov(i, 0);
  }
  return g;
}

}  // namespace detail

/// Fits a K-component Gaussian mixture with full covariances to `data` (D×N, one sample per column) by EM.
/// Throws std::invalid_argument for empty data, K < 1, K > N, non-finite samples (naming the sample and
/// dimension), bad options or an invalid initial model; numerical outcomes are in the result's status.
template <typename Scalar>
GmmFit<Scalar> fit_gmm(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int num_components,
                       const EmOptions<Scalar>& options = {}) {
  const detail::EmSettings<Scalar> settings = detail::settings_from(options);
  detail::validate_em_inputs(data, num_components, settings, "fit_gmm");
  detail::StackedMixture<Scalar> model;
  model.resize(num_components, 1, static_cast<int>(data.rows()));
  switch (options.init) {
    case EmInit::kKmeans:
      detail::init_kmeans(data, options.seed, options.kmeans_restarts, options.init_regularization, model);
      break;
    case EmInit::kTimeBins:
    case EmInit::kTimeBinsPbdlib:
      detail::init_time_bins(data, options.time_row, options.init == EmInit::kTimeBinsPbdlib,
                             options.init_regularization, model);
      break;
    case EmInit::kGiven:
      options.initial_model.validate("fit_gmm: initial model");
      if (options.initial_model.num_components() != num_components || options.initial_model.dim() != data.rows())
        throw std::invalid_argument(
            "fit_gmm: the initial model has " + std::to_string(options.initial_model.num_components()) +
            " components of dimension " + std::to_string(options.initial_model.dim()) + ", expected " +
            std::to_string(num_components) + " of dimension " + std::to_string(data.rows()));
      model = detail::stacked_from_gmm(options.initial_model);
      break;
  }
  GmmFit<Scalar> fit;
  fit.result = detail::run_em(data, model, settings);
  fit.model = detail::gmm_from_stacked(model);
  return fit;
}

/// Fits from a given initial model (EmInit::kGiven with `initial` as the start).
template <typename Scalar>
GmmFit<Scalar> fit_gmm(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                       const GaussianMixture<Scalar>& initial, EmOptions<Scalar> options = {}) {
  options.init = EmInit::kGiven;
  options.initial_model = initial;
  return fit_gmm(data, initial.num_components(), options);
}

/// Total log-likelihood Σ_n ln Σ_i π_i N(x_n | μ_i, Σ_i) of `data` (D×N) under `model` (log-sum-exp).
/// Throws std::invalid_argument on a size mismatch or an invalid model.
template <typename Scalar>
Scalar log_likelihood(const GaussianMixture<Scalar>& model,
                      const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data) {
  model.validate("log_likelihood");
  if (model.dim() != data.rows())
    throw std::invalid_argument("log_likelihood: data has " + std::to_string(data.rows()) +
                                " rows, the model dimension " + std::to_string(model.dim()));
  const auto stacked = detail::stacked_from_gmm(model);
  detail::EmEngine<Scalar> engine(data, 1, model.dim(), model.num_components());
  Scalar avg(0);
  std::string message;
  if (!engine.expectation(stacked, avg, message)) return -Eigen::NumTraits<Scalar>::infinity();
  return avg * static_cast<Scalar>(data.cols());
}

}  // namespace rlfd
