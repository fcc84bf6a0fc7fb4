#pragma once
/// \file
/// Small dense linear-algebra kernels for the learning module: in-place Cholesky, triangular solves,
/// inverses. Written as plain loops over Eigen expressions so that they never allocate (usable on the
/// online path with fixed or preallocated dynamic matrices) and work with any Scalar type.

#include "rlfd/core/detail/numeric.hpp"

#include <Eigen/Core>

#include <cmath>
#include <type_traits>

namespace rlfd {
namespace detail {

/// Lower Cholesky factor in place: on success `a` holds L (upper triangle zeroed) with a = L Lᵀ.
/// Reads only the lower triangle. Returns false (a left partly overwritten) if a is not positive
/// definite or holds a non-finite value. Left-looking by columns: column j receives the axpys
/// −L_jk L_:k over whole columns (vectorised for fixed sizes; the rows above j are scratch, zeroed after).
template <typename Derived>
bool cholesky_in_place(Eigen::MatrixBase<Derived>& a) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::sqrt;
  constexpr int kRows = Derived::RowsAtCompileTime;
  const Eigen::Index n = a.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    Scalar d;
    if constexpr (kRows != Eigen::Dynamic) {
      // fixed size: the column is accumulated in registers
      Eigen::Matrix<Scalar, kRows, 1> col = a.col(j);
      for (Eigen::Index k = 0; k < j; ++k) col -= a(j, k) * a.col(k);
      d = col(j);
      if (!(d > Scalar(0)) || !(d < Eigen::NumTraits<Scalar>::highest())) return false;
      d = sqrt(d);
      a.col(j) = col * (Scalar(1) / d);
    } else {
      for (Eigen::Index k = 0; k < j; ++k) {
        const Scalar f = a(j, k);
        a.col(j) -= f * a.col(k);
      }
      d = a(j, j);
      if (!(d > Scalar(0)) || !(d < Eigen::NumTraits<Scalar>::highest())) return false;
      d = sqrt(d);
      a.col(j) *= Scalar(1) / d;
    }
    a(j, j) = d;
    a.col(j).head(j).setZero();
  }
  return true;
}

/// Solves L y = b in place (b may have several columns); L lower triangular with non-zero diagonal.
template <typename DerivedL, typename DerivedB>
void forward_substitute(const Eigen::MatrixBase<DerivedL>& l, Eigen::MatrixBase<DerivedB>& b) noexcept {
  using Scalar = typename DerivedB::Scalar;
  const Eigen::Index n = l.rows();
  for (Eigen::Index c = 0; c < b.cols(); ++c) {
    for (Eigen::Index i = 0; i < n; ++i) {
      Scalar s = b(i, c);
      for (Eigen::Index k = 0; k < i; ++k) s -= l(i, k) * b(k, c);
      b(i, c) = s / l(i, i);
    }
  }
}

/// Solves Lᵀ x = y in place; L lower triangular with non-zero diagonal.
template <typename DerivedL, typename DerivedB>
void backward_substitute_transposed(const Eigen::MatrixBase<DerivedL>& l, Eigen::MatrixBase<DerivedB>& b) noexcept {
  using Scalar = typename DerivedB::Scalar;
  const Eigen::Index n = l.rows();
  for (Eigen::Index c = 0; c < b.cols(); ++c) {
    for (Eigen::Index i = n - 1; i >= 0; --i) {
      Scalar s = b(i, c);
      for (Eigen::Index k = i + 1; k < n; ++k) s -= l(k, i) * b(k, c);
      b(i, c) = s / l(i, i);
    }
  }
}

/// Inverse of a lower-triangular L into `inv` (lower triangular as well).
template <typename DerivedL, typename DerivedI>
void lower_triangular_inverse(const Eigen::MatrixBase<DerivedL>& l, Eigen::MatrixBase<DerivedI>& inv) noexcept {
  using Scalar = typename DerivedI::Scalar;
  const Eigen::Index n = l.rows();
  for (Eigen::Index c = 0; c < n; ++c) inv(c, c) = Scalar(1) / l(c, c);
  for (Eigen::Index c = 0; c < n; ++c) {
    for (Eigen::Index i = 0; i < c; ++i) inv(i, c) = Scalar(0);
    for (Eigen::Index i = c + 1; i < n; ++i) {
      Scalar s(0);
      for (Eigen::Index k = c; k < i; ++k) s -= l(i, k) * inv(k, c);
      inv(i, c) = s * inv(i, i);
    }
  }
}

/// Inverse of a symmetric positive definite matrix from its lower Cholesky factor L: (L Lᵀ)⁻¹ = L⁻ᵀ L⁻¹.
/// `work` is scratch of the same size: it receives Z = L⁻ᵀ (upper triangular), column i of which is
/// (e_i − Σ_{k<i} L_ik Z_:k) / L_ii — whole-column axpys with independent columns, vectorised for fixed
/// sizes; then column c of the inverse is Σ_{k≥c} Z_ck Z_:k. Only L's lower triangle is read.
template <typename DerivedL, typename DerivedW, typename DerivedI>
void spd_inverse_from_cholesky(const Eigen::MatrixBase<DerivedL>& l, Eigen::MatrixBase<DerivedW>& work,
                               Eigen::MatrixBase<DerivedI>& inv) noexcept {
  using Scalar = typename DerivedI::Scalar;
  constexpr int kRows = DerivedW::RowsAtCompileTime;
  const Eigen::Index n = l.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar inv_d = Scalar(1) / l(i, i);
    if constexpr (kRows != Eigen::Dynamic) {
      Eigen::Matrix<Scalar, kRows, 1> z = Eigen::Matrix<Scalar, kRows, 1>::Zero();
      for (Eigen::Index k = 0; k < i; ++k) z -= l(i, k) * work.col(k);
      z(i) = Scalar(1);
      work.col(i) = z * inv_d;
    } else {
      work.col(i).setZero();
      for (Eigen::Index k = 0; k < i; ++k) work.col(i) -= l(i, k) * work.col(k);
      work(i, i) = Scalar(1);
      work.col(i) *= inv_d;
    }
  }
  for (Eigen::Index c = 0; c < n; ++c) {
    if constexpr (kRows != Eigen::Dynamic) {
      Eigen::Matrix<Scalar, kRows, 1> s = work(c, c) * work.col(c);
      for (Eigen::Index k = c + 1; k < n; ++k) s += work(c, k) * work.col(k);
      inv.col(c) = s;
    } else {
      inv.col(c) = work(c, c) * work.col(c);
      for (Eigen::Index k = c + 1; k < n; ++k) inv.col(c) += work(c, k) * work.col(k);
    }
  }
}

/// log det(L Lᵀ) = 2 Σ log L_jj.
template <typename DerivedL>
typename DerivedL::Scalar log_det_from_cholesky(const Eigen::MatrixBase<DerivedL>& l) noexcept {
  using Scalar = typename DerivedL::Scalar;
  using std::log;
  Scalar s(0);
  for (Eigen::Index j = 0; j < l.rows(); ++j) s += log(l(j, j));
  return Scalar(2) * s;
}

/// General inverse by Gauss–Jordan elimination with partial pivoting. `work` (same size as a) is
/// scratch; `inv` receives a⁻¹. Returns false when a pivot is zero or non-finite (a singular).
template <typename DerivedA, typename DerivedW, typename DerivedI>
bool invert_gauss_jordan(const Eigen::MatrixBase<DerivedA>& a, Eigen::MatrixBase<DerivedW>& work,
                         Eigen::MatrixBase<DerivedI>& inv) noexcept {
  using Scalar = typename DerivedI::Scalar;
  using std::abs;
  const Eigen::Index n = a.rows();
  work = a;
  inv.setIdentity();
  for (Eigen::Index c = 0; c < n; ++c) {
    Eigen::Index piv = c;
    Scalar best = abs(work(c, c));
    for (Eigen::Index r = c + 1; r < n; ++r) {
      if (abs(work(r, c)) > best) {
        best = abs(work(r, c));
        piv = r;
      }
    }
    if (!(best > Scalar(0)) || !(best < Eigen::NumTraits<Scalar>::highest())) return false;
    if (piv != c) {
      work.row(piv).swap(work.row(c));
      inv.row(piv).swap(inv.row(c));
    }
    const Scalar d = Scalar(1) / work(c, c);
    work.row(c) *= d;
    inv.row(c) *= d;
    for (Eigen::Index r = 0; r < n; ++r) {
      if (r == c) continue;
      const Scalar f = work(r, c);
      if (f == Scalar(0)) continue;
      work.row(r) -= f * work.row(c);
      inv.row(r) -= f * inv.row(c);
    }
  }
  return true;
}

/// The finest partition of {0..n−1} into contiguous blocks that makes the square matrix m block diagonal
/// (every non-zero m(r, c) has r and c in the same block): index j belongs to [first[j], last[j]].
/// A dense matrix is one block; a diagonal one n blocks. O(n²), allocation-free.
template <typename Derived>
void contiguous_blocks(const Eigen::MatrixBase<Derived>& m, int* first, int* last) noexcept {
  using Scalar = typename Derived::Scalar;
  const Eigen::Index n = m.rows();
  Eigen::Index start = 0, end = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index q = n - 1; q > end; --q)
      if (m(j, q) != Scalar(0) || m(q, j) != Scalar(0)) {
        end = q;
        break;
      }
    if (j == end) {
      for (Eigen::Index q = start; q <= j; ++q) {
        first[q] = static_cast<int>(start);
        last[q] = static_cast<int>(j);
      }
      start = j + 1;
      end = j + 1;
    }
  }
}

/// True when every coefficient is finite (no NaN, no infinity): the library's finiteness test
/// (core/detail/numeric.hpp, by the exponent bits, so it holds under -ffast-math) for matrix expressions.
template <typename Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& m) noexcept {
  return all_finite_values(m);
}

/// ln(2π) as Scalar.
template <typename Scalar>
Scalar ln_2pi() noexcept {
  return Scalar(1.8378770664093454835606594728112);
}

}  // namespace detail
}  // namespace rlfd
