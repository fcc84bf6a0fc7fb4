#pragma once
/// \file
/// TP-GMR, the online reproduction of a TP-GMM for the current task frames: the product of the frame
/// Gaussians (Eq. 4) then GMR from time to the pose (TpGmr, the paper's), or GMR in each frame then the
/// product of the per-frame outputs (TpGmrPerFrame, as pbdlib's demo_TPGMR01). Both are noexcept and
/// allocation-free after setup; the model they read never changes online.

#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/learn/tpgmm_product.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace rlfd {

/// Settings of the online reproduction.
template <typename Scalar>
struct TpReproductionOptions {
  /// Frames are rigid (A orthogonal): A⁻ᵀ = A, no inversion. Off by default (pbdlib frames scale).
  bool orthogonal_frames = false;
  /// GMR settings for the output (regularisation, quaternion block).
  GmrOptions<Scalar> gmr;
  /// TpGmr with a one-dimensional input (time): when frames change, a component's product is formed only
  /// once its time activation can matter (see TpGmr); the output is the full product's up to rounding.
  bool skip_negligible_components = false;
};

/// Online TP-GMR, the paper's reproduction: product of the frame Gaussians for the current frames (Eq. 4,
/// cached while frames are still), then GMR from the input dimensions (time) to the output dimensions.
/// Dim is the model dimension (8 for the paper), InDim/OutDim the GMR split (1 and 7).
///
/// With options.skip_negligible_components (a fixed one-dimensional input τ, and τ only scaled by every
/// frame: a 1×1 block of A_p, as time in the paper's frames blockdiag(1, R, L(q))), a frame change forms no
/// product at once; predict(x) forms a component's product only when a certified upper bound of its log
/// activation at x is within ln(ε/K) − 1 of the largest exact log activation among the formed ones. GMR
/// gives activation 0 below ln(ε/K) anyway, so the output equals the full product's up to rounding. The
/// bound, for component i with frame-p world Gaussians N(m_p, S_p), m_p = A_p μ_i^p + b_p, S_p = A_p Σ_i^p A_pᵀ,
/// and product N(μ̂, Σ̂):
/// - Σ̂_ττ ≥ 1 / Σ_p (B_p Λ_i^p B_pᵀ)_ττ (a diagonal entry of an inverse is at least the inverse of the entry);
/// - Σ̂_ττ ≤ Σ_p (S_p)_ττ / P² (harmonic ≤ arithmetic mean of the S_p: (Σ_p S_p⁻¹)⁻¹ ⪯ Σ_p S_p / P²);
/// - |μ̂_τ − m_0,τ| ≤ sqrt((S_0)_ττ D), D = Σ_{p≥1} (m_0 − m_p)ᵀ S_p⁻¹ (m_0 − m_p): μ̂ minimises
///   Σ_p (x − m_p)ᵀ S_p⁻¹ (x − m_p), whose value at m_0 is D, and each term bounds (x_τ − m_p,τ)² / (S_p)_ττ.
/// The skipped components' entries of product() are stale until formed (component_current()).
///
/// With a fixed one-dimensional input, the regression of a formed component (its conditional mean and
/// covariance, most of a refresh) is set up only once its exact log activation at x comes within
/// ln(ε/K) − 1 of the largest: the others would get activation 0 from GMR anyway, so the output is the
/// same as with every component refreshed.
template <typename Scalar, int Dim = Eigen::Dynamic, int InDim = Eigen::Dynamic, int OutDim = Eigen::Dynamic>
class TpGmr {
 public:
  /// The regression state TpGmr refreshes from the product (its own; no model is changed online).
  using GmrType = detail::GmrRegression<Scalar, InDim, OutDim>;
  using InVector = typename GmrType::InVector;
  using OutVector = typename GmrType::OutVector;
  using OutMatrix = typename GmrType::OutMatrix;
  using Jacobian = typename GmrType::Jacobian;
  using Workspace = typename GmrType::Workspace;

  /// Setup (allocates): precisions, GMR over the current (identity) frames. Throws std::invalid_argument.
  TpGmr(const TaskParameterizedGmm<Scalar>& model, const std::vector<int>& input_dims,
        const std::vector<int>& output_dims, const TpReproductionOptions<Scalar>& options = {})
      : product_(model, options.orthogonal_frames), gmr_(initial_mixture(model), input_dims, output_dims, options.gmr) {
    const std::size_t k = static_cast<std::size_t>(model.num_components());
    lazy_ = InDim == 1 && input_dims.size() == 1;
    skip_ = options.skip_negligible_components && lazy_;
    input_ = input_dims.empty() ? 0 : input_dims[0];
    current_.assign(k, 1);
    in_gmr_.assign(k, 1);
    t_mean_.assign(k, Scalar(0));
    t_var_.assign(k, Scalar(1));
    t_logc_.assign(k, Scalar(0));
    center_.assign(k, Scalar(0));
    radius_.assign(k, Scalar(0));
    var_lo_.assign(k, Scalar(1));
    var_hi_.assign(k, Scalar(1));
    log_prior_.assign(k, Scalar(0));
    bound_.assign(k, Scalar(0));
    m0_.setZero(model.dim());
    z_.setZero(model.dim());
    lz_.setZero(model.dim());
    for (std::size_t i = 0; i < k; ++i) {
      using std::log;
      const Scalar pi = model.priors(static_cast<Eigen::Index>(i));
      log_prior_[i] = pi > Scalar(0) ? Scalar(log(pi)) : -std::numeric_limits<Scalar>::infinity();
    }
    refresh();
  }

  /// Sets frame p (see TpgmmProduct::set_frame). noexcept.
  template <typename DerivedA, typename DerivedB>
  bool set_frame(int p, const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) noexcept {
    return product_.set_frame(p, a, b);
  }
  template <int FrameDim>
  bool set_frame(int p, const TaskFrame<Scalar, FrameDim>& f) noexcept {
    return product_.set_frame(p, f.A, f.b);
  }

  /// Brings the product and the regression up to date (no work while the frames are still). With
  /// skip_negligible_components the products are formed by predict() as they are needed. noexcept.
  ProductStatus update() noexcept {
    if (!product_.dirty()) return status_;
    if (skip_ && partial_bounds()) return status_;
    status_ = product_.update();
    if (lazy_) {
      for (int i = 0; i < product_.num_components(); ++i) formed(i);
    } else {
      refresh();
      std::fill(current_.begin(), current_.end(), static_cast<unsigned char>(1));
    }
    return status_;
  }

  /// Updates if needed, then GMR at x. noexcept, allocation-free.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Workspace& ws) noexcept {
    update();
    form_needed(x);
    return gmr_.predict(x, mean, covariance, ws);
  }
  /// As predict, with the derivative of the mean with respect to x.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Jacobian& dmean_dx,
                    Workspace& ws) noexcept {
    update();
    form_needed(x);
    return gmr_.predict(x, mean, covariance, dmean_dx, ws);
  }

  Workspace make_workspace() const { return gmr_.make_workspace(); }
  const TpgmmProduct<Scalar, Dim>& product() const noexcept { return product_; }
  /// The regression over the current product (components refreshed as needed).
  const GmrType& regression() const noexcept { return gmr_; }
  ProductStatus status() const noexcept { return status_; }
  /// Whether component i's product is formed for the current frames (always, without skipping).
  bool component_current(int i) const noexcept { return current_[static_cast<std::size_t>(i)] != 0; }
  /// Whether component i's regression is set up (it takes part in GMR) for the current frames.
  bool component_in_regression(int i) const noexcept { return in_gmr_[static_cast<std::size_t>(i)] != 0; }
  /// How many components' products are formed for the current frames.
  int components_formed() const noexcept {
    int n = 0;
    for (unsigned char c : current_) n += c != 0;
    return n;
  }

 private:
  static GaussianMixture<Scalar, Dim> initial_mixture(const TaskParameterizedGmm<Scalar>& model) {
    TpgmmProduct<Scalar, Dim> p(model);
    p.update();
    return p.product();
  }
  void refresh() noexcept {
    for (int i = 0; i < product_.num_components(); ++i) refresh_component(i);
  }
  void refresh_component(int i) noexcept {
    const auto& m = product_.product();
    const std::size_t s = static_cast<std::size_t>(i);
    if (!product_.component_valid(i) || !gmr_.set_component(i, m.priors(i), m.means[s], m.covariances[s]))
      gmr_.set_component(i, Scalar(0), m.means[s], m.covariances[s]);
  }

  /// Component i's product is formed for the current frames: its exact time marginal is cached and its
  /// regression left out until its activation can matter (form_needed()).
  void formed(int i) noexcept {
    using std::log;
    const std::size_t s = static_cast<std::size_t>(i);
    current_[s] = 1;
    in_gmr_[s] = 0;
    gmr_.deactivate_component(i);
    const auto& m = product_.product();
    const Scalar v = m.covariances[s](input_, input_);
    if (!product_.component_valid(i) || !(v > Scalar(0)) ||
        !(log_prior_[s] > -std::numeric_limits<Scalar>::infinity())) {
      t_logc_[s] = -std::numeric_limits<Scalar>::infinity();
      t_var_[s] = Scalar(1);
      t_mean_[s] = Scalar(0);
      return;
    }
    t_mean_[s] = m.means[s](input_);
    t_var_[s] = v;
    t_logc_[s] = log_prior_[s] - Scalar(0.5) * Scalar(log(Scalar(2) * Scalar(EIGEN_PI) * v));
  }
  /// The exact log activation ln(π_i N(x | μ̂_i,τ, Σ̂_i,ττ)) of a formed component.
  Scalar exact_log_activation(std::size_t s, const Scalar& x) const noexcept {
    const Scalar d = x - t_mean_[s];
    return t_logc_[s] - d * d / (Scalar(2) * t_var_[s]);
  }

  /// After a frame change with skipping: the time-activation bounds of every component (see the class
  /// comment), no product formed yet. False (nothing changed) when the input is not a scalar block of
  /// every frame: then the full product is formed.
  bool partial_bounds() noexcept {
    using std::sqrt;
    const int k = product_.num_components(), np = product_.num_frames(), t = input_;
    for (int p = 0; p < np; ++p)
      if (!product_.is_scalar_block(p, t)) return false;
    product_.begin_partial_update();
    status_ = ProductStatus::kOk;
    for (int i = 0; i < k; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      Scalar lambda_tt(0), s_sum(0), s0(0);
      for (int p = 0; p < np; ++p) {
        const Scalar beta = product_.frame_inverse_transpose(p)(t, t);  // B_p(τ, τ) = 1 / A_p(τ, τ)
        lambda_tt += beta * beta * product_.local_precision(i, p)(t, t);
        const Scalar s_p = product_.local_covariance(i, p)(t, t) / (beta * beta);
        s_sum += s_p;
        if (p == 0) s0 = s_p;
      }
      // m_0 = A_0 μ_0 + b_0, and D = Σ_{p≥1} zᵀ Λ_p z with z = A_p⁻¹ (m_0 − b_p) − μ_p = B_pᵀ m_0 − c_p − μ_p.
      m0_.noalias() = product_.frame_A(0) * product_.local_mean(i, 0);
      m0_ += product_.frame_b(0);
      Scalar d(0);
      for (int p = 1; p < np; ++p) {
        z_.noalias() = product_.frame_inverse_transpose(p).transpose() * m0_;
        z_ -= product_.frame_local_offset(p);
        z_ -= product_.local_mean(i, p);
        lz_.noalias() = product_.local_precision(i, p) * z_;
        d += z_.dot(lz_);
      }
      const Scalar np2 = static_cast<Scalar>(np * np);
      var_lo_[s] = Scalar(1) / lambda_tt;
      var_hi_[s] = s_sum / np2;
      center_[s] = m0_(t);
      radius_[s] = sqrt(s0 * (d > Scalar(0) ? d : Scalar(0)));
      current_[s] = 0;
      in_gmr_[s] = 0;
      gmr_.deactivate_component(i);
    }
    return true;
  }

  /// For input x: forms the products of the components not yet formed whose bound can reach the largest
  /// exact log activation within ln(ε/K) − 1 (largest bound first), then sets up the regression of every
  /// formed component whose exact log activation is within that margin.
  void form_needed(const InVector& x) noexcept {
    if (!lazy_) return;
    using std::abs;
    using std::log;
    if (!detail::all_finite(x)) return;
    const int k = product_.num_components();
    const Scalar ninf = -std::numeric_limits<Scalar>::infinity();
    const Scalar xt = x(0);
    const Scalar margin = gmr_.log_cut() - Scalar(1);
    Scalar best = ninf;
    bool pending = false;
    for (int i = 0; i < k; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      if (current_[s]) {
        bound_[s] = exact_log_activation(s, xt);
        if (bound_[s] > best) best = bound_[s];
        continue;
      }
      Scalar gap = abs(xt - center_[s]) - radius_[s];
      if (!(gap > Scalar(0))) gap = Scalar(0);
      bound_[s] = log_prior_[s] - Scalar(0.5) * Scalar(log(Scalar(2) * Scalar(EIGEN_PI) * var_lo_[s])) -
                  gap * gap / (Scalar(2) * var_hi_[s]);
      if (!(bound_[s] == bound_[s])) bound_[s] = std::numeric_limits<Scalar>::infinity();  // NaN: form it
      pending = true;
    }
    while (pending) {
      int j = -1;
      for (int i = 0; i < k; ++i)
        if (!current_[static_cast<std::size_t>(i)] &&
            (j < 0 || bound_[static_cast<std::size_t>(i)] > bound_[static_cast<std::size_t>(j)]))
          j = i;
      if (j < 0) break;
      const std::size_t sj = static_cast<std::size_t>(j);
      if (best > ninf && bound_[sj] < best + margin) break;
      if (!product_.update_component(j)) status_ = ProductStatus::kDegenerate;
      formed(j);
      bound_[sj] = exact_log_activation(sj, xt);
      if (bound_[sj] > best) best = bound_[sj];
    }
    for (int i = 0; i < k; ++i) {
      const std::size_t s = static_cast<std::size_t>(i);
      if (current_[s] && !in_gmr_[s] && bound_[s] > ninf && bound_[s] >= best + margin) {
        refresh_component(i);
        in_gmr_[s] = 1;
      }
    }
  }

  TpgmmProduct<Scalar, Dim> product_;
  GmrType gmr_;
  ProductStatus status_ = ProductStatus::kOk;
  bool lazy_ = false;  ///< one-dimensional input: regressions set up as needed
  bool skip_ = false;  ///< skip_negligible_components in effect
  int input_ = 0;
  std::vector<unsigned char> current_;  ///< product formed for the current frames
  std::vector<unsigned char> in_gmr_;   ///< regression set up for the current frames
  std::vector<Scalar> center_, radius_, var_lo_, var_hi_, log_prior_, bound_;  ///< bounds (skipping), scratch
  std::vector<Scalar> t_mean_, t_var_, t_logc_;             ///< exact time marginal of each formed component
  typename TpgmmProduct<Scalar, Dim>::Vector m0_, z_, lz_;  ///< scratch of partial_bounds()
};

/// TP-GMR by GMR in each frame, then the product of the per-frame outputs mapped into the world
/// (pbdlib's demo_TPGMR01): for frame p, (μ_p, Σ_p) = GMR_p(x) in frame coordinates,
/// μ'_p = A_p^OO μ_p + b_p^O, Σ'_p = A_p^OO Σ_p A_p^OOᵀ, output = ∏_p N(μ'_p, Σ'_p).
/// The frame's input block must not mix with its output block (A_p^IO = A_p^OI = 0); the input is mapped
/// into the frame as (A_p^II)⁻¹ (x − b_p^I). noexcept and allocation-free after setup.
template <typename Scalar, int InDim = Eigen::Dynamic, int OutDim = Eigen::Dynamic>
class TpGmrPerFrame {
 public:
  using GmrType = Gmr<Scalar, InDim, OutDim>;
  using InVector = typename GmrType::InVector;
  using OutVector = typename GmrType::OutVector;
  using OutMatrix = typename GmrType::OutMatrix;
  using InMatrix = Eigen::Matrix<Scalar, InDim, InDim>;

  /// Per-call scratch.
  struct Workspace {
    std::vector<typename GmrType::Workspace> gmr;
    InVector x_local, x_shift;
    OutVector mu, eta, tmp;
    OutMatrix sigma, lam, acc, work, work2;
  };

  /// Setup (allocates): one GMR per frame on the frame marginals; frames start as identities.
  /// `options.gmr.output_regularization` is added to each frame's GMR covariance (pbdlib: 1e-4);
  /// the quaternion block, if any, is re-normalised after the product.
  TpGmrPerFrame(const TaskParameterizedGmm<Scalar>& model, const std::vector<int>& input_dims,
                const std::vector<int>& output_dims, const TpReproductionOptions<Scalar>& options = {})
      : in_idx_(input_dims), out_idx_(output_dims), quaternion_output_(options.gmr.quaternion_output) {
    model.validate("TpGmrPerFrame");
    GmrOptions<Scalar> go = options.gmr;
    go.quaternion_output = -1;
    for (int p = 0; p < model.num_frames(); ++p)
      gmrs_.emplace_back(model.frame_mixture(p), input_dims, output_dims, go);
    const Eigen::Index ni = static_cast<Eigen::Index>(in_idx_.size()), no = static_cast<Eigen::Index>(out_idx_.size());
    a_in_inv_.assign(static_cast<std::size_t>(model.num_frames()), InMatrix::Identity(ni, ni));
    b_in_.assign(static_cast<std::size_t>(model.num_frames()), InVector::Zero(ni));
    a_out_.assign(static_cast<std::size_t>(model.num_frames()), OutMatrix::Identity(no, no));
    b_out_.assign(static_cast<std::size_t>(model.num_frames()), OutVector::Zero(no));
    scratch_in_.setZero(ni, ni);
    scratch_in2_.setZero(ni, ni);
    a_in_.setZero(ni, ni);
  }

  int num_frames() const noexcept { return static_cast<int>(gmrs_.size()); }

  /// Sets frame p {A, b} (full model dimension). Returns false (frame kept) on a bad index, non-finite
  /// values, a singular input block, or an A that mixes input and output dimensions.
  template <typename DerivedA, typename DerivedB>
  bool set_frame(int p, const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) noexcept {
    using std::abs;
    if (p < 0 || p >= num_frames() || !detail::all_finite(a) || !detail::all_finite(b)) return false;
    const std::size_t s = static_cast<std::size_t>(p);
    const Eigen::Index ni = static_cast<Eigen::Index>(in_idx_.size()), no = static_cast<Eigen::Index>(out_idx_.size());
    for (Eigen::Index r = 0; r < ni; ++r)
      for (Eigen::Index c = 0; c < no; ++c)
        if (a(in_idx_[static_cast<std::size_t>(r)], out_idx_[static_cast<std::size_t>(c)]) != Scalar(0) ||
            a(out_idx_[static_cast<std::size_t>(c)], in_idx_[static_cast<std::size_t>(r)]) != Scalar(0))
          return false;
    for (Eigen::Index r = 0; r < ni; ++r)
      for (Eigen::Index c = 0; c < ni; ++c)
        a_in_(r, c) = a(in_idx_[static_cast<std::size_t>(r)], in_idx_[static_cast<std::size_t>(c)]);
    if (!detail::invert_gauss_jordan(a_in_, scratch_in_, scratch_in2_)) return false;
    a_in_inv_[s] = scratch_in2_;
    for (Eigen::Index r = 0; r < ni; ++r) b_in_[s](r) = b(in_idx_[static_cast<std::size_t>(r)]);
    for (Eigen::Index r = 0; r < no; ++r) {
      b_out_[s](r) = b(out_idx_[static_cast<std::size_t>(r)]);
      for (Eigen::Index c = 0; c < no; ++c)
        a_out_[s](r, c) = a(out_idx_[static_cast<std::size_t>(r)], out_idx_[static_cast<std::size_t>(c)]);
    }
    return true;
  }
  template <int FrameDim>
  bool set_frame(int p, const TaskFrame<Scalar, FrameDim>& f) noexcept {
    return set_frame(p, f.A, f.b);
  }

  Workspace make_workspace() const {
    Workspace ws;
    for (const auto& g : gmrs_) ws.gmr.push_back(g.make_workspace());
    const Eigen::Index ni = static_cast<Eigen::Index>(in_idx_.size()), no = static_cast<Eigen::Index>(out_idx_.size());
    ws.x_local.setZero(ni);
    ws.x_shift.setZero(ni);
    ws.mu.setZero(no);
    ws.eta.setZero(no);
    ws.tmp.setZero(no);
    ws.sigma.setZero(no, no);
    ws.lam.setZero(no, no);
    ws.acc.setZero(no, no);
    ws.work.setZero(no, no);
    ws.work2.setZero(no, no);
    return ws;
  }

  /// GMR in every frame at x, mapped to the world, multiplied. noexcept, allocation-free. A frame GMR that
  /// falls back (non-finite input, no active component) passes its status on; a product that is not
  /// positive definite returns no_component_active with the outputs left unspecified but finite-safe
  /// callers should not use them.
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Workspace& ws) const noexcept {
    GmrStatus status = GmrStatus::kOk;
    ws.acc.setZero();
    ws.eta.setZero();
    for (int p = 0; p < num_frames(); ++p) {
      const std::size_t s = static_cast<std::size_t>(p);
      ws.x_shift = x - b_in_[s];
      ws.x_local.noalias() = a_in_inv_[s].lazyProduct(ws.x_shift);
      const GmrStatus st = gmrs_[s].predict(ws.x_local, ws.mu, ws.sigma, ws.gmr[s]);
      if (st != GmrStatus::kOk) status = st;
      // world: μ' = A μ + b, Σ' = A Σ Aᵀ; then accumulate Σ'⁻¹ and Σ'⁻¹ μ'
      ws.tmp.noalias() = a_out_[s].lazyProduct(ws.mu);
      ws.tmp += b_out_[s];
      ws.work.noalias() = a_out_[s].lazyProduct(ws.sigma);
      ws.lam.noalias() = ws.work.lazyProduct(a_out_[s].transpose());
      if (!detail::cholesky_in_place(ws.lam)) return GmrStatus::kNoComponentActive;
      detail::forward_substitute(ws.lam, ws.tmp);
      detail::backward_substitute_transposed(ws.lam, ws.tmp);  // Σ'⁻¹ μ'
      ws.eta += ws.tmp;
      detail::spd_inverse_from_cholesky(ws.lam, ws.work, ws.work2);
      ws.acc += ws.work2;
    }
    if (!detail::cholesky_in_place(ws.acc)) return GmrStatus::kNoComponentActive;
    detail::spd_inverse_from_cholesky(ws.acc, ws.work, covariance);
    mean.noalias() = covariance.lazyProduct(ws.eta);
    if constexpr (OutDim == Eigen::Dynamic || OutDim >= 4) {
      if (quaternion_output_ >= 0 && quaternion_output_ + 4 <= mean.size()) {
        using std::sqrt;
        Scalar n2(0);
        for (Eigen::Index r = 0; r < 4; ++r) n2 += mean(quaternion_output_ + r) * mean(quaternion_output_ + r);
        const Scalar n = sqrt(n2);
        if (!(n > Scalar(64) * std::numeric_limits<Scalar>::epsilon())) return GmrStatus::kDegenerateQuaternion;
        for (Eigen::Index r = 0; r < 4; ++r) mean(quaternion_output_ + r) /= n;
      }
    }
    return status;
  }

 private:
  std::vector<int> in_idx_, out_idx_;
  int quaternion_output_ = -1;
  std::vector<GmrType> gmrs_;
  std::vector<InMatrix> a_in_inv_;
  std::vector<InVector> b_in_;
  std::vector<OutMatrix> a_out_;
  std::vector<OutVector> b_out_;
  InMatrix a_in_, scratch_in_, scratch_in2_;
};

}  // namespace rlfd
