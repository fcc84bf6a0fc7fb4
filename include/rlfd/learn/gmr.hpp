#pragma once
/// \file
/// Gaussian mixture regression (GMR): the conditional of a mixture's output dimensions given its input
/// dimensions — mean, covariance (with the spread of the component means), activations h_i and the
/// derivative of the mean with respect to the input. The prediction is noexcept and allocation-free
/// with a workspace; it is the online step after the product of Gaussians (Eq. 4).

#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/gmm.hpp"

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rlfd {

/// Outcome of a GMR prediction.
enum class GmrStatus {
  kOk,                   ///< regular prediction
  kNoComponentActive,    ///< no component has a finite activation; the output is the mixture's marginal
  kNonFiniteInput,       ///< the input has a NaN or an infinity; the output is the mixture's marginal
  kDegenerateQuaternion  ///< the quaternion block of the mean is (almost) zero and was not re-normalised
};

/// Human-readable name of a GmrStatus.
inline const char* to_string(GmrStatus s) noexcept {
  switch (s) {
    case GmrStatus::kOk: return "ok";
    case GmrStatus::kNoComponentActive: return "no_component_active";
    case GmrStatus::kNonFiniteInput: return "non_finite_input";
    case GmrStatus::kDegenerateQuaternion: return "degenerate_quaternion";
  }
  return "unknown";
}

/// Settings of Gmr.
template <typename Scalar>
struct GmrOptions {
  /// Added to the diagonal of the output covariance (pbdlib's GMR adds 1e-8, its TPGMR demo 1e-4).
  Scalar output_regularization = Scalar(0);
  /// Position, within the output dimensions, of a (w, x, y, z) quaternion block whose mean is
  /// re-normalised after the regression; -1 = none. The covariance stays the Euclidean one.
  int quaternion_output = -1;
};

namespace detail {

/// The regression state of GMR: per component the input mean and Cholesky factor, the regression
/// matrix Σ_OI (Σ_II)⁻¹ and the conditional covariance, and the evaluation (see Gmr). Gmr holds one built
/// once from a mixture and never changed; TpGmr holds its own and refreshes components from the product
/// of frames online (set_component, noexcept and allocation-free).
template <typename Scalar, int InDim = Eigen::Dynamic, int OutDim = Eigen::Dynamic>
class GmrRegression {
 public:
  using InVector = Eigen::Matrix<Scalar, InDim, 1>;
  using OutVector = Eigen::Matrix<Scalar, OutDim, 1>;
  using InMatrix = Eigen::Matrix<Scalar, InDim, InDim>;
  using OutMatrix = Eigen::Matrix<Scalar, OutDim, OutDim>;
  using Jacobian = Eigen::Matrix<Scalar, OutDim, InDim>;  ///< ∂μ̂/∂x
  using InOutMatrix = Eigen::Matrix<Scalar, InDim, OutDim>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  /// Per-call scratch, sized for one Gmr by make_workspace(); reuse it across calls.
  struct Workspace {
    VectorX log_h;              ///< log activations (unnormalised)
    VectorX h;                  ///< activations h_i of the last prediction
    std::vector<OutVector> mu;  ///< conditional means μ̂_i
    std::vector<InVector> y;    ///< whitened inputs L_i⁻¹ (x − μ_i^I)
    InVector d, g;
    OutVector q;
    Eigen::Matrix<Scalar, 4, 4> proj;
  };

  /// Builds the regression for `model` (any fixed or dynamic dimension) with the given input and output
  /// dimension indices (disjoint, in [0, D)). Throws std::invalid_argument on bad indices or a bad model.
  template <int Dim>
  GmrRegression(const GaussianMixture<Scalar, Dim>& model, const std::vector<int>& input_dims,
                const std::vector<int>& output_dims, const GmrOptions<Scalar>& options = {})
      : in_idx_(input_dims), out_idx_(output_dims), options_(options) {
    if (model.num_components() < 1) throw std::invalid_argument("Gmr: the mixture has no components");
    const int d = model.dim();
    check_indices(d);
    leading_input_ = in_idx_.size() == 1 && in_idx_[0] == 0 && static_cast<int>(out_idx_.size()) + 1 == d;
    for (std::size_t j = 0; j < out_idx_.size() && leading_input_; ++j)
      leading_input_ = out_idx_[j] == static_cast<int>(j) + 1;
    allocate(model.num_components());
    for (int i = 0; i < model.num_components(); ++i) {
      if (!set_component(i, model.priors(i), model.means[static_cast<std::size_t>(i)],
                         model.covariances[static_cast<std::size_t>(i)]))
        throw std::invalid_argument(
            "Gmr: component " + std::to_string(i) +
            " has a non-finite mean/covariance or an input covariance that is not positive definite");
    }
  }

  /// Number of components K.
  int num_components() const noexcept { return static_cast<int>(log_c_.size()); }
  /// Number of input dimensions.
  int input_dim() const noexcept { return static_cast<int>(in_idx_.size()); }
  /// Number of output dimensions.
  int output_dim() const noexcept { return static_cast<int>(out_idx_.size()); }
  const GmrOptions<Scalar>& options() const noexcept { return options_; }

  /// A workspace sized for this regression (allocates; call at setup).
  Workspace make_workspace() const {
    Workspace ws;
    const Eigen::Index k = num_components();
    ws.log_h.setZero(k);
    ws.h.setZero(k);
    ws.mu.assign(static_cast<std::size_t>(k), OutVector::Zero(output_dim()));
    ws.y.assign(static_cast<std::size_t>(k), InVector::Zero(input_dim()));
    ws.d.setZero(input_dim());
    ws.g.setZero(input_dim());
    ws.q.setZero(output_dim());
    ws.proj.setZero();
    return ws;
  }

  /// Replaces component i (full-dimension mean and covariance, as in the mixture); noexcept and
  /// allocation-free, for the online product of Gaussians. Returns false (the component is then
  /// inactive) when a value is not finite or the input covariance is not positive definite.
  template <typename DerivedM, typename DerivedC>
  bool set_component(int i, Scalar prior, const Eigen::MatrixBase<DerivedM>& mean,
                     const Eigen::MatrixBase<DerivedC>& cov) noexcept {
    using std::log;
    const std::size_t k = static_cast<std::size_t>(i);
    const Eigen::Index ni = input_dim(), no = output_dim();
    bool finite = true, gathered = false;
    if constexpr (InDim == 1 && OutDim != Eigen::Dynamic) {
      // Input 0, outputs 1..OutDim (time first, as in the paper's [t, x, y, z, q]): contiguous blocks, and one
      // finiteness test over everything read (x − x is 0 for every finite x, NaN otherwise; sums stay 0).
      if (leading_input_ && mean.size() == OutDim + 1 && cov.rows() == OutDim + 1 && cov.cols() == OutDim + 1) {
        mu_in_[k](0) = mean(0);
        chol_in_[k](0, 0) = cov(0, 0);
        reg_t_[k] = cov.template block<1, OutDim>(0, 1);
        mu_out_[k] = mean.template segment<OutDim>(1);
        cov_out_[k] = cov.template block<OutDim, OutDim>(1, 1);
        const Scalar zero = (mean.array() - mean.array()).sum() + (cov.array() - cov.array()).sum();
        finite = zero == Scalar(0);
        gathered = true;
      }
    }
    if (!gathered) {
      for (Eigen::Index r = 0; r < ni; ++r) {
        mu_in_[k](r) = mean(in_idx_[static_cast<std::size_t>(r)]);
        for (Eigen::Index c = 0; c < ni; ++c)
          chol_in_[k](r, c) = cov(in_idx_[static_cast<std::size_t>(r)], in_idx_[static_cast<std::size_t>(c)]);
        for (Eigen::Index c = 0; c < no; ++c)
          reg_t_[k](r, c) = cov(in_idx_[static_cast<std::size_t>(r)], out_idx_[static_cast<std::size_t>(c)]);
      }
      for (Eigen::Index r = 0; r < no; ++r) {
        mu_out_[k](r) = mean(out_idx_[static_cast<std::size_t>(r)]);
        for (Eigen::Index c = 0; c < no; ++c)
          cov_out_[k](r, c) = cov(out_idx_[static_cast<std::size_t>(r)], out_idx_[static_cast<std::size_t>(c)]);
      }
      finite = detail::all_finite(mu_in_[k]) && detail::all_finite(mu_out_[k]) && detail::all_finite(chol_in_[k]) &&
               detail::all_finite(reg_t_[k]) && detail::all_finite(cov_out_[k]);
    }
    valid_[k] = false;
    if (!(prior >= Scalar(0)) || !finite) {
      prior_[k] = Scalar(0);
      return false;
    }
    prior_[k] = prior;
    if (!detail::cholesky_in_place(chol_in_[k])) return false;
    // ln π_i is cached: the online refresh usually passes the same prior again (exact, saves a log).
    if constexpr (std::is_floating_point<Scalar>::value) {
      if (!(prior == log_prior_arg_[k])) {
        log_prior_arg_[k] = prior;
        log_prior_[k] = prior > Scalar(0) ? Scalar(log(prior)) : -std::numeric_limits<Scalar>::infinity();
      }
    } else {  // e.g. autodiff scalars: equal values may carry different derivatives, no caching
      log_prior_[k] = prior > Scalar(0) ? Scalar(log(prior)) : -std::numeric_limits<Scalar>::infinity();
    }
    if constexpr (InDim != Eigen::Dynamic && OutDim != Eigen::Dynamic) {
      // Fixed sizes: the same two triangular solves and the conditional covariance with the reciprocal
      // pivots computed once (multiplications instead of InDim·OutDim divisions each) and cond's lower
      // triangle mirrored. Differs from the generic branch below only by rounding.
      InVector inv_d;
      for (Eigen::Index r = 0; r < InDim; ++r) inv_d(r) = Scalar(1) / chol_in_[k](r, r);
      InOutMatrix& rt = reg_t_[k];
      for (Eigen::Index c = 0; c < OutDim; ++c)
        for (Eigen::Index r = 0; r < InDim; ++r) {
          Scalar acc = rt(r, c);
          for (Eigen::Index q = 0; q < r; ++q) acc -= chol_in_[k](r, q) * rt(q, c);
          rt(r, c) = acc * inv_d(r);
        }
      for (Eigen::Index c = 0; c < OutDim; ++c)
        for (Eigen::Index r = c; r < OutDim; ++r) {
          Scalar acc = cov_out_[k](r, c);
          for (Eigen::Index q = 0; q < InDim; ++q) acc -= rt(q, r) * rt(q, c);
          cond_[k](r, c) = acc;
          cond_[k](c, r) = acc;
        }
      for (Eigen::Index c = 0; c < OutDim; ++c)
        for (Eigen::Index r = InDim - 1; r >= 0; --r) {
          Scalar acc = rt(r, c);
          for (Eigen::Index q = r + 1; q < InDim; ++q) acc -= chol_in_[k](q, r) * rt(q, c);
          rt(r, c) = acc * inv_d(r);
        }
      log_c_[k] = log_prior_[k] - Scalar(0.5) * static_cast<Scalar>(static_cast<int>(ni)) * detail::ln_2pi<Scalar>() -
                  Scalar(0.5) * detail::log_det_from_cholesky(chol_in_[k]);
      valid_[k] = true;
      return true;
    }
    // reg_t = Σ_II⁻¹ Σ_IO (two triangular solves); cond = Σ_OO − Σ_OI Σ_II⁻¹ Σ_IO.
    cond_[k] = cov_out_[k];
    detail::forward_substitute(chol_in_[k], reg_t_[k]);  // L⁻¹ Σ_IO
    for (Eigen::Index c = 0; c < no; ++c)
      for (Eigen::Index r = 0; r < no; ++r) {
        Scalar s(0);
        for (Eigen::Index q = 0; q < ni; ++q) s += reg_t_[k](q, r) * reg_t_[k](q, c);
        cond_[k](r, c) -= s;
      }
    detail::backward_substitute_transposed(chol_in_[k], reg_t_[k]);
    log_c_[k] = log_prior_[k] - Scalar(0.5) * static_cast<Scalar>(static_cast<int>(ni)) * detail::ln_2pi<Scalar>() -
                Scalar(0.5) * detail::log_det_from_cholesky(chol_in_[k]);
    valid_[k] = true;
    return true;
  }

  /// Marks component i inactive (activation 0) until the next set_component(i, ...). noexcept.
  void deactivate_component(int i) noexcept {
    if (i >= 0 && i < num_components()) valid_[static_cast<std::size_t>(i)] = false;
  }
  /// Whether component i takes part in the regression.
  bool component_active(int i) const noexcept { return valid_[static_cast<std::size_t>(i)]; }
  /// ln(π_i N(x | μ_i^I, Σ_i^II)), the unnormalised log activation of component i at x (−inf when inactive).
  /// noexcept; allocation-free for a fixed InDim.
  Scalar log_activation(int i, const InVector& x) const noexcept {
    const std::size_t s = static_cast<std::size_t>(i);
    if (!valid_[s]) return -std::numeric_limits<Scalar>::infinity();
    InVector y = x - mu_in_[s];
    detail::forward_substitute(chol_in_[s], y);
    return log_c_[s] - Scalar(0.5) * y.squaredNorm();
  }
  /// ln(ε/K): a component whose activation is below e^cut of the largest one's gets activation 0.
  Scalar log_cut() const noexcept { return log_cut_; }

  /// GMR at input x: output mean and covariance; activations in ws.h. noexcept, allocation-free.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Workspace& ws) const noexcept {
    return predict_impl<true, false>(x, mean, &covariance, nullptr, ws);
  }

  /// GMR at x with the derivative ∂μ̂/∂x = Σ_i h_i [Σ_i^OI (Σ_i^II)⁻¹ + (μ̂_i − μ̂) g_iᵀ], g_i = −(Σ_i^II)⁻¹(x − μ_i^I)
  /// (usable as feed-forward). With a quaternion block, its rows are those of the re-normalised mean.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Jacobian& dmean_dx,
                    Workspace& ws) const noexcept {
    return predict_impl<true, true>(x, mean, &covariance, &dmean_dx, ws);
  }

  /// GMR mean only.
  GmrStatus predict_mean(const InVector& x, OutVector& mean, Workspace& ws) const noexcept {
    return predict_impl<false, false>(x, mean, nullptr, nullptr, ws);
  }

  /// Offline convenience result of predict(x) (allocates).
  struct Prediction {
    GmrStatus status;
    OutVector mean;
    OutMatrix covariance;
    Jacobian dmean_dx;
    VectorX activations;
  };
  /// Offline convenience: allocates a workspace and returns everything.
  Prediction predict(const InVector& x) const {
    Workspace ws = make_workspace();
    Prediction p;
    p.mean.setZero(output_dim());
    p.covariance.setZero(output_dim(), output_dim());
    p.dmean_dx.setZero(output_dim(), input_dim());
    p.status = predict(x, p.mean, p.covariance, p.dmean_dx, ws);
    p.activations = ws.h;
    return p;
  }

 private:
  void check_indices(int d) const {
    if (in_idx_.empty() || out_idx_.empty())
      throw std::invalid_argument("Gmr: input and output dimensions must be non-empty");
    if (InDim != Eigen::Dynamic && static_cast<int>(in_idx_.size()) != InDim)
      throw std::invalid_argument("Gmr: " + std::to_string(in_idx_.size()) +
                                  " input dimensions given, the type fixes " + std::to_string(InDim));
    if (OutDim != Eigen::Dynamic && static_cast<int>(out_idx_.size()) != OutDim)
      throw std::invalid_argument("Gmr: " + std::to_string(out_idx_.size()) +
                                  " output dimensions given, the type fixes " + std::to_string(OutDim));
    std::vector<int> used(static_cast<std::size_t>(d), 0);
    for (const auto* list : {&in_idx_, &out_idx_})
      for (int v : *list) {
        if (v < 0 || v >= d)
          throw std::invalid_argument("Gmr: dimension index " + std::to_string(v) + " is outside the mixture's " +
                                      std::to_string(d) + " dimensions");
        if (used[static_cast<std::size_t>(v)]++)
          throw std::invalid_argument("Gmr: dimension index " + std::to_string(v) + " is used twice");
      }
    if (options_.quaternion_output >= 0 && options_.quaternion_output + 4 > static_cast<int>(out_idx_.size()))
      throw std::invalid_argument("Gmr: quaternion_output " + std::to_string(options_.quaternion_output) +
                                  " needs 4 output dimensions from there, only " + std::to_string(out_idx_.size()) +
                                  " outputs");
    if (!(options_.output_regularization >= Scalar(0)))
      throw std::invalid_argument("Gmr: output_regularization must be >= 0");
  }

  void allocate(int k) {
    const Eigen::Index ni = static_cast<Eigen::Index>(in_idx_.size()), no = static_cast<Eigen::Index>(out_idx_.size());
    const std::size_t kk = static_cast<std::size_t>(k);
    mu_in_.assign(kk, InVector::Zero(ni));
    mu_out_.assign(kk, OutVector::Zero(no));
    chol_in_.assign(kk, InMatrix::Zero(ni, ni));
    reg_t_.assign(kk, InOutMatrix::Zero(ni, no));
    cond_.assign(kk, OutMatrix::Zero(no, no));
    cov_out_.assign(kk, OutMatrix::Zero(no, no));
    log_c_.assign(kk, Scalar(0));
    log_prior_.assign(kk, Scalar(0));
    log_prior_arg_.assign(kk, Scalar(-1));  // never a valid prior: the first call computes
    {
      using std::log;
      log_cut_ = Scalar(log(std::numeric_limits<Scalar>::epsilon() / static_cast<Scalar>(k)));
    }
    prior_.assign(kk, Scalar(0));
    valid_.assign(kk, false);
  }

  /// The mixture's marginal over the outputs: the safe output when GMR cannot be evaluated.
  void marginal(OutVector& mean, OutMatrix* cov, Jacobian* jac, Workspace& ws) const noexcept {
    Scalar total(0);
    const Eigen::Index k = num_components();
    for (Eigen::Index i = 0; i < k; ++i)
      total += valid_[static_cast<std::size_t>(i)] ? prior_[static_cast<std::size_t>(i)] : Scalar(0);
    for (Eigen::Index i = 0; i < k; ++i)
      ws.h(i) = (total > Scalar(0) && valid_[static_cast<std::size_t>(i)]) ? prior_[static_cast<std::size_t>(i)] / total
                                                                           : Scalar(0);
    mean.setZero();
    for (Eigen::Index i = 0; i < k; ++i) mean += ws.h(i) * mu_out_[static_cast<std::size_t>(i)];
    if (cov) {
      cov->setZero();
      for (Eigen::Index i = 0; i < k; ++i) {
        const Scalar w = ws.h(i);
        if (w == Scalar(0)) continue;
        ws.q = mu_out_[static_cast<std::size_t>(i)] - mean;
        *cov += w * cov_out_[static_cast<std::size_t>(i)];
        add_outer(*cov, w, ws.q);
      }
      cov->diagonal().array() += options_.output_regularization;
    }
    if (jac) jac->setZero();
  }

  static void add_outer(OutMatrix& m, Scalar w, const OutVector& v) noexcept {
    for (Eigen::Index c = 0; c < v.size(); ++c) {
      const Scalar wc = w * v(c);
      for (Eigen::Index r = 0; r < v.size(); ++r) m(r, c) += wc * v(r);
    }
  }

  template <bool WithCov, bool WithJac>
  GmrStatus predict_impl(const InVector& x, OutVector& mean, OutMatrix* cov, Jacobian* jac,
                         Workspace& ws) const noexcept {
    using std::exp;
    using std::sqrt;
    const Eigen::Index k = num_components();
    const Eigen::Index ni = input_dim(), no = output_dim();
    if (!detail::all_finite(x)) {
      marginal(mean, cov, jac, ws);
      return GmrStatus::kNonFiniteInput;
    }
    Scalar max_log = -std::numeric_limits<Scalar>::infinity();
    for (Eigen::Index i = 0; i < k; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      if (!valid_[s]) {
        ws.log_h(i) = -std::numeric_limits<Scalar>::infinity();
        continue;
      }
      ws.y[s] = x - mu_in_[s];
      detail::forward_substitute(chol_in_[s], ws.y[s]);
      ws.log_h(i) = log_c_[s] - Scalar(0.5) * ws.y[s].squaredNorm();
      if (ws.log_h(i) > max_log) max_log = ws.log_h(i);
    }
    if (!(max_log > -std::numeric_limits<Scalar>::infinity()) || !(max_log < std::numeric_limits<Scalar>::infinity())) {
      marginal(mean, cov, jac, ws);
      return GmrStatus::kNoComponentActive;
    }
    // Deviation: activations by log-sum-exp (pbdlib divides densities plus realmin; identical unless they underflow).
    Scalar sum(0);
    const Scalar cut = log_cut_;  // ln(ε/K), precomputed
    for (Eigen::Index i = 0; i < k; ++i) {
      const Scalar diff = ws.log_h(i) - max_log;
      ws.h(i) = diff < cut ? Scalar(0) : exp(diff);  // no exp on the (slow) underflow path
      sum += ws.h(i);
    }
    ws.h /= sum;
    // Components with a negligible activation (below ε/K of the total) are skipped: the outputs change by
    // less than a rounding error, and usually only a few of the K components matter at one input.
    const Scalar negligible = std::numeric_limits<Scalar>::epsilon() / static_cast<Scalar>(static_cast<int>(k));
    for (Eigen::Index i = 0; i < k; ++i)
      if (ws.h(i) < negligible) ws.h(i) = Scalar(0);
    mean.setZero();
    for (Eigen::Index i = 0; i < k; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      if (ws.h(i) == Scalar(0)) continue;
      ws.d = x - mu_in_[s];
      ws.mu[s] = mu_out_[s];
      if constexpr (OutDim != Eigen::Dynamic && InDim != Eigen::Dynamic) {
        ws.mu[s].noalias() += reg_t_[s].transpose() * ws.d;
      } else {
        for (Eigen::Index c = 0; c < no; ++c) {
          Scalar acc(0);
          for (Eigen::Index r = 0; r < ni; ++r) acc += reg_t_[s](r, c) * ws.d(r);
          ws.mu[s](c) += acc;
        }
      }
      mean += ws.h(i) * ws.mu[s];
    }
    if (WithCov) {
      if constexpr (OutDim != Eigen::Dynamic) {
        // Lower triangle only, one fused pass per active component (entry (r, c) += w Σcond_rc + (w q_c) q_r),
        // then mirrored: half the work of the full symmetric update and no out-of-line Eigen loops.
        Scalar* out = cov->data();
        for (Eigen::Index e = 0; e < Eigen::Index{OutDim} * OutDim; ++e) out[e] = Scalar(0);
        for (Eigen::Index i = 0; i < k; ++i) {
          const std::size_t s = static_cast<std::size_t>(i);
          const Scalar w = ws.h(i);
          if (w == Scalar(0)) continue;
          ws.q = ws.mu[s] - mean;
          const Scalar* cd = cond_[s].data();
          for (Eigen::Index c = 0; c < OutDim; ++c) {
            const Scalar wq = w * ws.q(c);
            for (Eigen::Index r = c; r < OutDim; ++r) out[r + OutDim * c] += w * cd[r + OutDim * c] + wq * ws.q(r);
          }
        }
        for (Eigen::Index c = 0; c < OutDim; ++c) {
          out[c + OutDim * c] += options_.output_regularization;
          for (Eigen::Index r = c + 1; r < OutDim; ++r) out[c + OutDim * r] = out[r + OutDim * c];
        }
      } else {
        cov->setZero();
        for (Eigen::Index i = 0; i < k; ++i) {
          const std::size_t s = static_cast<std::size_t>(i);
          const Scalar w = ws.h(i);
          if (w == Scalar(0)) continue;
          ws.q = ws.mu[s] - mean;
          *cov += w * cond_[s];
          add_outer(*cov, w, ws.q);
        }
        cov->diagonal().array() += options_.output_regularization;
      }
    }
    if (WithJac) {
      jac->setZero();
      for (Eigen::Index i = 0; i < k; ++i) {
        const std::size_t s = static_cast<std::size_t>(i);
        const Scalar w = ws.h(i);
        if (w == Scalar(0)) continue;
        ws.g = ws.y[s];
        detail::backward_substitute_transposed(chol_in_[s], ws.g);  // Σ_II⁻¹ (x − μ_I) = −g_i
        ws.q = ws.mu[s] - mean;
        for (Eigen::Index c = 0; c < ni; ++c)
          for (Eigen::Index r = 0; r < no; ++r) (*jac)(r, c) += w * (reg_t_[s](c, r) - ws.q(r) * ws.g(c));
      }
    }
    if constexpr (OutDim == Eigen::Dynamic || OutDim >= 4) {
      if (options_.quaternion_output >= 0) return normalize_quaternion<WithJac>(mean, jac, ws);
    }
    return GmrStatus::kOk;
  }

  template <bool WithJac>
  GmrStatus normalize_quaternion(OutVector& mean, Jacobian* jac, Workspace& ws) const noexcept {
    const Eigen::Index ni = input_dim();
    {
      using std::sqrt;
      const Eigen::Index q0 = options_.quaternion_output;
      if (q0 < 0 || q0 + 4 > mean.size()) return GmrStatus::kOk;  // validated at construction
      Scalar n2(0);
      for (Eigen::Index r = 0; r < 4; ++r) n2 += mean(q0 + r) * mean(q0 + r);
      const Scalar n = sqrt(n2);
      if (!(n > Scalar(64) * std::numeric_limits<Scalar>::epsilon())) return GmrStatus::kDegenerateQuaternion;
      for (Eigen::Index r = 0; r < 4; ++r) mean(q0 + r) /= n;
      if (WithJac) {
        // d(q/‖q‖) = (I − q̂ q̂ᵀ) dq / ‖q‖
        for (int r = 0; r < 4; ++r)
          for (int c = 0; c < 4; ++c)
            ws.proj(r, c) = ((r == c ? Scalar(1) : Scalar(0)) - mean(q0 + r) * mean(q0 + c)) / n;
        for (Eigen::Index c = 0; c < ni; ++c) {
          Eigen::Matrix<Scalar, 4, 1> col;
          for (int r = 0; r < 4; ++r) col(r) = (*jac)(q0 + r, c);
          for (int r = 0; r < 4; ++r) {
            Scalar acc(0);
            for (int q = 0; q < 4; ++q) acc += ws.proj(r, q) * col(q);
            (*jac)(q0 + r, c) = acc;
          }
        }
      }
    }
    return GmrStatus::kOk;
  }

  std::vector<int> in_idx_, out_idx_;
  bool leading_input_ = false;  ///< input {0}, outputs {1, ..., D − 1}: set_component copies blocks
  GmrOptions<Scalar> options_;
  std::vector<InVector> mu_in_;
  std::vector<OutVector> mu_out_;
  std::vector<InMatrix> chol_in_;
  std::vector<InOutMatrix> reg_t_;
  std::vector<OutMatrix> cond_, cov_out_;
  std::vector<Scalar> log_c_, prior_;
  std::vector<Scalar> log_prior_, log_prior_arg_;  ///< cached ln π_i and the π_i it was computed for
  Scalar log_cut_ = Scalar(0);  ///< ln(ε/K): activations below e^cut of the largest are not exponentiated
  std::vector<bool> valid_;
};

}  // namespace detail

/// GMR from the input dimensions to the output dimensions of a Gaussian mixture.
/// For each component, h_i(x) ∝ π_i N(x | μ_i^I, Σ_i^II), μ̂_i(x) = μ_i^O + Σ_i^OI (Σ_i^II)⁻¹ (x − μ_i^I),
/// Σ_i^cond = Σ_i^OO − Σ_i^OI (Σ_i^II)⁻¹ Σ_i^IO; the output is μ̂ = Σ h_i μ̂_i and
/// Σ̂ = Σ h_i (Σ_i^cond + μ̂_i μ̂_iᵀ) − μ̂ μ̂ᵀ (evaluated as Σ h_i (Σ_i^cond + (μ̂_i − μ̂)(μ̂_i − μ̂)ᵀ)).
/// The model never changes after construction; predict is const, noexcept and allocation-free with a
/// workspace from make_workspace().
template <typename Scalar, int InDim = Eigen::Dynamic, int OutDim = Eigen::Dynamic>
class Gmr {
 public:
  using Regression = detail::GmrRegression<Scalar, InDim, OutDim>;
  using InVector = typename Regression::InVector;
  using OutVector = typename Regression::OutVector;
  using InMatrix = typename Regression::InMatrix;
  using OutMatrix = typename Regression::OutMatrix;
  using Jacobian = typename Regression::Jacobian;  ///< ∂μ̂/∂x
  using VectorX = typename Regression::VectorX;
  using Workspace = typename Regression::Workspace;
  using Prediction = typename Regression::Prediction;

  /// Builds the regression for `model` (any fixed or dynamic dimension) with the given input and output
  /// dimension indices (disjoint, in [0, D)). Throws std::invalid_argument on bad indices or a bad model.
  template <int Dim>
  Gmr(const GaussianMixture<Scalar, Dim>& model, const std::vector<int>& input_dims,
      const std::vector<int>& output_dims, const GmrOptions<Scalar>& options = {})
      : regression_(model, input_dims, output_dims, options) {}

  /// Number of components K.
  int num_components() const noexcept { return regression_.num_components(); }
  /// Number of input dimensions.
  int input_dim() const noexcept { return regression_.input_dim(); }
  /// Number of output dimensions.
  int output_dim() const noexcept { return regression_.output_dim(); }
  const GmrOptions<Scalar>& options() const noexcept { return regression_.options(); }
  /// A workspace sized for this regression (allocates; call at setup).
  Workspace make_workspace() const { return regression_.make_workspace(); }
  /// Whether component i takes part in the regression (its input covariance is positive definite).
  bool component_active(int i) const noexcept { return regression_.component_active(i); }
  /// ln(π_i N(x | μ_i^I, Σ_i^II)), the unnormalised log activation of component i at x (−inf when inactive).
  Scalar log_activation(int i, const InVector& x) const noexcept { return regression_.log_activation(i, x); }
  /// ln(ε/K): a component whose activation is below e^cut of the largest one's gets activation 0.
  Scalar log_cut() const noexcept { return regression_.log_cut(); }

  /// GMR at input x: output mean and covariance; activations in ws.h. noexcept, allocation-free.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Workspace& ws) const noexcept {
    return regression_.predict(x, mean, covariance, ws);
  }
  /// GMR at x with the derivative ∂μ̂/∂x = Σ_i h_i [Σ_i^OI (Σ_i^II)⁻¹ + (μ̂_i − μ̂) g_iᵀ], g_i = −(Σ_i^II)⁻¹(x − μ_i^I)
  /// (usable as feed-forward). With a quaternion block, its rows are those of the re-normalised mean.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Jacobian& dmean_dx,
                    Workspace& ws) const noexcept {
    return regression_.predict(x, mean, covariance, dmean_dx, ws);
  }
  /// GMR mean only.
  GmrStatus predict_mean(const InVector& x, OutVector& mean, Workspace& ws) const noexcept {
    return regression_.predict_mean(x, mean, ws);
  }
  /// Offline convenience: allocates a workspace and returns everything.
  Prediction predict(const InVector& x) const { return regression_.predict(x); }

 private:
  Regression regression_;
};

}  // namespace rlfd
