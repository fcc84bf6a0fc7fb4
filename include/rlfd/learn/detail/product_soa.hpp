#pragma once
/// \file
/// Structure-of-arrays kernel of the online product of frames (Eq. 4) for the paper's 8-D frame layout
/// A_p = blockdiag(1, R_p, L(q_p)), i.e. B_p = A_p⁻ᵀ block diagonal within the blocks {0}, {1..3}, {4..7}.
/// Every per-component quantity (the 36 lower-triangle entries of Λ_i^p, the 8 entries of η_i^p, the world
/// precision, its Cholesky factor, the covariance, the mean) is stored as a small array over a group of
/// components ("lanes"), so each arithmetic statement below does the same operation for kLanes components at
/// once (one SIMD instruction, no shuffles) and the K Cholesky sqrt/div chains run side by side.
/// Only for float and double (SoaLanes<Scalar>::value > 0); other scalars use the generic path.

#include <Eigen/Core>

#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

// Complete unrolling of the small constant-trip loops below (the block layout is a compile-time constant).
#if defined(__clang__)
#define RLFD_SOA_UNROLL _Pragma("unroll")
#elif defined(__GNUC__)
#define RLFD_SOA_UNROLL _Pragma("GCC unroll 8")
#else
#define RLFD_SOA_UNROLL
#endif

namespace rlfd {
namespace detail {

/// Number of components processed together by the SoA product (0 = no SoA path for this scalar).
template <typename Scalar>
struct SoaLanes : std::integral_constant<int, 0> {};
template <>
struct SoaLanes<double> : std::integral_constant<int, 4> {};
template <>
struct SoaLanes<float> : std::integral_constant<int, 8> {};

/// The rigid 8-D layout {0}, {1..3}, {4..7} and the packed lower-triangle index.
struct RigidLayout8 {
  static constexpr int kDim = 8;
  static constexpr int kTri = 36;  ///< entries of a packed symmetric 8×8 (lower triangle, by columns)
  static constexpr int first(int j) noexcept { return j == 0 ? 0 : (j < 4 ? 1 : 4); }
  static constexpr int last(int j) noexcept { return j == 0 ? 0 : (j < 4 ? 3 : 7); }
  /// Packed index of (r, c), r ≥ c: column c starts at Σ_{j<c} (8 − j).
  /// (r, c) with r < c is read as (c, r). Branch-free so that it folds to a constant in unrolled loops.
  static constexpr int tri(int r, int c) noexcept {
    const int hi = r >= c ? r : c, lo = r >= c ? c : r;
    return lo * 8 - (lo * (lo - 1)) / 2 + (hi - lo);
  }
  /// True when the block partition (first/last per index, see contiguous_blocks) refines this layout,
  /// i.e. a matrix with that partition is zero outside the blocks {0}, {1..3}, {4..7}.
  static bool refined_by(const int* blk_first, const int* blk_last) noexcept {
    for (int j = 0; j < kDim; ++j)
      if (blk_first[j] < first(j) || blk_last[j] > last(j)) return false;
    return true;
  }
};

/// SoA product of frames for D = 8 and frames with the rigid layout (see file comment).
/// setup() allocates; compute() is noexcept and allocation-free.
template <typename Scalar>
class RigidProductSoa {
 public:
  static constexpr int kLanes = SoaLanes<Scalar>::value;
  static_assert(kLanes > 0, "RigidProductSoa is only for float and double");
  using Lane = Eigen::Array<Scalar, kLanes, 1>;
  using Mat8 = Eigen::Matrix<Scalar, 8, 8>;
  using Vec8 = Eigen::Matrix<Scalar, 8, 1>;
  using L = RigidLayout8;
  static constexpr int kPerFrame = L::kTri + 8;  ///< lanes per (group, frame): Λ (packed) then η

  /// Stores Λ_i^p and η_i^p (lambda[i * P + p], eta[i * P + p], each 8×8 / 8) in SoA form; the padding
  /// components of the last group get Λ = I, η = 0 (always positive definite, their outputs are dropped).
  template <typename MatrixT, typename VectorT>
  void setup(const std::vector<MatrixT>& lambda, const std::vector<VectorT>& eta, int num_components, int num_frames) {
    k_ = num_components;
    p_ = num_frames;
    groups_ = (k_ + kLanes - 1) / kLanes;
    data_.assign(static_cast<std::size_t>(groups_) * static_cast<std::size_t>(p_) * kPerFrame, Lane::Zero());
    for (int g = 0; g < groups_; ++g)
      for (int p = 0; p < p_; ++p) {
        Lane* d = frame_data(g, p);
        for (int l = 0; l < kLanes; ++l) {
          const int i = g * kLanes + l;
          for (int c = 0; c < 8; ++c)
            for (int r = c; r < 8; ++r) {
              const std::size_t s = static_cast<std::size_t>(i * p_ + p);
              d[L::tri(r, c)](l) = i < k_ ? lambda[s](r, c) : (r == c ? Scalar(1) : Scalar(0));
            }
          for (int r = 0; r < 8; ++r)
            d[L::kTri + r](l) = i < k_ ? eta[static_cast<std::size_t>(i * p_ + p)](r) : Scalar(0);
        }
      }
    b_.assign(static_cast<std::size_t>(p_), Mat8::Identity());
    c_.assign(static_cast<std::size_t>(p_), Vec8::Zero());
  }

  /// World product for every component (Eq. 4): Λ̂ = Σ_p B_p Λ_i^p B_pᵀ, η̂ = Σ_p B_p (η_i^p + Λ_i^p c_p),
  /// Σ̂ = Λ̂⁻¹ (Cholesky), μ̂ = Σ̂ η̂. `bt[p]` is B_p (8×8, rigid layout), `c[p]` = A_p⁻¹ b_p. Components whose
  /// Λ̂ is not positive definite (or not finite) get valid[i] = false and keep their previous outputs.
  /// Returns false if any component was not valid. noexcept, allocation-free.
  template <typename MatrixB, typename VectorC, typename OutVector, typename OutMatrix>
  bool compute(const MatrixB* bt, const VectorC* c, OutVector* means, OutMatrix* covs,
               std::vector<bool>& valid) noexcept {
    for (int p = 0; p < p_; ++p) {
      b_[static_cast<std::size_t>(p)] = bt[p];
      c_[static_cast<std::size_t>(p)] = c[p];
    }
    bool all_ok = true;
    for (int g = 0; g < groups_; ++g) all_ok = group(g, means, covs, valid) && all_ok;
    return all_ok;
  }

  int num_components() const noexcept { return k_; }

 private:
  Lane* frame_data(int g, int p) noexcept {
    return data_.data() +
           (static_cast<std::size_t>(g) * static_cast<std::size_t>(p_) + static_cast<std::size_t>(p)) * kPerFrame;
  }

  template <typename OutVector, typename OutMatrix>
  bool group(int g, OutVector* means, OutMatrix* covs, std::vector<bool>& valid) noexcept {
    Lane w[L::kTri];  // world precision Λ̂, then its Cholesky factor (in place)
    Lane h[8];        // world η̂
    RLFD_SOA_UNROLL
    for (int e = 0; e < L::kTri; ++e) w[e].setZero();
    RLFD_SOA_UNROLL
    for (int r = 0; r < 8; ++r) h[r].setZero();
    for (int p = 0; p < p_; ++p)
      accumulate_frame(frame_data(g, p), b_[static_cast<std::size_t>(p)], c_[static_cast<std::size_t>(p)], w, h);

    // Cholesky Λ̂ = L Lᵀ in place (lanes side by side); a lane whose pivot is not positive (or not finite)
    // continues on a unit pivot and is marked invalid, so no NaN reaches the other lanes' outputs.
    bool ok[kLanes];
    for (int l = 0; l < kLanes; ++l) ok[l] = true;
    Lane inv_diag[8];
    RLFD_SOA_UNROLL
    for (int j = 0; j < 8; ++j) {
      Lane d = w[L::tri(j, j)];
      RLFD_SOA_UNROLL
      for (int k = 0; k < j; ++k) d -= w[L::tri(j, k)] * w[L::tri(j, k)];
      for (int l = 0; l < kLanes; ++l)
        if (!(d(l) > Scalar(0)) || !(d(l) < Eigen::NumTraits<Scalar>::highest())) {
          d(l) = Scalar(1);
          ok[l] = false;
        }
      const Lane s = d.sqrt();
      const Lane iv = s.inverse();
      w[L::tri(j, j)] = s;
      inv_diag[j] = iv;
      RLFD_SOA_UNROLL
      for (int i = j + 1; i < 8; ++i) {
        Lane a = w[L::tri(i, j)];
        RLFD_SOA_UNROLL
        for (int k = 0; k < j; ++k) a -= w[L::tri(i, k)] * w[L::tri(j, k)];
        w[L::tri(i, j)] = a * iv;
      }
    }
    // Z = L⁻¹ (lower): Z_jj = 1 / L_jj, Z_ij = −(Σ_{j≤k<i} L_ik Z_kj) / L_ii.
    Lane z[L::kTri];
    RLFD_SOA_UNROLL
    for (int j = 0; j < 8; ++j) {
      z[L::tri(j, j)] = inv_diag[j];
      RLFD_SOA_UNROLL
      for (int i = j + 1; i < 8; ++i) {
        Lane s = w[L::tri(i, j)] * z[L::tri(j, j)];
        RLFD_SOA_UNROLL
        for (int k = j + 1; k < i; ++k) s += w[L::tri(i, k)] * z[L::tri(k, j)];
        z[L::tri(i, j)] = -s * inv_diag[i];
      }
    }
    // Σ̂ = Zᵀ Z (lower triangle; w is free again and receives it), μ̂ = Σ̂ η̂.
    RLFD_SOA_UNROLL
    for (int c = 0; c < 8; ++c) {
      RLFD_SOA_UNROLL
      for (int r = c; r < 8; ++r) {
        Lane s = z[L::tri(r, r)] * z[L::tri(r, c)];
        RLFD_SOA_UNROLL
        for (int k = r + 1; k < 8; ++k) s += z[L::tri(k, r)] * z[L::tri(k, c)];
        w[L::tri(r, c)] = s;
      }
    }
    Lane m[8];
    RLFD_SOA_UNROLL
    for (int r = 0; r < 8; ++r) {
      Lane s = w[L::tri(r, 0)] * h[0];
      RLFD_SOA_UNROLL
      for (int c = 1; c < 8; ++c) s += w[L::tri(r, c)] * h[c];
      m[r] = s;
    }
    // Scatter to the per-component outputs: the packed lanes are expanded to the full column-major 8×8
    // (a constant index table), then each component copies its lane.
    static constexpr Index64 kFull = full_index_table();
    bool all_ok = true;
    for (int l = 0; l < kLanes; ++l) {
      const int i = g * kLanes + l;
      if (i >= k_) break;
      const std::size_t si = static_cast<std::size_t>(i);
      valid[si] = ok[l];
      if (!ok[l]) {
        all_ok = false;
        continue;
      }
      Scalar* cov = covs[si].data();  // 8×8 column-major (fixed or dynamic with 8 rows)
      for (int e = 0; e < 64; ++e) cov[e] = w[kFull.v[e]](l);
      Scalar* mean = means[si].data();
      for (int r = 0; r < 8; ++r) mean[r] = m[r](l);
    }
    return all_ok;
  }

  /// w += B Λ Bᵀ (lower triangle), h += B (η + Λ c), for one frame, using only the rigid blocks of B:
  /// T_kc = Σ_{l∈blk(c)} Λ_kl B_cl (k ≥ first(c)), then (B Λ Bᵀ)_rc = Σ_{k∈blk(r)} B_rk T_kc for r ≥ c.
  static void accumulate_frame(const Lane* lam, const Mat8& b, const Vec8& c, Lane* w, Lane* h) noexcept {
    const Lane* eta = lam + L::kTri;
    // v = η + Λ c, skipping the blocks of c that are exactly zero (rigid frames b = [0, p, 0] give
    // c = [0, Rᵀp, 0]: 24 instead of 64 lane operations); the branches are the same for every group.
    Lane v[8];
    RLFD_SOA_UNROLL
    for (int r = 0; r < 8; ++r) v[r] = eta[r];
    if (c(0) != Scalar(0)) {
      RLFD_SOA_UNROLL
      for (int r = 0; r < 8; ++r) v[r] += c(0) * lam[L::tri(r, 0)];
    }
    if (c(1) != Scalar(0) || c(2) != Scalar(0) || c(3) != Scalar(0)) {
      RLFD_SOA_UNROLL
      for (int r = 0; r < 8; ++r) {
        Lane s = v[r];
        RLFD_SOA_UNROLL
        for (int k = 1; k < 4; ++k) s += c(k) * lam[L::tri(r, k)];
        v[r] = s;
      }
    }
    if (c(4) != Scalar(0) || c(5) != Scalar(0) || c(6) != Scalar(0) || c(7) != Scalar(0)) {
      RLFD_SOA_UNROLL
      for (int r = 0; r < 8; ++r) {
        Lane s = v[r];
        RLFD_SOA_UNROLL
        for (int k = 4; k < 8; ++k) s += c(k) * lam[L::tri(r, k)];
        v[r] = s;
      }
    }
    RLFD_SOA_UNROLL
    for (int r = 0; r < 8; ++r) {
      Lane s = h[r];
      for (int k = L::first(r); k <= L::last(r); ++k) s += b(r, k) * v[k];
      h[r] = s;
    }
    RLFD_SOA_UNROLL
    for (int col = 0; col < 8; ++col) {
      Lane t[8];
      RLFD_SOA_UNROLL
      for (int k = L::first(col); k < 8; ++k) {
        Lane s = b(col, L::first(col)) * lam[L::tri(k, L::first(col))];
        for (int l = L::first(col) + 1; l <= L::last(col); ++l) s += b(col, l) * lam[L::tri(k, l)];
        t[k] = s;
      }
      RLFD_SOA_UNROLL
      for (int r = col; r < 8; ++r) {
        Lane s = w[L::tri(r, col)];
        for (int k = L::first(r); k <= L::last(r); ++k) s += b(r, k) * t[k];
        w[L::tri(r, col)] = s;
      }
    }
  }

  struct Index64 {
    int v[64];
  };
  static constexpr Index64 full_index_table() noexcept {
    Index64 t{};
    for (int c = 0; c < 8; ++c)
      for (int r = 0; r < 8; ++r) t.v[r + 8 * c] = L::tri(r, c);
    return t;
  }

  int k_ = 0, p_ = 0, groups_ = 0;
  std::vector<Lane> data_;  ///< [group][frame][Λ packed (36) | η (8)]
  std::vector<Mat8> b_;
  std::vector<Vec8> c_;
};

}  // namespace detail
}  // namespace rlfd
