#pragma once
/// \file
/// The settings and the outcome of expectation–maximisation, shared by fit_gmm (learn/gmm.hpp) and
/// fit_tpgmm (learn/tpgmm.hpp): how EM starts (k-means++, time bins, a given model), when it stops, and
/// what it reports.

#include "rlfd/learn/gaussian_mixture.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace rlfd {

/// How EM is initialised.
enum class EmInit {
  kKmeans,          ///< k-means++ clustering of the (stacked) data, several restarts (default)
  kTimeBins,        ///< K equal time bins over `time_row`; every sample is binned (last bin closed)
  kTimeBinsPbdlib,  ///< pbdlib's exact binning: half-open bins, samples at the maximum time are dropped
  kGiven            ///< start from a given model
};

/// Outcome of an EM run.
enum class EmStatus {
  kConverged,      ///< the average log-likelihood gained less than the tolerance
  kMaxIterations,  ///< the iteration cap was reached first
  kDegenerate  ///< a component collapsed or a covariance lost positive definiteness; the last valid model is returned
};

/// Human-readable name of an EmStatus.
inline const char* to_string(EmStatus s) noexcept {
  switch (s) {
    case EmStatus::kConverged: return "converged";
    case EmStatus::kMaxIterations: return "max_iterations";
    case EmStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

/// Numerical outcome of EM (not an exception: a fit that hit its cap says so here).
template <typename Scalar>
struct EmResult {
  EmStatus status = EmStatus::kConverged;
  int iterations = 0;                          ///< M-steps performed
  Scalar log_likelihood = Scalar(0);           ///< total log-likelihood Σ_n ln p(x_n) of the returned model
  Scalar average_log_likelihood = Scalar(0);   ///< log_likelihood / N
  std::vector<Scalar> log_likelihood_history;  ///< average LL of the parameters before each M-step
  std::string message;                         ///< what went wrong when status == degenerate
};

/// Settings of EM (fit_gmm and fit_tpgmm). Defaults: regularisation 1e-6·I, tolerance 1e-4 on the gain
/// of the average log-likelihood, 5..200 iterations, k-means++ initialisation.
template <typename Scalar>
struct EmOptions {
  Scalar regularization = Scalar(1e-6);       ///< added to every covariance's diagonal after each M-step
  Scalar tolerance = Scalar(1e-4);            ///< stop when the average log-likelihood gains less than this
  int min_iterations = 5;                     ///< M-steps before the tolerance is checked
  int max_iterations = 200;                   ///< M-step cap
  EmInit init = EmInit::kKmeans;              ///< initialisation
  std::uint64_t seed = 1;                     ///< seed of the k-means++ initialisation
  int kmeans_restarts = 3;                    ///< k-means restarts in the initialisation
  int time_row = 0;                           ///< the time row for time-based initialisation
  Scalar init_regularization = Scalar(1e-6);  ///< added to the initial covariances
  GaussianMixture<Scalar> initial_model;      ///< the start for EmInit::kGiven (fit_gmm)

  /// pbdlib's EM_GMM settings: time-based init (its binning), 1e-4 regularisation, LL gain < 1e-4, EM stops
  /// at the first iteration n > 5 with a small gain, at most 99 M-steps (its nbMaxSteps − 1).
  static EmOptions pbdlib_gmm() {
    EmOptions o;
    o.regularization = Scalar(1e-4);
    o.tolerance = Scalar(1e-4);
    o.min_iterations = 6;
    o.max_iterations = 99;
    o.init = EmInit::kTimeBinsPbdlib;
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

}  // namespace rlfd
