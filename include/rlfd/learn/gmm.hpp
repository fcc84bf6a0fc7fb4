#pragma once
/// \file
/// Gaussian mixture model with full covariances, learned by EM (E-step in log space, M-step with matrix
/// products, diagonal regularisation, k-means++ / time-based / given initialisation).

#include "rlfd/learn/detail/em_engine.hpp"
#include "rlfd/learn/detail/linalg.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// A mixture of K Gaussians in Dim dimensions: priors π_i, means μ_i, covariances Σ_i.
template <typename Scalar, int Dim = Eigen::Dynamic>
struct GaussianMixture {
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;

  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> priors;  ///< K, sum to one
  std::vector<Vector> means;                        ///< K
  std::vector<Matrix> covariances;                  ///< K

  GaussianMixture() = default;
  /// K components of dimension `dim`, zero means, identity covariances, uniform priors.
  GaussianMixture(int num_components, int dim)
      : priors(Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Constant(num_components,
                                                                 Scalar(1) / static_cast<Scalar>(num_components))),
        means(static_cast<std::size_t>(num_components), Vector::Zero(dim)),
        covariances(static_cast<std::size_t>(num_components), Matrix::Identity(dim, dim)) {}
  /// Conversion between fixed and dynamic dimension (throws std::invalid_argument on a size mismatch).
  template <int OtherDim, typename = std::enable_if_t<OtherDim != Dim>>
  explicit GaussianMixture(const GaussianMixture<Scalar, OtherDim>& other) : priors(other.priors) {
    if (Dim != Eigen::Dynamic && other.num_components() > 0 && other.dim() != Dim)
      throw std::invalid_argument("GaussianMixture: cannot convert a " + std::to_string(other.dim()) +
                                  "-dimensional mixture to dimension " + std::to_string(Dim));
    for (const auto& m : other.means) means.push_back(m);
    for (const auto& c : other.covariances) covariances.push_back(c);
  }

  /// Number of components K.
  int num_components() const noexcept { return static_cast<int>(priors.size()); }
  /// Dimension D (0 for an empty mixture).
  int dim() const noexcept { return means.empty() ? (Dim == Eigen::Dynamic ? 0 : Dim) : static_cast<int>(means[0].size()); }

  /// Throws std::invalid_argument (naming the component) unless sizes agree, values are finite,
  /// priors are non-negative and sum to one (1e-6 relative) and covariances are symmetric positive definite.
  void validate(const char* who = "GaussianMixture") const {
    const int k = num_components();
    if (k < 1) throw std::invalid_argument(std::string(who) + ": the mixture has no components");
    if (static_cast<int>(means.size()) != k || static_cast<int>(covariances.size()) != k)
      throw std::invalid_argument(std::string(who) + ": " + std::to_string(k) + " priors but " +
                                  std::to_string(means.size()) + " means and " + std::to_string(covariances.size()) +
                                  " covariances");
    const int d = dim();
    Scalar sum(0);
    for (int i = 0; i < k; ++i) {
      const std::string c = std::string(who) + ": component " + std::to_string(i);
      const auto& s = covariances[static_cast<std::size_t>(i)];
      if (means[static_cast<std::size_t>(i)].size() != d || s.rows() != d || s.cols() != d)
        throw std::invalid_argument(c + " does not have dimension " + std::to_string(d));
      if (!(priors(i) >= Scalar(0)) || !detail::all_finite(priors.segment(i, 1)))
        throw std::invalid_argument(c + " has an invalid prior");
      if (!detail::all_finite(means[static_cast<std::size_t>(i)]) || !detail::all_finite(s))
        throw std::invalid_argument(c + " has a non-finite mean or covariance");
      using std::abs;
      for (int r = 0; r < d; ++r)
        for (int q = 0; q < r; ++q)
          if (abs(s(r, q) - s(q, r)) > Scalar(1e3) * Eigen::NumTraits<Scalar>::epsilon() * (abs(s(r, q)) + abs(s(q, r)) + Scalar(1)))
            throw std::invalid_argument(c + ": covariance is not symmetric");
      Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> l = s;
      if (!detail::cholesky_in_place(l)) throw std::invalid_argument(c + ": covariance is not positive definite");
      sum += priors(i);
    }
    using std::abs;
    if (abs(sum - Scalar(1)) > Scalar(1e-4)) throw std::invalid_argument(std::string(who) + ": priors do not sum to one");
  }
};

/// Settings of EM (fit_gmm and fit_tpgmm). Defaults: regularisation 1e-6·I, tolerance 1e-4 on the gain
/// of the average log-likelihood, 5..200 iterations, k-means++ initialisation.
template <typename Scalar>
struct EmOptions {
  Scalar regularization = Scalar(1e-6);       ///< added to every covariance's diagonal after each M-step
  Scalar tolerance = Scalar(1e-4);            ///< stop when the average log-likelihood gains less than this
  int min_iterations = 5;                     ///< M-steps before the tolerance is checked
  int max_iterations = 200;                   ///< M-step cap
  EmInit init = EmInit::kmeans;               ///< initialisation
  std::uint64_t seed = 1;                     ///< seed of the k-means++ initialisation
  int kmeans_restarts = 3;                    ///< k-means restarts in the initialisation
  int time_row = 0;                           ///< the time row for time-based initialisation
  Scalar init_regularization = Scalar(1e-6);  ///< added to the initial covariances
  GaussianMixture<Scalar> initial_model;      ///< the start for EmInit::given (fit_gmm)

  /// pbdlib's EM_GMM settings: time-based init (its binning), 1e-4 regularisation, LL gain < 1e-4, EM stops
  /// at the first iteration n > 5 with a small gain, at most 99 M-steps (its nbMaxSteps − 1).
  static EmOptions pbdlib_gmm() {
    EmOptions o;
    o.regularization = Scalar(1e-4);
    o.tolerance = Scalar(1e-4);
    o.min_iterations = 6;
    o.max_iterations = 99;
    o.init = EmInit::time_bins_pbdlib;
    o.init_regularization = Scalar(1e-4);
    return o;
  }
  /// pbdlib's EM_tensorGMM settings (regularisation 1e-8 by default; demo_TPGMR01 uses 1e-4), LL gain < 1e-5.
  static EmOptions pbdlib_tpgmm(Scalar regularization = Scalar(1e-8)) {
    EmOptions o = pbdlib_gmm();
    o.regularization = regularization;
    o.tolerance = Scalar(1e-5);
    return o;
  }
};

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
    case EmInit::kmeans:
      detail::init_kmeans(data, options.seed, options.kmeans_restarts, options.init_regularization, model);
      break;
    case EmInit::time_bins:
    case EmInit::time_bins_pbdlib:
      detail::init_time_bins(data, options.time_row, options.init == EmInit::time_bins_pbdlib,
                             options.init_regularization, model);
      break;
    case EmInit::given:
      options.initial_model.validate("fit_gmm: initial model");
      if (options.initial_model.num_components() != num_components || options.initial_model.dim() != data.rows())
        throw std::invalid_argument("fit_gmm: the initial model has " +
                                    std::to_string(options.initial_model.num_components()) + " components of dimension " +
                                    std::to_string(options.initial_model.dim()) + ", expected " +
                                    std::to_string(num_components) + " of dimension " + std::to_string(data.rows()));
      model = detail::stacked_from_gmm(options.initial_model);
      break;
  }
  GmmFit<Scalar> fit;
  fit.result = detail::run_em(data, model, settings);
  fit.model = detail::gmm_from_stacked(model);
  return fit;
}

/// Fits from a given initial model (EmInit::given with `initial` as the start).
template <typename Scalar>
GmmFit<Scalar> fit_gmm(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                       const GaussianMixture<Scalar>& initial, EmOptions<Scalar> options = {}) {
  options.init = EmInit::given;
  options.initial_model = initial;
  return fit_gmm(data, initial.num_components(), options);
}

/// Total log-likelihood Σ_n ln Σ_i π_i N(x_n | μ_i, Σ_i) of `data` (D×N) under `model` (log-sum-exp).
/// Throws std::invalid_argument on a size mismatch or an invalid model.
template <typename Scalar>
Scalar log_likelihood(const GaussianMixture<Scalar>& model, const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data) {
  model.validate("log_likelihood");
  if (model.dim() != data.rows())
    throw std::invalid_argument("log_likelihood: data has " + std::to_string(data.rows()) + " rows, the model dimension " +
                                std::to_string(model.dim()));
  const auto stacked = detail::stacked_from_gmm(model);
  detail::EmEngine<Scalar> engine(data, 1, model.dim(), model.num_components());
  Scalar avg(0);
  std::string message;
  if (!engine.expectation(stacked, avg, message)) return -Eigen::NumTraits<Scalar>::infinity();
  return avg * static_cast<Scalar>(data.cols());
}

}  // namespace rlfd
