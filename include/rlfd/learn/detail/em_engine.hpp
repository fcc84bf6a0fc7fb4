#pragma once
/// \file
/// The EM engine shared by the GMM (P = 1) and the TP-GMM (P frames). The data of one sample is the
/// stack of its P frame views [X_1; …; X_P] (P·D rows); a component is one Gaussian per frame with a
/// shared prior, i.e. a Gaussian over the stack with a block-diagonal covariance, so that the
/// likelihood of sample n under component i is π_i ∏_p N(X_p,n | μ_i^p, Σ_i^p).

#include "rlfd/learn/detail/em_exp.hpp"
#include "rlfd/learn/detail/em_kernels.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/em.hpp"
#include "rlfd/learn/kmeans.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rlfd {

namespace detail {

/// A mixture over P stacked blocks of D dimensions with block-diagonal covariances.
template <typename Scalar>
struct StackedMixture {
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  int K = 0, P = 1, D = 0;
  VectorX priors;                    // K
  MatrixX means;                     // (P·D) × K
  std::vector<MatrixX> covariances;  // K·P, index i·P + p, each D × D

  void resize(int k, int p, int d) {
    K = k;
    P = p;
    D = d;
    priors.setZero(k);
    means.setZero(static_cast<Eigen::Index>(p) * d, k);
    covariances.assign(static_cast<std::size_t>(k) * static_cast<std::size_t>(p), MatrixX::Zero(d, d));
  }
  MatrixX& cov(int i, int p) { return covariances[static_cast<std::size_t>(i * P + p)]; }
  const MatrixX& cov(int i, int p) const { return covariances[static_cast<std::size_t>(i * P + p)]; }
};

/// Settings the engine needs (a flat copy of the public options).
template <typename Scalar>
struct EmSettings {
  Scalar regularization;
  Scalar tolerance;
  int min_iterations;
  int max_iterations;
};

/// E-step and M-step on a fixed data block, with buffers reused across iterations. Work is done on
/// column chunks that stay in cache: the E-step whitens a chunk for all components with one matrix
/// product per frame (stacked L_i⁻¹, K·D × D), the M-step forms all components' weighted second
/// moments with one matrix product per frame and chunk.
template <typename Scalar>
class EmEngine {
 public:
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using RowMatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using RowVectorX = Eigen::Matrix<Scalar, 1, Eigen::Dynamic>;

  EmEngine(const MatrixX& data, int num_frames, int dim, int num_components)
      : x_(data), P_(num_frames), D_(dim), K_(num_components), N_(data.cols()) {
    const Eigen::Index kd = static_cast<Eigen::Index>(K_) * D_;
    if (!kFeaturePath) resp_.resize(K_, N_);
    chunk_ = std::min<Eigen::Index>(N_, kChunk);
    y_.resize(kd, chunk_);
    colmax_.resize(std::max(chunk_, kEmFeatureChunk));
    colsum_.resize(std::max(chunk_, kEmFeatureChunk));
    consts_.resize(K_);
    l_.resize(D_, D_);
    linv_.resize(D_, D_);
    stacks_.assign(static_cast<std::size_t>(P_), MatrixX(kd, D_));
    offs_.assign(static_cast<std::size_t>(P_), VectorX(kd));
    nk_.resize(K_);
    s1_.resize(static_cast<Eigen::Index>(P_) * D_, K_);
    s2_.resize(kd, D_);
    if constexpr (kFeaturePath) {
      center_ = x_.rowwise().mean();
      nf_ = static_cast<Eigen::Index>(P_) * (static_cast<Eigen::Index>(D_) * (D_ + 1) / 2 + D_) + 1;
      w_.resize(K_, nf_);
      num_chunks_ = (N_ + kEmFeatureChunk - 1) / kEmFeatureChunk;
      fb_.resize(num_chunks_ * nf_, kEmFeatureChunk);
      build_features();
      lc_.resize(K_, kEmFeatureChunk);
      active_.resize(static_cast<std::size_t>(K_));
      gacc_.resize(nf_ * K_ * EmPacket<Scalar>::size);
      g_.resize(nf_, K_);
      lam_.resize(D_, D_);
      mu_.resize(D_);
      eta_.resize(D_);
    }
  }

  /// True when this Scalar uses the quadratic-feature path (double): the log-density of every component is
  /// one row of W·φ(x) with φ(x) = [x_a x_b (a ≤ b), x_a, 1] per frame (data centred on its mean), and the
  /// M-step moments are φ·Rᵀ — two products per chunk of kEmFeatureChunk samples, fused with the
  /// log-sum-exp in one pass while the chunk's features are in L1 (detail/em_kernels.hpp). Other
  /// scalars (float, autodiff) use the whitening path, which has no cancellation in the quadratic form.
  static constexpr bool kFeaturePath = std::is_same<Scalar, double>::value;

  /// E-step: log-space responsibilities (log-sum-exp). Returns false (with a message) when a
  /// covariance is not positive definite or the log-likelihood is not finite. Also accumulates the
  /// zeroth and first moments for the next M-step.
  // Deviation: responsibilities in log space; pbdlib multiplies densities and adds realmin.
  bool expectation(const StackedMixture<Scalar>& m, Scalar& average_ll, std::string& message) {
    if constexpr (kFeaturePath) return expectation_features(m, average_ll, message);
    using std::log;
    for (int i = 0; i < K_; ++i) consts_(i) = log(m.priors(i));
    for (int p = 0; p < P_; ++p) {
      MatrixX& stack = stacks_[static_cast<std::size_t>(p)];
      VectorX& off = offs_[static_cast<std::size_t>(p)];
      for (int i = 0; i < K_; ++i) {
        if (!factor_covariance(m, i, p, message)) return false;
        lower_triangular_inverse(l_, linv_);
        stack.middleRows(static_cast<Eigen::Index>(i) * D_, D_) = linv_;
        off.segment(static_cast<Eigen::Index>(i) * D_, D_).noalias() =
            linv_ * m.means.col(i).segment(static_cast<Eigen::Index>(p) * D_, D_);
        consts_(i) -=
            Scalar(0.5) * static_cast<Scalar>(D_) * ln_2pi<Scalar>() + Scalar(0.5) * log_det_from_cholesky(l_);
      }
    }
    nk_.setZero();
    s1_.setZero();
    Scalar total(0);
    for (Eigen::Index start = 0; start < N_; start += chunk_) {
      const Eigen::Index cols = std::min(chunk_, N_ - start);
      auto r = resp_.middleCols(start, cols);
      for (int i = 0; i < K_; ++i) r.row(i).setConstant(consts_(i));
      for (int p = 0; p < P_; ++p) {
        auto y = y_.leftCols(cols);
        const auto xp = x_.block(static_cast<Eigen::Index>(p) * D_, start, D_, cols);
        y.noalias() = stacks_[static_cast<std::size_t>(p)] * xp;
        y.colwise() -= offs_[static_cast<std::size_t>(p)];
        y = y.array().square().matrix();
        for (int i = 0; i < K_; ++i)
          for (int d = 0; d < D_; ++d) r.row(i) -= Scalar(0.5) * y.row(static_cast<Eigen::Index>(i) * D_ + d);
      }
      // log-sum-exp over components, per sample
      auto mx = colmax_.leftCols(cols);
      auto sum = colsum_.leftCols(cols);
      mx = r.colwise().maxCoeff();
      r.rowwise() -= mx;
      r = r.array().exp().matrix();
      sum = r.colwise().sum();
      for (int i = 0; i < K_; ++i) r.row(i).array() /= sum.array();
      total += (mx.array() + sum.array().log()).sum();
      nk_ += r.rowwise().sum();
      s1_.noalias() += x_.middleCols(start, cols) * r.transpose();
    }
    if (!is_finite_value(total)) {
      message = "the log-likelihood is not finite (a sample has zero density under every component)";
      return false;
    }
    average_ll = total / static_cast<Scalar>(N_);
    return true;
  }

  /// M-step from the responsibilities of the last E-step; adds `regularization`·I to every covariance.
  /// Returns false when a component receives (almost) no responsibility.
  bool maximization(StackedMixture<Scalar>& m, Scalar regularization, std::string& message) {
    if constexpr (kFeaturePath) return maximization_features(m, regularization, message);
    const Scalar floor = Scalar(10) * Eigen::NumTraits<Scalar>::epsilon() * static_cast<Scalar>(N_);
    for (int i = 0; i < K_; ++i) {
      if (!(nk_(i) > floor)) {
        std::ostringstream os;
        os << "component " << i << " collapsed (total responsibility " << nk_(i) << ")";
        message = os.str();
        return false;
      }
    }
    for (int i = 0; i < K_; ++i) m.means.col(i) = s1_.col(i) / nk_(i);
    m.priors = nk_ / static_cast<Scalar>(N_);
    // Σ_i^p = Σ_n r_in (x_n − μ_i)(x_n − μ_i)ᵀ / N_i, evaluated as Z_i Xᵀ − (Z_i 1) μ_iᵀ with
    // Z_i = (X − μ_i 1ᵀ) diag(r_i): one product per frame and chunk for all components; the second
    // term (zero in exact arithmetic) removes the first-order rounding of the uncentred right factor.
    for (int p = 0; p < P_; ++p) {
      s2_.setZero();
      zsum_.setZero(static_cast<Eigen::Index>(K_) * D_);
      for (Eigen::Index start = 0; start < N_; start += chunk_) {
        const Eigen::Index cols = std::min(chunk_, N_ - start);
        const auto xp = x_.block(static_cast<Eigen::Index>(p) * D_, start, D_, cols);
        const auto r = resp_.middleCols(start, cols);
        auto z = y_.leftCols(cols);
        for (int i = 0; i < K_; ++i)
          for (int d = 0; d < D_; ++d) {
            const Eigen::Index row = static_cast<Eigen::Index>(i) * D_ + d;
            z.row(row) =
                ((xp.row(d).array() - m.means(static_cast<Eigen::Index>(p) * D_ + d, i)) * r.row(i).array()).matrix();
          }
        zsum_ += z.rowwise().sum();
        s2_.noalias() += z * xp.transpose();
      }
      for (int i = 0; i < K_; ++i) {
        MatrixX& c = m.cov(i, p);
        const auto mu = m.means.col(i).segment(static_cast<Eigen::Index>(p) * D_, D_);
        c = s2_.middleRows(static_cast<Eigen::Index>(i) * D_, D_);
        c.noalias() -= zsum_.segment(static_cast<Eigen::Index>(i) * D_, D_) * mu.transpose();
        c = (Scalar(0.5) / nk_(i)) * (c + c.transpose()).eval();
        c.diagonal().array() += regularization;
      }
    }
    return true;
  }

 private:
  /// l_ = the Cholesky factor of component i's covariance in frame p; false, with `message` naming the
  /// component and frame, when it is not positive definite (both E-step paths start from it).
  bool factor_covariance(const StackedMixture<Scalar>& m, int i, int p, std::string& message) {
    l_ = m.cov(i, p);
    if (cholesky_in_place(l_)) return true;
    std::ostringstream os;
    os << "covariance of component " << i << ", frame " << p << " is not positive definite";
    message = os.str();
    return false;
  }

  static constexpr Eigen::Index kChunk = 128;

  Eigen::Index tri() const noexcept { return static_cast<Eigen::Index>(D_) * (D_ + 1) / 2; }

  /// Quadratic features φ(x) of every sample, built once (they do not depend on the model), stored
  /// chunk by chunk feature-major: feature f of sample j is fb_(chunk·nf + f, j mod C). The columns past
  /// N in the last chunk are all zero (also the constant feature), so they add nothing to the moments.
  /// Every other entry is written once below: only those padding columns are cleared.
  void build_features() {
    const Eigen::Index per_frame = tri() + D_;
    constexpr Eigen::Index c_len = kEmFeatureChunk;
    const Eigen::Index used = N_ - (num_chunks_ - 1) * c_len;  // samples in the last chunk
    Scalar* last = fb_.data() + (num_chunks_ - 1) * nf_ * c_len;
    for (Eigen::Index f = 0; f < nf_; ++f) std::fill(last + f * c_len + used, last + (f + 1) * c_len, Scalar(0));
    Eigen::Matrix<Scalar, Eigen::Dynamic, 1> xc(D_);
    for (Eigen::Index j = 0; j < N_; ++j) {
      Scalar* out = fb_.data() + (j / c_len) * nf_ * c_len + (j % c_len);
      for (int p = 0; p < P_; ++p) {
        xc = x_.col(j).segment(static_cast<Eigen::Index>(p) * D_, D_) -
             center_.segment(static_cast<Eigen::Index>(p) * D_, D_);
        Scalar* o = out + static_cast<Eigen::Index>(p) * per_frame * c_len;
        Eigen::Index q = 0;
        for (int a = 0; a < D_; ++a)
          for (int b = a; b < D_; ++b) o[(q++) * c_len] = xc(a) * xc(b);
        for (int a = 0; a < D_; ++a) o[(q++) * c_len] = xc(a);
      }
      out[(nf_ - 1) * c_len] = Scalar(1);
    }
  }

  bool expectation_features(const StackedMixture<Scalar>& m, Scalar& average_ll, std::string& message) {
    using std::log;
    const Eigen::Index per_frame = tri() + D_;
    w_.setZero();
    for (int i = 0; i < K_; ++i) {
      Scalar constant = log(m.priors(i));
      for (int p = 0; p < P_; ++p) {
        if (!factor_covariance(m, i, p, message)) return false;
        spd_inverse_from_cholesky(l_, linv_, lam_);
        mu_ = m.means.col(i).segment(static_cast<Eigen::Index>(p) * D_, D_) -
              center_.segment(static_cast<Eigen::Index>(p) * D_, D_);
        eta_.noalias() = lam_ * mu_;
        Scalar* wrow = &w_(i, static_cast<Eigen::Index>(p) * per_frame);
        Eigen::Index q = 0;
        for (int a = 0; a < D_; ++a)
          for (int b = a; b < D_; ++b) wrow[q++] = (a == b ? Scalar(-0.5) : Scalar(-1)) * lam_(a, b);
        for (int a = 0; a < D_; ++a) wrow[q++] = eta_(a);
        constant += Scalar(-0.5) * mu_.dot(eta_) - Scalar(0.5) * static_cast<Scalar>(D_) * ln_2pi<Scalar>() -
                    Scalar(0.5) * log_det_from_cholesky(l_);
      }
      w_(i, nf_ - 1) = constant;
    }
    // One pass over the chunks: log π_i N(x | μ_i, Σ_i) = W·φ, log-sum-exp responsibilities, and the
    // zeroth, first and second moments φ·Rᵀ accumulated while the chunk's features are in L1.
    constexpr Eigen::Index c_len = kEmFeatureChunk;
    gacc_.setZero();
    Scalar total(0);
    auto mx = colmax_.leftCols(c_len);
    auto sum = colsum_.leftCols(c_len);
    for (Eigen::Index b = 0; b < num_chunks_; ++b) {
      const Eigen::Index cols = std::min(c_len, N_ - b * c_len);
      const Scalar* feat = fb_.data() + b * nf_ * c_len;
      em_logdens_chunk(w_.data(), K_, nf_, feat, lc_.data());
      mx = lc_.row(0);
      for (int i = 1; i < K_; ++i) mx = mx.cwiseMax(lc_.row(i));
      em_exp_rows(lc_.data(), K_, c_len, mx.data(), sum.data());
      total += (mx.leftCols(cols).array() + sum.leftCols(cols).array().log()).sum();
      sum = sum.array().inverse().matrix();
      for (int i = 0; i < K_; ++i) lc_.row(i).array() *= sum.array();
      // padded columns have φ = 0, so their (uniform) responsibilities add nothing here
      Eigen::Index n_active = 0;
      for (int i = 0; i < K_; ++i)
        if ((lc_.row(i).array() != Scalar(0)).any()) active_[static_cast<std::size_t>(n_active++)] = i;
      em_moments_chunk(feat, nf_, lc_.data(), active_.data(), n_active, K_, gacc_.data());
    }
    for (Eigen::Index f = 0; f < nf_; ++f)
      for (int i = 0; i < K_; ++i) g_(f, i) = em_reduce_packet(gacc_.data() + (f * K_ + i) * EmPacket<Scalar>::size);
    if (!is_finite_value(total)) {
      message = "the log-likelihood is not finite (a sample has zero density under every component)";
      return false;
    }
    nk_ = g_.row(nf_ - 1).transpose();
    average_ll = total / static_cast<Scalar>(N_);
    return true;
  }

  bool maximization_features(StackedMixture<Scalar>& m, Scalar regularization, std::string& message) {
    const Scalar floor = Scalar(10) * Eigen::NumTraits<Scalar>::epsilon() * static_cast<Scalar>(N_);
    for (int i = 0; i < K_; ++i) {
      if (!(nk_(i) > floor)) {
        std::ostringstream os;
        os << "component " << i << " collapsed (total responsibility " << nk_(i) << ")";
        message = os.str();
        return false;
      }
    }
    const Eigen::Index per_frame = tri() + D_;
    m.priors = nk_ / static_cast<Scalar>(N_);
    for (int i = 0; i < K_; ++i) {
      for (int p = 0; p < P_; ++p) {
        const Eigen::Index base = static_cast<Eigen::Index>(p) * per_frame;
        Eigen::Matrix<Scalar, Eigen::Dynamic, 1> mc = g_.col(i).segment(base + tri(), D_) / nk_(i);  // centred mean
        MatrixX& c = m.cov(i, p);
        Eigen::Index q = 0;
        for (int a = 0; a < D_; ++a)
          for (int b = a; b < D_; ++b) {
            const Scalar v = g_(base + q++, i) / nk_(i) - mc(a) * mc(b);
            c(a, b) = v;
            c(b, a) = v;
          }
        c.diagonal().array() += regularization;
        m.means.col(i).segment(static_cast<Eigen::Index>(p) * D_, D_) =
            mc + center_.segment(static_cast<Eigen::Index>(p) * D_, D_);
      }
    }
    return true;
  }

  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> center_, mu_, eta_;  // mu_, eta_: one component's frame block
  Eigen::Index nf_ = 0, num_chunks_ = 0;
  RowMatrixX w_, fb_, lc_;
  VectorX gacc_;
  std::vector<Eigen::Index> active_;
  MatrixX g_, lam_;

  const MatrixX& x_;
  int P_, D_, K_;
  Eigen::Index N_;
  Eigen::Index chunk_ = 0;
  RowMatrixX resp_, y_;
  MatrixX l_, linv_, s1_;
  RowMatrixX s2_;
  std::vector<MatrixX> stacks_;
  std::vector<VectorX> offs_;
  VectorX consts_, nk_, zsum_;
  RowVectorX colmax_, colsum_;
};

/// Runs EM from `model` until the average log-likelihood gains less than the tolerance (after at least
/// min_iterations M-steps) or max_iterations M-steps. The stopping rule is pbdlib's: at iteration n the
/// E-step evaluates LL_n of the current parameters, the M-step updates them, and EM stops once
/// n ≥ min_iterations and LL_n − LL_{n−1} < tolerance. The returned model is the last M-step's; its
/// log-likelihood is evaluated by one more E-step.
template <typename Scalar>
EmResult<Scalar> run_em(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                        StackedMixture<Scalar>& model, const EmSettings<Scalar>& settings) {
  EmEngine<Scalar> engine(data, model.P, model.D, model.K);
  EmResult<Scalar> result;
  StackedMixture<Scalar> previous = model;
  Scalar ll(0);
  std::string message;
  result.status = EmStatus::kMaxIterations;
  for (int it = 1; it <= settings.max_iterations; ++it) {
    if (!engine.expectation(model, ll, message)) {
      result.status = EmStatus::kDegenerate;
      result.message = "EM iteration " + std::to_string(it) + ": " + message;
      if (it > 1) model = previous;
      break;
    }
    result.log_likelihood_history.push_back(ll);
    previous = model;
    if (!engine.maximization(model, settings.regularization, message)) {
      result.status = EmStatus::kDegenerate;
      result.message = "EM iteration " + std::to_string(it) + ": " + message;
      model = previous;
      break;
    }
    result.iterations = it;
    const auto& h = result.log_likelihood_history;
    if (it >= settings.min_iterations && it >= 2 && h[h.size() - 1] - h[h.size() - 2] < settings.tolerance) {
      result.status = EmStatus::kConverged;
      break;
    }
  }
  // Log-likelihood of the returned model.
  if (!engine.expectation(model, ll, message)) {
    if (result.status != EmStatus::kDegenerate) {
      result.status = EmStatus::kDegenerate;
      result.message = "final model: " + message;
      model = previous;
      if (!engine.expectation(model, ll, message)) ll = Eigen::NumTraits<Scalar>::lowest();
    }
  }
  result.average_log_likelihood = ll;
  result.log_likelihood = ll * static_cast<Scalar>(data.cols());
  return result;
}

/// Mean and covariance (normalised by n − 1, as Octave's cov) of the columns `idx` of `data`.
template <typename Scalar>
void sample_moments(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                    const std::vector<Eigen::Index>& idx, Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& mean,
                    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& cov, bool unbiased) {
  const Eigen::Index d = data.rows();
  mean.setZero(d);
  for (Eigen::Index j : idx) mean += data.col(j);
  mean /= static_cast<Scalar>(idx.size());
  cov.setZero(d, d);
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> c(d);  // one buffer, not one allocation per sample
  for (Eigen::Index j : idx) {
    c = data.col(j) - mean;
    cov.noalias() += c * c.transpose();
  }
  const std::size_t denom = unbiased ? idx.size() - 1 : idx.size();
  if (denom > 0) cov /= static_cast<Scalar>(denom);
}

/// Fills a stacked mixture from full (P·D) means and covariances of clusters: block-diagonal parts.
template <typename Scalar>
void set_component_from_moments(StackedMixture<Scalar>& m, int i, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& mean,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& cov, Scalar reg) {
  m.means.col(i) = mean;
  for (int p = 0; p < m.P; ++p) {
    m.cov(i, p) = cov.block(static_cast<Eigen::Index>(p) * m.D, static_cast<Eigen::Index>(p) * m.D, m.D, m.D);
    m.cov(i, p).diagonal().array() += reg;
  }
}

/// Time-based initialisation over row `time_row` of the stacked data (pbdlib's init_*_timeBased).
/// `pbdlib_exact` reproduces its half-open bins that never contain the samples at the maximum time.
/// A bin with fewer than two samples takes the global covariance (and, when empty, the global mean
/// with the bin centre as time).
template <typename Scalar>
void init_time_bins(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int time_row, bool pbdlib_exact,
                    Scalar reg, StackedMixture<Scalar>& m) {
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  if (time_row < 0 || time_row >= data.rows())
    throw std::invalid_argument("EM time-based initialisation: time_row " + std::to_string(time_row) +
                                " is outside the data's " + std::to_string(data.rows()) + " rows");
  const Scalar tmin = data.row(time_row).minCoeff();
  const Scalar tmax = data.row(time_row).maxCoeff();
  if (!(tmax > tmin))
    throw std::invalid_argument("EM time-based initialisation: the time row " + std::to_string(time_row) +
                                " is constant, cannot bin it");
  const int k_count = m.K;
  std::vector<Scalar> sep(static_cast<std::size_t>(k_count) + 1);
  for (int i = 0; i <= k_count; ++i)  // as Octave's linspace
    sep[static_cast<std::size_t>(i)] =
        (i == k_count) ? tmax : tmin + static_cast<Scalar>(i) * (tmax - tmin) / static_cast<Scalar>(k_count);
  std::vector<std::vector<Eigen::Index>> bins(static_cast<std::size_t>(k_count));
  for (Eigen::Index j = 0; j < data.cols(); ++j) {
    const Scalar t = data(time_row, j);
    for (int i = 0; i < k_count; ++i) {
      const bool last = i == k_count - 1;
      const bool in = t >= sep[static_cast<std::size_t>(i)] &&
                      (t < sep[static_cast<std::size_t>(i) + 1] || (!pbdlib_exact && last && t <= tmax));
      if (in) {
        bins[static_cast<std::size_t>(i)].push_back(j);
        break;
      }
    }
  }
  std::vector<Eigen::Index> all(static_cast<std::size_t>(data.cols()));
  for (Eigen::Index j = 0; j < data.cols(); ++j) all[static_cast<std::size_t>(j)] = j;
  VectorX gmean, mean;
  MatrixX gcov, cov;
  sample_moments(data, all, gmean, gcov, true);
  Scalar total(0);
  for (int i = 0; i < k_count; ++i) {
    const auto& b = bins[static_cast<std::size_t>(i)];
    if (b.size() >= 2) {
      sample_moments(data, b, mean, cov, true);
    } else {
      cov = gcov;
      if (b.size() == 1) {
        mean = data.col(b[0]);
      } else {
        mean = gmean;
        mean(time_row) = Scalar(0.5) * (sep[static_cast<std::size_t>(i)] + sep[static_cast<std::size_t>(i) + 1]);
      }
    }
    set_component_from_moments(m, i, mean, cov, reg);
    m.priors(i) = static_cast<Scalar>(std::max<std::size_t>(b.size(), 1));
    total += m.priors(i);
  }
  m.priors /= total;
}

/// k-means initialisation on the stacked data: centres as means, within-cluster ML covariances
/// (+ reg·I), cluster fractions as priors. A cluster of one sample takes the global covariance.
template <typename Scalar>
void init_kmeans(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, std::uint64_t seed, int restarts,
                 Scalar reg, StackedMixture<Scalar>& m) {
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  KmeansOptions<Scalar> ko;
  ko.seed = seed;
  ko.restarts = restarts;
  const KmeansResult<Scalar> km = kmeans(data, m.K, ko);
  std::vector<std::vector<Eigen::Index>> members(static_cast<std::size_t>(m.K));
  for (Eigen::Index j = 0; j < data.cols(); ++j)
    members[static_cast<std::size_t>(km.labels[static_cast<std::size_t>(j)])].push_back(j);
  std::vector<Eigen::Index> all(static_cast<std::size_t>(data.cols()));
  for (Eigen::Index j = 0; j < data.cols(); ++j) all[static_cast<std::size_t>(j)] = j;
  VectorX gmean, mean;
  MatrixX gcov, cov;
  sample_moments(data, all, gmean, gcov, false);
  for (int i = 0; i < m.K; ++i) {
    const auto& b = members[static_cast<std::size_t>(i)];
    if (b.size() >= 2) {
      sample_moments(data, b, mean, cov, false);
    } else {
      cov = gcov;
    }
    mean = km.centers.col(i);
    set_component_from_moments(m, i, mean, cov, reg);
    m.priors(i) = static_cast<Scalar>(b.size()) / static_cast<Scalar>(data.cols());
  }
}

/// Common validation of EM inputs; `who` names the caller in messages.
template <typename Scalar>
void validate_em_inputs(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int num_components,
                        const EmSettings<Scalar>& s, const char* who) {
  if (data.rows() == 0 || data.cols() == 0)
    throw std::invalid_argument(std::string(who) + ": data is empty (" + std::to_string(data.rows()) + "x" +
                                std::to_string(data.cols()) + ")");
  if (num_components < 1)
    throw std::invalid_argument(std::string(who) + ": number of components must be >= 1, got " +
                                std::to_string(num_components));
  if (num_components > data.cols())
    throw std::invalid_argument(std::string(who) + ": number of components (" + std::to_string(num_components) +
                                ") exceeds the number of samples (" + std::to_string(data.cols()) + ")");
  if (!(s.regularization >= Scalar(0))) throw std::invalid_argument(std::string(who) + ": regularization must be >= 0");
  if (!(s.tolerance >= Scalar(0))) throw std::invalid_argument(std::string(who) + ": tolerance must be >= 0");
  if (s.max_iterations < 1 || s.min_iterations > s.max_iterations)
    throw std::invalid_argument(std::string(who) + ": need 1 <= max_iterations and min_iterations <= max_iterations");
  require_finite_data(data, who);
}

}  // namespace detail
}  // namespace rlfd
