#pragma once
/// \file
/// DTW with learned weights, the paper's "similarity metric" (Eqs. 1–3 iterated): equal weights →
/// reference (Eq. 3) → alignment → time-input GMM and GMR on the aligned set → new weights from the GMR
/// inverse covariance (Eq. 2) → repeat.

#include "rlfd/core/quaternion.hpp"
#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// Settings of learn_dtw_weights.
template <typename Scalar>
struct DtwLearnedWeightsOptions {
  DtwBatchOptions batch;   ///< band, threads, symmetry for every DTW of the loop
  int num_components = 5;  ///< K of the time-input GMM fitted on the aligned set
  /// EM settings of that fit; the default initialises by time bins on row 0 (the phase).
  EmOptions<Scalar> em = default_em();
  Scalar weight_tolerance = Scalar(1e-3);  ///< stop when max_n |Δalpha_n| is below this ...
  int max_iterations = 10;                 ///< ... and the reference is unchanged, or after this many rounds

  /// EM settings used by default: time-bin initialisation on the phase row, 1e-6 regularisation.
  static EmOptions<Scalar> default_em() {
    EmOptions<Scalar> o;
    o.init = EmInit::kTimeBins;
    o.time_row = 0;
    return o;
  }
};

/// How the loop ended.
enum class DtwLearnedWeightsStatus {
  kConverged,      ///< reference unchanged and weights changed less than the tolerance
  kMaxIterations,  ///< the iteration cap was reached first
};

/// One round of the loop.
template <typename Scalar>
struct DtwLearnedWeightsIteration {
  Eigen::Index reference = 0;                           ///< chosen with the weights of the previous round
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> similarity;  ///< Eq. (3) scores of this round
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> alpha;       ///< new weights on the reference's samples
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> beta;
  Scalar weight_change = Scalar(0);  ///< max_n |alpha_new − alpha_used| on the reference's samples
  EmStatus em_status = EmStatus::kConverged;
  int em_iterations = 0;
  int gmr_fallbacks = 0;  ///< samples where GMR failed and equal weights were used
};

/// Result of learn_dtw_weights. Everything but `history` comes from the final weights (those of the last
/// round's Eq. 2): the reference chosen with them (Eq. 3), its similarity scores, its weights, and the
/// alignment and paths computed with those weights — one consistent set however the loop stopped.
template <typename Scalar>
struct DtwLearnedWeightsResult {
  DtwLearnedWeightsStatus status = DtwLearnedWeightsStatus::kMaxIterations;
  int iterations = 0;                                   ///< rounds run (GMM fits)
  Eigen::Index reference = 0;                           ///< the reference chosen with the final weights
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> similarity;  ///< Eq. (3) scores with the final weights
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> alpha;       ///< the final weights on the reference's samples
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> beta;        ///< (alpha + beta = 1)
  /// Demonstrations aligned onto the reference's time base (8 × N_ref each) with alpha and beta.
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> aligned;
  std::vector<std::vector<DtwPair>> paths;  ///< the paths of that alignment (i_ref, j_demo)
  std::vector<DtwLearnedWeightsIteration<Scalar>> history;
};

namespace detail {

/// Phase s_n = (t_n − t_0) / (t_N−1 − t_0) of a pose demonstration (time row 0); a single sample has s = 0.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, 1> dtw_phase(const DtwMatrixX<Scalar>& demo, std::size_t index) {
  const Eigen::Index n = demo.cols();
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> s(n);
  if (n == 1) {
    s(0) = Scalar(0);
    return s;
  }
  const Scalar t0 = demo(kPoseTimeRow, 0);
  const Scalar span = demo(kPoseTimeRow, n - 1) - t0;
  for (Eigen::Index k = 1; k < n; ++k) {
    if (!(demo(kPoseTimeRow, k) > demo(kPoseTimeRow, k - 1))) {
      std::ostringstream os;
      os << "learn_dtw_weights: demonstration " << index << ", sample " << k
         << ": time does not increase (t = " << demo(kPoseTimeRow, k) << " after " << demo(kPoseTimeRow, k - 1) << ")";
      throw std::invalid_argument(os.str());
    }
  }
  for (Eigen::Index k = 0; k < n; ++k) s(k) = (demo(kPoseTimeRow, k) - t0) / span;
  return s;
}

/// Eq. (2): alpha*, beta* = mean of the diagonal of Σ⁻¹ over the position / orientation dimensions,
/// normalised to alpha + beta = 1. Returns false (and leaves alpha = beta = 1/2) if Σ is not usable.
template <typename Scalar>
bool dtw_weights_from_covariance(const Eigen::Matrix<Scalar, 6, 6>& sigma, Scalar& alpha, Scalar& beta) {
  alpha = Scalar(0.5);
  beta = Scalar(0.5);
  const Eigen::LLT<Eigen::Matrix<Scalar, 6, 6>> llt(sigma);
  if (llt.info() != Eigen::Success) return false;
  const Eigen::Matrix<Scalar, 6, 6> precision = llt.solve(Eigen::Matrix<Scalar, 6, 6>::Identity());
  const Scalar a = precision.diagonal().template head<3>().mean();
  const Scalar b = precision.diagonal().template tail<3>().mean();
  if (!(a > Scalar(0)) || !(b > Scalar(0)) || !detail::is_finite_value(a) || !detail::is_finite_value(b)) return false;
  alpha = a / (a + b);
  beta = b / (a + b);
  return true;
}

}  // namespace detail

/// The learned-weights loop (the paper's similarity metric, Eqs. 1–3). Demonstrations are 8×N_d pose
/// sequences [t, x, y, z, qw, qx, qy, qz] with increasing time.
///  1. Weights start equal (alpha = beta = 1/2 at every sample of every demonstration).
///  2. The reference is chosen by Eq. (3) (select_reference_pose; DTW(i, j) uses i's weights).
///  3. Every demonstration is aligned onto the reference (align_pose with the reference's weights).
///  4. A K-component GMM is fitted to the aligned samples [s, x, y, z, r], s the reference's phase,
///     r = log(q_ref(s)⁻¹ ⊗ q) the rotation vector relative to the reference's orientation, and GMR
///     from s gives Σ(s) (6×6).
///  5. New weights by Eq. (2) from Σ(s)⁻¹, evaluated at the phase of every sample of every demonstration.
///  6. Stop when the reference is unchanged and max |Δalpha| on the reference's samples < tolerance, or
///     after max_iterations rounds.
///  7. Choose the reference and align once more with the final weights, so that the result's reference,
///     similarity, weights, alignment and paths belong together (a further round would start the same way).
/// Deviation: the paper fits the GMM on the quaternion itself; the unit-norm constraint makes a 4-D
/// quaternion covariance (nearly) singular along q, so Σ⁻¹ would be dominated by regularisation. The
/// orientation is expressed as a 3-D rotation vector in radians (the unit of θ in Eq. 1) instead.
/// Deviation: GMR is conditioned on the normalised phase s ∈ [0, 1] rather than raw time, so that the
/// weights transfer to demonstrations of other durations (needed for Eq. 3 with learned weights).
/// Throws std::invalid_argument on bad demonstrations or options (naming them).
template <typename Scalar>
DtwLearnedWeightsResult<Scalar> learn_dtw_weights(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& demos,
    const DtwLearnedWeightsOptions<Scalar>& options = {}) {
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using Index = Eigen::Index;
  detail::check_demo_set<Scalar>(demos, "learn_dtw_weights", kPoseRows);
  if (options.max_iterations < 1) {
    throw std::invalid_argument("learn_dtw_weights: max_iterations must be >= 1 (got " +
                                std::to_string(options.max_iterations) + ")");
  }
  if (!(options.weight_tolerance >= Scalar(0))) {
    throw std::invalid_argument("learn_dtw_weights: weight_tolerance must be >= 0");
  }
  const std::size_t count = demos.size();
  std::vector<VectorX> phase(count);
  for (std::size_t d = 0; d < count; ++d) phase[d] = detail::dtw_phase<Scalar>(demos[d], d);

  std::vector<VectorX> alpha(count), beta(count);
  for (std::size_t d = 0; d < count; ++d) {
    alpha[d] = VectorX::Constant(demos[d].cols(), Scalar(0.5));
    beta[d] = VectorX::Constant(demos[d].cols(), Scalar(0.5));
  }

  DtwLearnedWeightsResult<Scalar> result;
  Index previous_reference = -1;
  for (int it = 0;; ++it) {
    // Steps 2-3 with the current weights; after the last round (step 6) they make the result (step 7).
    const DtwReferenceChoice<Scalar> choice = select_reference_pose<Scalar>(demos, alpha, beta, options.batch);
    const Index r = choice.reference;
    const auto rs = static_cast<std::size_t>(r);
    DtwAlignment<Scalar> alignment = align_pose<Scalar>(demos, r, alpha[rs], beta[rs], options.batch);
    if (it == options.max_iterations || result.status == DtwLearnedWeightsStatus::kConverged) {
      result.reference = r;
      result.similarity = choice.similarity;
      result.alpha = alpha[rs];
      result.beta = beta[rs];
      result.aligned = std::move(alignment.aligned);
      result.paths = std::move(alignment.paths);
      break;
    }
    DtwLearnedWeightsIteration<Scalar> round;

    // Aligned data set: [s, x, y, z, rotation vector relative to the reference], one column per sample.
    const MatrixX& ref = demos[rs];
    const Index n_ref = ref.cols();
    MatrixX data(7, n_ref * static_cast<Index>(count));
    for (std::size_t d = 0; d < count; ++d) {
      const MatrixX& a = alignment.aligned[d];
      for (Index n = 0; n < n_ref; ++n) {
        const Index c = static_cast<Index>(d) * n_ref + n;
        data(0, c) = phase[rs](n);
        data.template block<3, 1>(1, c) = a.template block<3, 1>(kPosePositionRow, n);
        const Quaternion<Scalar> q_ref = ref.template block<4, 1>(kPoseQuaternionRow, n);
        const Quaternion<Scalar> q = a.template block<4, 1>(kPoseQuaternionRow, n);
        data.template block<3, 1>(4, c) = quat_log(quat_multiply(quat_conjugate(q_ref), q));
      }
    }
    const int k = std::min<int>(options.num_components, static_cast<int>(data.cols()));
    const GmmFit<Scalar> fit = fit_gmm<Scalar>(data, k, options.em);
    round.em_status = fit.result.status;
    round.em_iterations = fit.result.iterations;
    // Dynamic sizes: Gmr<Scalar, 1, 6> trips a GCC 12 -Warray-bounds false positive in gmr.hpp's
    // (unused here) quaternion re-normalisation at -O3.
    const Gmr<Scalar> gmr(fit.model, std::vector<int>{0}, std::vector<int>{1, 2, 3, 4, 5, 6});
    auto ws = gmr.make_workspace();
    VectorX x(1);
    VectorX mean(6);
    MatrixX sigma(6, 6);

    std::vector<VectorX> new_alpha(count), new_beta(count);
    for (std::size_t d = 0; d < count; ++d) {
      new_alpha[d].resize(demos[d].cols());
      new_beta[d].resize(demos[d].cols());
      for (Index n = 0; n < demos[d].cols(); ++n) {
        x(0) = phase[d](n);
        Scalar a = Scalar(0.5);
        Scalar b = Scalar(0.5);
        const GmrStatus status = gmr.predict(x, mean, sigma, ws);
        if (status != GmrStatus::kOk ||
            !detail::dtw_weights_from_covariance<Scalar>(Eigen::Matrix<Scalar, 6, 6>(sigma), a, b)) {
          ++round.gmr_fallbacks;
        }
        new_alpha[d](n) = a;
        new_beta[d](n) = b;
      }
    }

    round.reference = r;
    round.similarity = choice.similarity;
    round.alpha = new_alpha[rs];
    round.beta = new_beta[rs];
    round.weight_change = (new_alpha[rs] - alpha[rs]).cwiseAbs().maxCoeff();
    const bool converged = r == previous_reference && round.weight_change < options.weight_tolerance;
    result.history.push_back(round);
    result.iterations = it + 1;
    alpha = std::move(new_alpha);
    beta = std::move(new_beta);
    previous_reference = r;
    if (converged) result.status = DtwLearnedWeightsStatus::kConverged;
  }
  return result;
}

}  // namespace rlfd
