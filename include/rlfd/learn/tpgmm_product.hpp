#pragma once
/// \file
/// The product of a TP-GMM's frame Gaussians for the current task frames (Eq. 4): the world-frame mixture
/// the online reproduction regresses on. TpgmmProduct caches it while the frames are still; set_frame and
/// update are noexcept and allocation-free, K and P fixed at setup.

#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/detail/product_soa.hpp"
#include "rlfd/learn/gaussian_mixture.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rlfd {

/// Outcome of a frame update or product.
enum class ProductStatus {
  kOk,            ///< product up to date
  kInvalidFrame,  ///< a frame was rejected (non-finite or singular A); the previous frame is kept
  kDegenerate     ///< a product precision was not positive definite; that component is inactive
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
    last_status_ = ProductStatus::kOk;
    fast_path_used_ = false;
    if constexpr (kHasFastPath) {
      bool rigid = fast_path_enabled_ && d_ == 8;
      for (int p = 0; p < p_ && rigid; ++p) rigid = rigid_[static_cast<std::size_t>(p)] != 0;
      if (rigid) {
        if (!soa_.compute(bt_.data(), c_.data(), product_.means.data(), product_.covariances.data(), valid_))
          last_status_ = ProductStatus::kDegenerate;
        fast_path_used_ = true;
        dirty_ = false;
        ++version_;
        return last_status_;
      }
    }
    for (int i = 0; i < k_; ++i)
      if (!update_component(i)) last_status_ = ProductStatus::kDegenerate;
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
    last_status_ = ProductStatus::kOk;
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
  int* block_first(int p) noexcept {
    return blk_first_.data() + static_cast<std::size_t>(p) * static_cast<std::size_t>(d_);
  }
  int* block_last(int p) noexcept {
    return blk_last_.data() + static_cast<std::size_t>(p) * static_cast<std::size_t>(d_);
  }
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
  std::vector<unsigned char> rigid_;       ///< per frame: B_p has the rigid 8-D layout (fast path applies)
  struct NoFastPath {};
  std::conditional_t<kHasFastPath, detail::RigidProductSoa<Scalar>, NoFastPath> soa_;
  bool fast_path_enabled_ = true, fast_path_used_ = false;
  bool dirty_ = true;
  ProductStatus last_status_ = ProductStatus::kOk;
  unsigned long version_ = 0;
};

/// Product of the frame Gaussians for given frames (offline convenience, allocates): the world-frame mixture
/// of Eq. (4). `frames[p]` has members A and b (e.g. TaskFrame). Throws std::invalid_argument on a wrong
/// frame count, an invalid frame or a degenerate product.
template <typename Scalar, typename Frame>
GaussianMixture<Scalar> product_of_frames(const TaskParameterizedGmm<Scalar>& model, const std::vector<Frame>& frames) {
  if (static_cast<int>(frames.size()) != model.num_frames())
    throw std::invalid_argument("product_of_frames: " + std::to_string(frames.size()) +
                                " frames given, the model has " + std::to_string(model.num_frames()));
  TpgmmProduct<Scalar> prod(model);
  for (std::size_t p = 0; p < frames.size(); ++p)
    if (!prod.set_frame(static_cast<int>(p), frames[p].A, frames[p].b))
      throw std::invalid_argument("product_of_frames: frame " + std::to_string(p) +
                                  " is invalid (size, non-finite or singular A)");
  if (prod.update() != ProductStatus::kOk)
    throw std::runtime_error("product_of_frames: a product covariance is not positive definite");
  return prod.product();
}

}  // namespace rlfd
