#pragma once
/// \file
/// Model selection by the Bayesian information criterion: BIC = −2·LL + n_params·ln(N) with
/// n_params = (K−1) + K·P·(D + D(D+1)/2) (scikit-learn's count for P = 1). A sweep fits every K of a
/// range, reports the whole curve and picks the minimum.

#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// Free parameters of a K-component (TP-)GMM with full covariances: (K−1) + K·P·(D + D(D+1)/2).
inline long long mixture_num_parameters(int num_components, int dim, int num_frames = 1) noexcept {
  const long long k = num_components, d = dim, p = num_frames;
  return (k - 1) + k * p * (d + d * (d + 1) / 2);
}

/// BIC = −2·LL + n_params·ln(N), LL the total log-likelihood of N samples.
template <typename Scalar>
Scalar bic(Scalar total_log_likelihood, long long num_parameters, Eigen::Index num_samples) noexcept {
  using std::log;
  return Scalar(-2) * total_log_likelihood +
         static_cast<Scalar>(num_parameters) * log(static_cast<Scalar>(num_samples));
}

/// The BIC curve of a sweep over K.
template <typename Scalar>
struct BicCurve {
  std::vector<int> num_components;     ///< the K values, in order
  std::vector<Scalar> log_likelihood;  ///< total LL of each fit
  std::vector<long long> num_parameters;
  std::vector<Scalar> bic;
  std::vector<EmStatus> status;  ///< EM status of each fit (degenerate fits are never picked)
  std::vector<int> iterations;
  int best_num_components = 0;  ///< argmin of the BIC over non-degenerate fits
  std::size_t best_index = 0;
};

/// Result of select_gmm_components.
template <typename Scalar>
struct GmmSelection {
  BicCurve<Scalar> curve;
  GmmFit<Scalar> best;  ///< the fit with the lowest BIC
};

/// Result of select_tpgmm_components.
template <typename Scalar>
struct TpgmmSelection {
  BicCurve<Scalar> curve;
  TpgmmFit<Scalar> best;
};

namespace detail {

inline void check_k_range(int k_min, int k_max, Eigen::Index n, const char* who) {
  if (k_min < 1 || k_max < k_min)
    throw std::invalid_argument(std::string(who) + ": need 1 <= k_min <= k_max, got [" + std::to_string(k_min) + ", " +
                                std::to_string(k_max) + "]");
  if (k_max > n)
    throw std::invalid_argument(std::string(who) + ": k_max (" + std::to_string(k_max) +
                                ") exceeds the number of samples (" + std::to_string(n) + ")");
}

template <typename Scalar, typename Fit, typename FitFn>
void sweep(int k_min, int k_max, Eigen::Index n, int dim, int frames, FitFn&& fit_k, BicCurve<Scalar>& curve, Fit& best,
           const char* who) {
  Scalar best_bic = std::numeric_limits<Scalar>::infinity();
  bool found = false;
  for (int k = k_min; k <= k_max; ++k) {
    Fit f = fit_k(k);
    const long long np = mixture_num_parameters(k, dim, frames);
    const Scalar b = bic(f.result.log_likelihood, np, n);
    curve.num_components.push_back(k);
    curve.log_likelihood.push_back(f.result.log_likelihood);
    curve.num_parameters.push_back(np);
    curve.bic.push_back(b);
    curve.status.push_back(f.result.status);
    curve.iterations.push_back(f.result.iterations);
    if (f.result.status != EmStatus::kDegenerate && b < best_bic) {
      best_bic = b;
      found = true;
      curve.best_num_components = k;
      curve.best_index = curve.bic.size() - 1;
      best = std::move(f);
    }
  }
  if (!found) throw std::runtime_error(std::string(who) + ": every fit of the sweep was degenerate");
}

}  // namespace detail

/// Fits a GMM for every K in [k_min, k_max] (options as for fit_gmm; EmInit::kGiven is not allowed) and
/// picks the K of minimum BIC. Throws std::invalid_argument on a bad range (k_max > N) or bad data.
template <typename Scalar>
GmmSelection<Scalar> select_gmm_components(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int k_min,
                                           int k_max, const EmOptions<Scalar>& options = {}) {
  detail::check_k_range(k_min, k_max, data.cols(), "select_gmm_components");
  if (options.init == EmInit::kGiven)
    throw std::invalid_argument("select_gmm_components: EmInit::kGiven cannot sweep K");
  GmmSelection<Scalar> out;
  detail::sweep<Scalar>(
      k_min, k_max, data.cols(), static_cast<int>(data.rows()), 1, [&](int k) { return fit_gmm(data, k, options); },
      out.curve, out.best, "select_gmm_components");
  return out;
}

/// As select_gmm_components for a TP-GMM on frame data (n_params counts every frame's Gaussians).
template <typename Scalar>
TpgmmSelection<Scalar> select_tpgmm_components(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& frame_data_in, int k_min, int k_max,
    const EmOptions<Scalar>& options = {}) {
  if (frame_data_in.empty()) throw std::invalid_argument("select_tpgmm_components: no task frames");
  detail::check_k_range(k_min, k_max, frame_data_in[0].cols(), "select_tpgmm_components");
  if (options.init == EmInit::kGiven)
    throw std::invalid_argument("select_tpgmm_components: EmInit::kGiven cannot sweep K");
  TpgmmSelection<Scalar> out;
  detail::sweep<Scalar>(
      k_min, k_max, frame_data_in[0].cols(), static_cast<int>(frame_data_in[0].rows()),
      static_cast<int>(frame_data_in.size()), [&](int k) { return fit_tpgmm(frame_data_in, k, options); }, out.curve,
      out.best, "select_tpgmm_components");
  return out;
}

}  // namespace rlfd
