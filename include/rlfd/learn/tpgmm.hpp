#pragma once
/// \file
/// Task-parameterised GMM (TP-GMM): P task frames, the data seen in each frame as A_p⁻¹(x − b_p), one
/// component = one Gaussian per frame sharing a prior. EM with the likelihood π_i ∏_p N(X_p | μ_i^p, Σ_i^p);
/// reproduction for new frames by the product of the frame Gaussians mapped into the world (Eq. 4) then
/// GMR (TpGmr), or by GMR in each frame then the product (TpGmrPerFrame, as pbdlib's demo_TPGMR01).
/// The online parts are noexcept and allocation-free; K and P are fixed at setup.

#include "rlfd/core/demonstration.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/detail/em_engine.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/detail/product_soa.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"

#include <Eigen/Cholesky>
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
      : priors(Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Constant(num_components, Scalar(1) / static_cast<Scalar>(num_components))),
        means(static_cast<std::size_t>(num_components), std::vector<Vector>(static_cast<std::size_t>(num_frames), Vector::Zero(dim))),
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
    return (means.empty() || means[0].empty()) ? (Dim == Eigen::Dynamic ? 0 : Dim) : static_cast<int>(means[0][0].size());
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
    if (k < 1 || p < 1) throw std::invalid_argument(std::string(who) + ": the model needs at least one component and one frame");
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
      s.means.col(i).segment(static_cast<Eigen::Index>(p) * s.D, s.D) = g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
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
      g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = s.means.col(i).segment(static_cast<Eigen::Index>(p) * s.D, s.D);
      g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = s.cov(i, p);
    }
  return g;
}

}  // namespace detail

/// The TP-GMM training data from demonstrations: element p is the D×ΣN matrix of every demonstration's
/// samples seen from its frame p, A_p⁻¹(x − b_p) (constant or per-time-step frames), demonstrations
/// concatenated in order. Throws std::invalid_argument when demonstrations disagree on D or P.
template <typename Scalar, int Dim>
std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> frame_data(const std::vector<Demonstration<Scalar, Dim>>& demos) {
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
                                  std::to_string(demos[m].samples().rows()) + ", demonstration 0 has " + std::to_string(d));
    total += demos[m].num_samples();
  }
  if (p_count == 0) throw std::invalid_argument("frame_data: the demonstrations have no task frames");
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> out(p_count,
                                                                         Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>(d, total));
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
    case EmInit::kmeans:
      detail::init_kmeans(x, options.seed, options.kmeans_restarts, options.init_regularization, model);
      break;
    case EmInit::time_bins:
    case EmInit::time_bins_pbdlib:
      if (options.time_row < 0 || options.time_row >= d)
        throw std::invalid_argument("fit_tpgmm: time_row " + std::to_string(options.time_row) + " outside the dimension " +
                                    std::to_string(d));
      detail::init_time_bins(x, options.time_row, options.init == EmInit::time_bins_pbdlib, options.init_regularization, model);
      break;
    case EmInit::given:
      throw std::invalid_argument("fit_tpgmm: EmInit::given needs the overload fit_tpgmm(frame_data, initial_model, options)");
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

/// Outcome of a frame update or product.
enum class ProductStatus {
  ok,             ///< product up to date
  invalid_frame,  ///< a frame was rejected (non-finite or singular A); the previous frame is kept
  degenerate      ///< a product precision was not positive definite; that component is inactive
};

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

/// The product of the frame Gaussians mapped into the world for the current frames, per component (Eq. 4):
/// Σ̂_i = (Σ_p (A_p Σ_i^p A_pᵀ)⁻¹)⁻¹, μ̂_i = Σ̂_i Σ_p (A_p Σ_i^p A_pᵀ)⁻¹ (A_p μ_i^p + b_p).
/// Precisions Λ_i^p = (Σ_i^p)⁻¹ and η_i^p = Λ_i^p μ_i^p are stored at setup; with B_p = A_p⁻ᵀ and
/// c_p = A_p⁻¹ b_p a frame costs Λ += B_p Λ_i^p B_pᵀ, η += B_p (η_i^p + Λ_i^p c_p). The product is cached
/// while the frames are still. set_frame and update are noexcept and allocation-free.
/// Speed: set_frame detects the contiguous block-diagonal structure of B_p (exact zeros, e.g. the paper's
/// rigid frames blockdiag(1, R, L(q)) give blocks {0}, {1..3}, {4..7}) and update skips the zero blocks;
/// all kernels are whole-column axpys (vectorised for a fixed Dim such as 8) with one Cholesky per component.
/// With orthogonal_frames, B_p = A_p (no inversion). The result equals the dense formula up to rounding.
/// Fast path (float/double, D = 8, fixed or dynamic Dim): when every frame's B_p is zero outside the rigid
/// blocks {0}, {1..3}, {4..7} (the paper's frames, identities, any refinement), update() runs the
/// structure-of-arrays kernel detail::RigidProductSoa (components side by side in SIMD lanes, only the
/// non-zero blocks, symmetric outputs computed once); otherwise the generic kernel below.
template <typename Scalar, int Dim = Eigen::Dynamic>
class TpgmmProduct {
 public:
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;
  /// Whether this instantiation has the SoA fast path (float/double and Dim 8 or dynamic).
  static constexpr bool kHasFastPath = detail::SoaLanes<Scalar>::value > 0 && (Dim == 8 || Dim == Eigen::Dynamic);

  /// Precomputes precisions; the frames start as identities. Throws std::invalid_argument on an invalid model.
  explicit TpgmmProduct(const TaskParameterizedGmm<Scalar>& model, bool orthogonal_frames = false)
      : orthogonal_(orthogonal_frames) {
    model.validate("TpgmmProduct");
    if (Dim != Eigen::Dynamic && model.dim() != Dim)
      throw std::invalid_argument("TpgmmProduct: the model has dimension " + std::to_string(model.dim()) +
                                  ", the type fixes " + std::to_string(Dim));
    k_ = model.num_components();
    p_ = model.num_frames();
    d_ = model.dim();
    const std::size_t kp = static_cast<std::size_t>(k_) * static_cast<std::size_t>(p_);
    lambda_.assign(kp, Matrix::Zero(d_, d_));
    eta_.assign(kp, Vector::Zero(d_));
    mu_.assign(kp, Vector::Zero(d_));
    sigma_.assign(kp, Matrix::Zero(d_, d_));
    Matrix l(d_, d_), linv(d_, d_);
    for (int i = 0; i < k_; ++i)
      for (int p = 0; p < p_; ++p) {
        l = model.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
        if (!detail::cholesky_in_place(l))
          throw std::invalid_argument("TpgmmProduct: covariance of component " + std::to_string(i) + ", frame " +
                                      std::to_string(p) + " is not positive definite");
        Matrix& lam = lambda_[idx(i, p)];
        detail::spd_inverse_from_cholesky(l, linv, lam);
        eta_[idx(i, p)].noalias() = lam * model.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
        mu_[idx(i, p)] = model.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
        sigma_[idx(i, p)] = model.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
      }
    a_.assign(static_cast<std::size_t>(p_), Matrix::Identity(d_, d_));
    b_.assign(static_cast<std::size_t>(p_), Vector::Zero(d_));
    bt_.assign(static_cast<std::size_t>(p_), Matrix::Identity(d_, d_));
    c_.assign(static_cast<std::size_t>(p_), Vector::Zero(d_));
    product_.priors = model.priors;
    product_.means.assign(static_cast<std::size_t>(k_), Vector::Zero(d_));
    product_.covariances.assign(static_cast<std::size_t>(k_), Matrix::Identity(d_, d_));
    valid_.assign(static_cast<std::size_t>(k_), false);
    work_.setZero(d_, d_);
    work2_.setZero(d_, d_);
    acc_.setZero(d_, d_);
    v_.setZero(d_, d_);
    vr_.setZero(d_, d_);
    vacc_.setZero(d_);
    vtmp_.setZero(d_);
    const std::size_t pd = static_cast<std::size_t>(p_) * static_cast<std::size_t>(d_);
    blk_first_.assign(pd, 0);
    blk_last_.assign(pd, 0);
    rigid_.assign(static_cast<std::size_t>(p_), 0);
    for (int p = 0; p < p_; ++p) {
      detail::contiguous_blocks(bt_[static_cast<std::size_t>(p)], block_first(p), block_last(p));
      rigid_[static_cast<std::size_t>(p)] = d_ == 8 && detail::RigidLayout8::refined_by(block_first(p), block_last(p));
    }
    if constexpr (kHasFastPath) {
      if (d_ == 8) soa_.setup(lambda_, eta_, k_, p_);
    }
    dirty_ = true;
  }

  int num_components() const noexcept { return k_; }
  int num_frames() const noexcept { return p_; }
  int dim() const noexcept { return d_; }

  /// Sets frame p to {A, b} (x_world = A x_local + b). Unchanged values keep the cached product.
  /// Returns false (frame kept) when p is out of range, a value is not finite or A is singular.
  template <typename DerivedA, typename DerivedB>
  bool set_frame(int p, const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b) noexcept {
    if (p < 0 || p >= p_ || a.rows() != d_ || a.cols() != d_ || b.size() != d_) return false;
    if (!detail::all_finite(a) || !detail::all_finite(b)) return false;
    const std::size_t s = static_cast<std::size_t>(p);
    if (a_[s] == a && b_[s] == b) return true;
    if (orthogonal_) {
      bt_[s] = a;
    } else {
      // A⁻¹ block by block over the contiguous diagonal blocks of A (A⁻¹ has the same blocks); identical to
      // Gauss–Jordan on the whole matrix (the pivot search and the eliminations only ever meet zeros
      // outside a block) at a fraction of the cost for the rigid layout. The partition is recomputed on
      // B_p below, so scratch use of this frame's partition arrays is harmless if A is singular.
      int* first = block_first(p);
      int* last = block_last(p);
      detail::contiguous_blocks(a, first, last);
      work2_.setZero();
      for (Eigen::Index j0 = 0; j0 < d_;) {
        const Eigen::Index n = last[j0] - j0 + 1;
        auto ablk = a.block(j0, j0, n, n);
        auto wblk = work_.block(j0, j0, n, n);
        auto iblk = work2_.block(j0, j0, n, n);
        if (!detail::invert_gauss_jordan(ablk, wblk, iblk)) {
          detail::contiguous_blocks(bt_[s], first, last);
          return false;
        }
        j0 += n;
      }
      bt_[s] = work2_.transpose();
    }
    a_[s] = a;
    b_[s] = b;
    c_[s].noalias() = bt_[s].transpose().lazyProduct(b);  // A⁻¹ b
    detail::contiguous_blocks(bt_[s], block_first(p), block_last(p));
    rigid_[s] = d_ == 8 && detail::RigidLayout8::refined_by(block_first(p), block_last(p));
    dirty_ = true;
    return true;
  }
  /// Sets frame p from a core TaskFrame.
  template <int FrameDim>
  bool set_frame(int p, const TaskFrame<Scalar, FrameDim>& f) noexcept {
    return set_frame(p, f.A, f.b);
  }

  /// True when a frame changed since the last update().
  bool dirty() const noexcept { return dirty_; }

  /// Recomputes the product if a frame changed (Eq. 4). Returns degenerate if a component's product
  /// precision is not positive definite (it is then marked inactive, prior 0).
  ProductStatus update() noexcept {
    if (!dirty_) return last_status_;
    last_status_ = ProductStatus::ok;
    fast_path_used_ = false;
    if constexpr (kHasFastPath) {
      bool rigid = fast_path_enabled_ && d_ == 8;
      for (int p = 0; p < p_ && rigid; ++p) rigid = rigid_[static_cast<std::size_t>(p)] != 0;
      if (rigid) {
        if (!soa_.compute(bt_.data(), c_.data(), product_.means.data(), product_.covariances.data(), valid_))
          last_status_ = ProductStatus::degenerate;
        fast_path_used_ = true;
        dirty_ = false;
        ++version_;
        return last_status_;
      }
    }
    for (int i = 0; i < k_; ++i)
      if (!update_component(i)) last_status_ = ProductStatus::degenerate;
    dirty_ = false;
    ++version_;
    return last_status_;
  }

  /// Recomputes component i alone for the current frames by the generic kernel (Eq. 4): Λ̂ = Σ_p B_p Λ_i^p B_pᵀ,
  /// η̂ = Σ_p B_p (η_i^p + Λ_i^p c_p), Σ̂ = Λ̂⁻¹, μ̂ = Σ̂ η̂; for callers that need only some components now
  /// (TpGmr with skip_negligible_components). Does not change dirty(); after frames change, call
  /// begin_partial_update() first. Returns false (component invalid) if Λ̂ is not positive definite.
  bool update_component(int i) noexcept {
    if (i < 0 || i >= k_) return false;
    acc_.setZero();
    vacc_.setZero();
    for (int p = 0; p < p_; ++p) {
      const std::size_t s = idx(i, p);
      const Matrix& bt = bt_[static_cast<std::size_t>(p)];
      const Matrix& lam = lambda_[s];
      const int* first = block_first(p);
      const int* last = block_last(p);
      // V = Λ Bᵀ by whole-column axpys, only over the non-zero block of B's row j (block-diagonal frames
      // such as blockdiag(1, R, L(q)) skip the zero blocks; a dense frame is one block).
      for (Eigen::Index j = 0; j < d_; ++j) {
        const Eigen::Index k0 = first[j], k1 = last[j];
        if constexpr (Dim != Eigen::Dynamic) {
          Vector col = bt(j, k0) * lam.col(k0);  // accumulated in registers
          for (Eigen::Index k = k0 + 1; k <= k1; ++k) col.noalias() += bt(j, k) * lam.col(k);
          v_.col(j) = col;
        } else {
          v_.col(j).noalias() = bt(j, k0) * lam.col(k0);
          for (Eigen::Index k = k0 + 1; k <= k1; ++k) v_.col(j).noalias() += bt(j, k) * lam.col(k);
        }
      }
      // η += B (η_i^p + Λ c_p), B block by block.
      vtmp_ = eta_[s];
      vtmp_.noalias() += lam.lazyProduct(c_[static_cast<std::size_t>(p)]);
      for (Eigen::Index j = 0; j < d_; ++j) {
        Scalar acc_j(0);
        for (Eigen::Index k = first[j]; k <= last[j]; ++k) acc_j += bt(j, k) * vtmp_(k);
        vacc_(j) += acc_j;
      }
      // Λ += B V: with Vᵀ = B Λ (Λ symmetric), column j of B Λ Bᵀ is Σ_k B_jk (row k of V)ᵀ; the rows of V
      // are made contiguous by one row-major copy so that these are whole-column axpys too.
      vr_ = v_;
      for (Eigen::Index j = 0; j < d_; ++j) {
        if constexpr (Dim != Eigen::Dynamic) {
          Vector col = acc_.col(j);
          for (Eigen::Index k = first[j]; k <= last[j]; ++k) col.noalias() += bt(j, k) * vr_.row(k).transpose();
          acc_.col(j) = col;
        } else {
          for (Eigen::Index k = first[j]; k <= last[j]; ++k) acc_.col(j).noalias() += bt(j, k) * vr_.row(k).transpose();
        }
      }
    }
    const std::size_t si = static_cast<std::size_t>(i);
    if (!detail::cholesky_in_place(acc_)) {  // one Cholesky per component; reads the lower triangle
      valid_[si] = false;
      return false;
    }
    detail::spd_inverse_from_cholesky(acc_, work2_, product_.covariances[si]);
    product_.means[si].noalias() = product_.covariances[si].lazyProduct(vacc_);
    valid_[si] = true;
    return true;
  }

  /// Accepts the current frames without recomputing: dirty() becomes false, version() advances, and only
  /// the components passed to update_component() afterwards are current. noexcept.
  void begin_partial_update() noexcept {
    dirty_ = false;
    fast_path_used_ = false;
    last_status_ = ProductStatus::ok;
    ++version_;
  }
  /// Frame p's B_p = A_p⁻ᵀ and c_p = A_p⁻¹ b_p (as used by the product).
  const Matrix& frame_inverse_transpose(int p) const noexcept { return bt_[static_cast<std::size_t>(p)]; }
  const Vector& frame_local_offset(int p) const noexcept { return c_[static_cast<std::size_t>(p)]; }
  /// Component i's frame-local precision Λ_i^p = (Σ_i^p)⁻¹, mean μ_i^p and covariance Σ_i^p.
  const Matrix& local_precision(int i, int p) const noexcept { return lambda_[idx(i, p)]; }
  const Vector& local_mean(int i, int p) const noexcept { return mu_[idx(i, p)]; }
  const Matrix& local_covariance(int i, int p) const noexcept { return sigma_[idx(i, p)]; }
  /// True when index j is a 1×1 diagonal block of frame p's B_p (the coordinate j is only scaled by the frame).
  bool is_scalar_block(int p, int j) const noexcept {
    const std::size_t o = static_cast<std::size_t>(p) * static_cast<std::size_t>(d_) + static_cast<std::size_t>(j);
    return blk_first_[o] == j && blk_last_[o] == j;
  }

  /// The product mixture of the last update() (world frame).
  const GaussianMixture<Scalar, Dim>& product() const noexcept { return product_; }
  /// Whether component i's product is valid.
  bool component_valid(int i) const noexcept { return valid_[static_cast<std::size_t>(i)]; }
  /// Incremented by every recomputation (lets consumers refresh caches).
  unsigned long version() const noexcept { return version_; }
  /// Allows (default) or forbids the SoA fast path (forbidding forces the generic kernel, e.g. to compare).
  void set_fast_path_enabled(bool enabled) noexcept {
    if (enabled != fast_path_enabled_) dirty_ = true;
    fast_path_enabled_ = enabled;
  }
  /// Whether the last recomputation used the SoA fast path.
  bool fast_path_used() const noexcept { return fast_path_used_; }
  const Matrix& frame_A(int p) const noexcept { return a_[static_cast<std::size_t>(p)]; }
  const Vector& frame_b(int p) const noexcept { return b_[static_cast<std::size_t>(p)]; }

 private:
  std::size_t idx(int i, int p) const noexcept { return static_cast<std::size_t>(i * p_ + p); }
  int* block_first(int p) noexcept { return blk_first_.data() + static_cast<std::size_t>(p) * static_cast<std::size_t>(d_); }
  int* block_last(int p) noexcept { return blk_last_.data() + static_cast<std::size_t>(p) * static_cast<std::size_t>(d_); }
  int k_ = 0, p_ = 0, d_ = 0;
  bool orthogonal_ = false;
  std::vector<Matrix> lambda_, sigma_, a_, bt_;
  std::vector<Vector> eta_, mu_, b_, c_;
  GaussianMixture<Scalar, Dim> product_;
  std::vector<bool> valid_;
  using RowMajorMatrix = Eigen::Matrix<Scalar, Dim, Dim, (Dim == 1 ? Eigen::ColMajor : Eigen::RowMajor)>;
  Matrix work_, work2_, acc_, v_;
  RowMajorMatrix vr_;
  Vector vacc_, vtmp_;
  std::vector<int> blk_first_, blk_last_;  ///< per frame p and index j: the block of B_p holding j
  std::vector<unsigned char> rigid_;        ///< per frame: B_p has the rigid 8-D layout (fast path applies)
  struct NoFastPath {};
  std::conditional_t<kHasFastPath, detail::RigidProductSoa<Scalar>, NoFastPath> soa_;
  bool fast_path_enabled_ = true, fast_path_used_ = false;
  bool dirty_ = true;
  ProductStatus last_status_ = ProductStatus::ok;
  unsigned long version_ = 0;
};

/// Product of the frame Gaussians for given frames (offline convenience, allocates): the world-frame mixture
/// of Eq. (4). `frames[p]` has members A and b (e.g. TaskFrame). Throws std::invalid_argument on a wrong
/// frame count, an invalid frame or a degenerate product.
template <typename Scalar, typename Frame>
GaussianMixture<Scalar> product_of_frames(const TaskParameterizedGmm<Scalar>& model, const std::vector<Frame>& frames) {
  if (static_cast<int>(frames.size()) != model.num_frames())
    throw std::invalid_argument("product_of_frames: " + std::to_string(frames.size()) + " frames given, the model has " +
                                std::to_string(model.num_frames()));
  TpgmmProduct<Scalar> prod(model);
  for (std::size_t p = 0; p < frames.size(); ++p)
    if (!prod.set_frame(static_cast<int>(p), frames[p].A, frames[p].b))
      throw std::invalid_argument("product_of_frames: frame " + std::to_string(p) + " is invalid (size, non-finite or singular A)");
  if (prod.update() != ProductStatus::ok) throw std::runtime_error("product_of_frames: a product covariance is not positive definite");
  return prod.product();
}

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
  using GmrType = Gmr<Scalar, InDim, OutDim>;
  using InVector = typename GmrType::InVector;
  using OutVector = typename GmrType::OutVector;
  using OutMatrix = typename GmrType::OutMatrix;
  using Jacobian = typename GmrType::Jacobian;
  using Workspace = typename GmrType::Workspace;

  /// Setup (allocates): precisions, GMR over the current (identity) frames. Throws std::invalid_argument.
  TpGmr(const TaskParameterizedGmm<Scalar>& model, const std::vector<int>& input_dims, const std::vector<int>& output_dims,
        const TpReproductionOptions<Scalar>& options = {})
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
  GmrStatus predict(const InVector& x, OutVector& mean, OutMatrix& covariance, Jacobian& dmean_dx, Workspace& ws) noexcept {
    update();
    form_needed(x);
    return gmr_.predict(x, mean, covariance, dmean_dx, ws);
  }

  Workspace make_workspace() const { return gmr_.make_workspace(); }
  const TpgmmProduct<Scalar, Dim>& product() const noexcept { return product_; }
  const GmrType& gmr() const noexcept { return gmr_; }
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
    if (!product_.component_valid(i) || !(v > Scalar(0)) || !(log_prior_[s] > -std::numeric_limits<Scalar>::infinity())) {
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
    status_ = ProductStatus::ok;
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
        if (!current_[static_cast<std::size_t>(i)] && (j < 0 || bound_[static_cast<std::size_t>(i)] > bound_[static_cast<std::size_t>(j)]))
          j = i;
      if (j < 0) break;
      const std::size_t sj = static_cast<std::size_t>(j);
      if (best > ninf && bound_[sj] < best + margin) break;
      if (!product_.update_component(j)) status_ = ProductStatus::degenerate;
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
  ProductStatus status_ = ProductStatus::ok;
  bool lazy_ = false;  ///< one-dimensional input: regressions set up as needed
  bool skip_ = false;  ///< skip_negligible_components in effect
  int input_ = 0;
  std::vector<unsigned char> current_;  ///< product formed for the current frames
  std::vector<unsigned char> in_gmr_;   ///< regression set up for the current frames
  std::vector<Scalar> center_, radius_, var_lo_, var_hi_, log_prior_, bound_;  ///< bounds (skipping), scratch
  std::vector<Scalar> t_mean_, t_var_, t_logc_;  ///< exact time marginal of each formed component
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
    for (int p = 0; p < model.num_frames(); ++p) gmrs_.emplace_back(model.frame_mixture(p), input_dims, output_dims, go);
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
      for (Eigen::Index c = 0; c < ni; ++c) a_in_(r, c) = a(in_idx_[static_cast<std::size_t>(r)], in_idx_[static_cast<std::size_t>(c)]);
    if (!detail::invert_gauss_jordan(a_in_, scratch_in_, scratch_in2_)) return false;
    a_in_inv_[s] = scratch_in2_;
    for (Eigen::Index r = 0; r < ni; ++r) b_in_[s](r) = b(in_idx_[static_cast<std::size_t>(r)]);
    for (Eigen::Index r = 0; r < no; ++r) {
      b_out_[s](r) = b(out_idx_[static_cast<std::size_t>(r)]);
      for (Eigen::Index c = 0; c < no; ++c) a_out_[s](r, c) = a(out_idx_[static_cast<std::size_t>(r)], out_idx_[static_cast<std::size_t>(c)]);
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
    GmrStatus status = GmrStatus::ok;
    ws.acc.setZero();
    ws.eta.setZero();
    for (int p = 0; p < num_frames(); ++p) {
      const std::size_t s = static_cast<std::size_t>(p);
      ws.x_shift = x - b_in_[s];
      ws.x_local.noalias() = a_in_inv_[s].lazyProduct(ws.x_shift);
      const GmrStatus st = gmrs_[s].predict(ws.x_local, ws.mu, ws.sigma, ws.gmr[s]);
      if (st != GmrStatus::ok) status = st;
      // world: μ' = A μ + b, Σ' = A Σ Aᵀ; then accumulate Σ'⁻¹ and Σ'⁻¹ μ'
      ws.tmp.noalias() = a_out_[s].lazyProduct(ws.mu);
      ws.tmp += b_out_[s];
      ws.work.noalias() = a_out_[s].lazyProduct(ws.sigma);
      ws.lam.noalias() = ws.work.lazyProduct(a_out_[s].transpose());
      if (!detail::cholesky_in_place(ws.lam)) return GmrStatus::no_component_active;
      detail::forward_substitute(ws.lam, ws.tmp);
      detail::backward_substitute_transposed(ws.lam, ws.tmp);  // Σ'⁻¹ μ'
      ws.eta += ws.tmp;
      detail::spd_inverse_from_cholesky(ws.lam, ws.work, ws.work2);
      ws.acc += ws.work2;
    }
    if (!detail::cholesky_in_place(ws.acc)) return GmrStatus::no_component_active;
    detail::spd_inverse_from_cholesky(ws.acc, ws.work, covariance);
    mean.noalias() = covariance.lazyProduct(ws.eta);
    if constexpr (OutDim == Eigen::Dynamic || OutDim >= 4) {
      if (quaternion_output_ >= 0 && quaternion_output_ + 4 <= mean.size()) {
        using std::sqrt;
        Scalar n2(0);
        for (Eigen::Index r = 0; r < 4; ++r) n2 += mean(quaternion_output_ + r) * mean(quaternion_output_ + r);
        const Scalar n = sqrt(n2);
        if (!(n > Scalar(64) * std::numeric_limits<Scalar>::epsilon())) return GmrStatus::degenerate_quaternion;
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
