#pragma once
/// \file
/// Multivariate Gaussians N(μ, Σ) with the Cholesky factor held, affine maps, and the product of
/// P Gaussians (Eq. (4) of the paper) with an allocation-free workspace form for the online path.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <vector>

#include "rlfd/core/assert.hpp"
#include "rlfd/core/detail/numeric.hpp"

namespace rlfd {

/// Why a covariance matrix was rejected.
enum class CovarianceStatus {
  kOk = 0,
  kEmpty,                ///< 0×0
  kNotSquare,            ///< rows ≠ cols
  kNonFinite,            ///< contains NaN or ±inf
  kNotSymmetric,         ///< |Σ − Σᵀ| exceeds the tolerance (see check_covariance)
  kNotPositiveDefinite,  ///< the Cholesky factorisation failed
};

/// A short English description of a CovarianceStatus.
inline const char* to_string(CovarianceStatus status) noexcept {
  switch (status) {
    case CovarianceStatus::kOk: return "ok";
    case CovarianceStatus::kEmpty: return "covariance is empty (0x0)";
    case CovarianceStatus::kNotSquare: return "covariance is not square";
    case CovarianceStatus::kNonFinite: return "covariance contains NaN or inf";
    case CovarianceStatus::kNotSymmetric: return "covariance is not symmetric";
    case CovarianceStatus::kNotPositiveDefinite: return "covariance is not positive definite";
  }
  return "unknown";
}

namespace detail {

/// Tolerance on |Σ_ij − Σ_ji| relative to max|Σ|: sqrt(eps). Round-off in A Σ Aᵀ or in a sum of outer
/// products is far below it; a genuinely asymmetric matrix is far above it.
template <typename Scalar>
Scalar symmetry_tolerance() noexcept {
  using std::sqrt;
  return sqrt(Eigen::NumTraits<Scalar>::epsilon());
}

/// Largest |Σ_ij − Σ_ji| relative to max|Σ_ij| (0 for a zero matrix).
template <typename Derived>
typename Derived::Scalar relative_asymmetry(const Eigen::MatrixBase<Derived>& m) noexcept {
  using Scalar = typename Derived::Scalar;
  using std::abs;
  Scalar worst = Scalar(0);
  Scalar largest = Scalar(0);
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      const Scalar a = abs(m(i, j));
      if (a > largest) largest = a;
      if (i < j) {
        const Scalar d = abs(m(i, j) - m(j, i));
        if (d > worst) worst = d;
      }
    }
  }
  return largest > Scalar(0) ? worst / largest : Scalar(0);
}

/// Symmetrises a square matrix in place: m_ij = m_ji = (m_ij + m_ji)/2.
template <typename Derived>
void symmetrize_in_place(Eigen::MatrixBase<Derived>& m) noexcept {
  using Scalar = typename Derived::Scalar;
  for (Eigen::Index j = 0; j < m.cols(); ++j) {
    for (Eigen::Index i = j + 1; i < m.rows(); ++i) {
      const Scalar s = Scalar(0.5) * (m(i, j) + m(j, i));
      m(i, j) = s;
      m(j, i) = s;
    }
  }
}

/// log(2π).
template <typename Scalar>
Scalar log_two_pi() noexcept {
  return Scalar(1.8378770664093454836);
}

}  // namespace detail

/// Checks that `covariance` is square, finite, symmetric (to sqrt(eps) relative) and positive definite
/// (its Cholesky factorisation succeeds). Allocates for dynamic sizes; for setup and learning code.
template <typename Derived>
CovarianceStatus check_covariance(const Eigen::MatrixBase<Derived>& covariance) {
  using Scalar = typename Derived::Scalar;
  using Plain = Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime>;
  if (covariance.rows() == 0 || covariance.cols() == 0) return CovarianceStatus::kEmpty;
  if (covariance.rows() != covariance.cols()) return CovarianceStatus::kNotSquare;
  if (!detail::all_finite_values(covariance)) return CovarianceStatus::kNonFinite;
  if (detail::relative_asymmetry(covariance) > detail::symmetry_tolerance<Scalar>())
    return CovarianceStatus::kNotSymmetric;
  Eigen::LLT<Plain> llt(covariance);
  if (llt.info() != Eigen::Success) return CovarianceStatus::kNotPositiveDefinite;
  return CovarianceStatus::kOk;
}

/// A multivariate Gaussian N(μ, Σ) of dimension Dim (or Eigen::Dynamic). Holds μ, Σ (symmetrised),
/// the Cholesky factor L (Σ = L Lᵀ), the precision Σ⁻¹ and log det Σ. Immutable once built: the
/// constructor guarantees Σ is symmetric positive definite.
template <typename Scalar, int Dim = Eigen::Dynamic>
class Gaussian {
 public:
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;
  using Cholesky = Eigen::LLT<Matrix>;
  static constexpr int kDim = Dim;

  /// Standard normal N(0, I) for a fixed Dim; an empty (0-dimensional) Gaussian for Dynamic, to be assigned.
  Gaussian() : Gaussian(Dim == Eigen::Dynamic ? Eigen::Index(0) : Eigen::Index(Dim)) {}

  /// Standard normal N(0, I) of dimension `dim` (must equal Dim when Dim is fixed).
  explicit Gaussian(Eigen::Index dim) {
    check_argument(dim >= 0 && (Dim == Eigen::Dynamic || dim == Dim), "Gaussian: dimension ", dim,
                   " does not match the compile-time dimension ", Dim);
    mean_ = Vector::Zero(dim);
    covariance_ = Matrix::Identity(dim, dim);
    precision_ = Matrix::Identity(dim, dim);
    cholesky_.compute(covariance_);
    log_det_ = Scalar(0);
  }

  /// N(mean, covariance). Throws std::invalid_argument, naming the reason, when the sizes disagree or
  /// the covariance is not finite, not symmetric (beyond sqrt(eps) relative round-off; the matrix is
  /// then symmetrised) or not positive definite (the message gives its smallest eigenvalue).
  Gaussian(const Vector& mean, const Matrix& covariance) : mean_(mean), covariance_(covariance) {
    check_argument(mean_.size() > 0, "Gaussian: empty mean (dimension 0)");
    check_argument(covariance_.rows() == mean_.size() && covariance_.cols() == mean_.size(), "Gaussian: covariance is ",
                   covariance_.rows(), "x", covariance_.cols(), " but the mean has ", mean_.size(), " entries");
    check_argument(detail::all_finite_values(mean_), "Gaussian: mean contains NaN or inf");
    check_argument(detail::all_finite_values(covariance_), "Gaussian: covariance contains NaN or inf");
    const Scalar asym = detail::relative_asymmetry(covariance_);
    check_argument(!(asym > detail::symmetry_tolerance<Scalar>()),
                   "Gaussian: covariance is not symmetric (max |S_ij - S_ji| / max |S_ij| = ", asym, ", tolerance ",
                   detail::symmetry_tolerance<Scalar>(), ")");
    detail::symmetrize_in_place(covariance_);
    cholesky_.compute(covariance_);
    if (cholesky_.info() != Eigen::Success || !detail::all_finite_values(cholesky_.matrixLLT())) {
      if constexpr (std::is_floating_point<Scalar>::value) {
        Eigen::SelfAdjointEigenSolver<Matrix> eig(covariance_, Eigen::EigenvaluesOnly);
        throw_invalid_argument("Gaussian: covariance (", mean_.size(), "x", mean_.size(),
                               ") is not positive definite (smallest eigenvalue ", eig.eigenvalues()(0), ")");
      } else {
        throw_invalid_argument("Gaussian: covariance (", mean_.size(), "x", mean_.size(),
                               ") is not positive definite (Cholesky factorisation failed)");
      }
    }
    finish_setup();
  }

  /// Dimension D.
  Eigen::Index dim() const noexcept { return mean_.size(); }
  /// Mean μ.
  const Vector& mean() const noexcept { return mean_; }
  /// Covariance Σ (exactly symmetric).
  const Matrix& covariance() const noexcept { return covariance_; }
  /// Cholesky factorisation of Σ (lower factor L, Σ = L Lᵀ).
  const Cholesky& cholesky() const noexcept { return cholesky_; }
  /// Precision Σ⁻¹ (exactly symmetric).
  const Matrix& precision() const noexcept { return precision_; }
  /// log det Σ = 2 Σ_i log L_ii.
  Scalar log_determinant() const noexcept { return log_det_; }

  /// Squared Mahalanobis distance (x − μ)ᵀ Σ⁻¹ (x − μ), by a triangular solve with L.
  /// Allocation-free for a fixed Dim; allocates one vector for Dynamic.
  template <typename Derived>
  Scalar mahalanobis_squared(const Eigen::MatrixBase<Derived>& x) const noexcept {
    Vector z = x - mean_;
    cholesky_.matrixL().solveInPlace(z);
    return z.squaredNorm();
  }

  /// Log-density log N(x | μ, Σ) = −½ (D log 2π + log det Σ + (x − μ)ᵀ Σ⁻¹ (x − μ)).
  template <typename Derived>
  Scalar log_density(const Eigen::MatrixBase<Derived>& x) const noexcept {
    return Scalar(-0.5) *
           (Scalar(static_cast<double>(dim())) * detail::log_two_pi<Scalar>() + log_det_ + mahalanobis_squared(x));
  }

  /// Density N(x | μ, Σ) (may underflow to 0 far from the mean; prefer log_density).
  template <typename Derived>
  Scalar density(const Eigen::MatrixBase<Derived>& x) const noexcept {
    using std::exp;
    return exp(log_density(x));
  }

  /// The distribution of A x + b for x ~ N(μ, Σ): N(A μ + b, A Σ Aᵀ). A is OutDim×D. Throws
  /// std::invalid_argument when the sizes disagree or A Σ Aᵀ is not positive definite (A rank-deficient).
  template <typename DerivedA, typename DerivedB>
  Gaussian<Scalar, DerivedA::RowsAtCompileTime> transformed(const Eigen::MatrixBase<DerivedA>& A,
                                                            const Eigen::MatrixBase<DerivedB>& b) const {
    constexpr int OutDim = DerivedA::RowsAtCompileTime;
    static_assert(
        DerivedA::ColsAtCompileTime == Dim || DerivedA::ColsAtCompileTime == Eigen::Dynamic || Dim == Eigen::Dynamic,
        "Gaussian::transformed: A has the wrong number of columns");
    check_argument(A.cols() == dim(), "Gaussian::transformed: A has ", A.cols(), " columns, expected ", dim());
    check_argument(A.rows() == b.size(), "Gaussian::transformed: A has ", A.rows(), " rows but b has ", b.size(),
                   " entries");
    using OutVector = Eigen::Matrix<Scalar, OutDim, 1>;
    using OutMatrix = Eigen::Matrix<Scalar, OutDim, OutDim>;
    const OutVector m = A * mean_ + b;
    const OutMatrix s = A * covariance_ * A.transpose();
    return Gaussian<Scalar, OutDim>(m, s);
  }

 private:
  void finish_setup() {
    using std::log;
    const Eigen::Index d = dim();
    precision_.setIdentity(d, d);
    cholesky_.solveInPlace(precision_);
    detail::symmetrize_in_place(precision_);
    log_det_ = Scalar(0);
    for (Eigen::Index i = 0; i < d; ++i) log_det_ += log(cholesky_.matrixLLT()(i, i));
    log_det_ *= Scalar(2);
  }

  Vector mean_;
  Matrix covariance_;
  Cholesky cholesky_;
  Matrix precision_;
  Scalar log_det_ = Scalar(0);
};

/// Free-function form of Gaussian::transformed: N(A μ + b, A Σ Aᵀ).
template <typename Scalar, int Dim, typename DerivedA, typename DerivedB>
Gaussian<Scalar, DerivedA::RowsAtCompileTime> affine_transform(const Gaussian<Scalar, Dim>& g,
                                                               const Eigen::MatrixBase<DerivedA>& A,
                                                               const Eigen::MatrixBase<DerivedB>& b) {
  return g.transformed(A, b);
}

/// Outcome of a product of Gaussians in the workspace form.
enum class GaussianProductStatus {
  kOk = 0,
  kEmpty,                ///< no factor was added
  kDimensionMismatch,    ///< a factor's size differs from the workspace's
  kNonFinite,            ///< a factor (or the result) contains NaN or inf
  kNotPositiveDefinite,  ///< a factor's covariance, or the sum of precisions, is not SPD
};

/// A short English description of a GaussianProductStatus.
inline const char* to_string(GaussianProductStatus status) noexcept {
  switch (status) {
    case GaussianProductStatus::kOk: return "ok";
    case GaussianProductStatus::kEmpty: return "no Gaussians to multiply";
    case GaussianProductStatus::kDimensionMismatch: return "a factor has the wrong dimension";
    case GaussianProductStatus::kNonFinite: return "a factor or the result contains NaN or inf";
    case GaussianProductStatus::kNotPositiveDefinite:
      return "a covariance or the sum of precisions is not positive definite";
  }
  return "unknown";
}

/// Workspace for the product of P Gaussians, Eq. (4):
///   Σ = (Σ_p Σ_p⁻¹)⁻¹,   μ = Σ Σ_p Σ_p⁻¹ μ_p.
/// Allocated once (constructor / resize); then reset(), add() each factor, finish(). Every step is
/// noexcept and never allocates. After a failed finish() mean() and covariance() are zero (never NaN
/// from a bad factor) and status() says why.
///
///     GaussianProductWorkspace<double, 8> ws;
///     ws.reset();
///     for (p...) ws.add(world_gaussian[p]);           // or add_affine(A_p, b_p, mu_p, sigma_p)
///     if (ws.finish() == GaussianProductStatus::kOk) use(ws.mean(), ws.covariance());
template <typename Scalar, int Dim = Eigen::Dynamic>
class GaussianProductWorkspace {
 public:
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;

  /// A workspace for Gaussians of dimension `dim` (defaults to Dim; required for Dynamic).
  explicit GaussianProductWorkspace(Eigen::Index dim = (Dim == Eigen::Dynamic ? 0 : Dim)) { resize(dim); }

  /// Re-sizes the workspace (allocates for Dynamic). Throws std::invalid_argument on a bad size.
  void resize(Eigen::Index dim) {
    check_argument(dim >= 0 && (Dim == Eigen::Dynamic || dim == Dim), "GaussianProductWorkspace: dimension ", dim,
                   " does not match the compile-time dimension ", Dim);
    precision_sum_.setZero(dim, dim);
    eta_.setZero(dim);
    mean_.setZero(dim);
    covariance_.setZero(dim, dim);
    scratch_matrix_.setZero(dim, dim);
    scratch_matrix2_.setZero(dim, dim);
    scratch_vector_.setZero(dim);
    llt_.compute(Matrix::Identity(dim, dim));
    reset();
  }

  /// Dimension of the Gaussians this workspace multiplies.
  Eigen::Index dim() const noexcept { return mean_.size(); }

  /// Starts a new product: clears the accumulated precision and information vector.
  void reset() noexcept {
    precision_sum_.setZero();
    eta_.setZero();
    count_ = 0;
    status_ = GaussianProductStatus::kEmpty;
    pending_ = GaussianProductStatus::kOk;
  }

  /// Adds a factor given by its precision Λ_p = Σ_p⁻¹ and mean μ_p (the cheapest form).
  template <typename DerivedM, typename DerivedP>
  void add_precision(const Eigen::MatrixBase<DerivedM>& mean, const Eigen::MatrixBase<DerivedP>& precision) noexcept {
    if (mean.size() != dim() || precision.rows() != dim() || precision.cols() != dim()) {
      pending_ = GaussianProductStatus::kDimensionMismatch;
      return;
    }
    precision_sum_ += precision;
    eta_.noalias() += precision * mean;
    ++count_;
  }

  /// Adds a Gaussian factor (uses its stored precision).
  template <int GDim>
  void add(const Gaussian<Scalar, GDim>& g) noexcept {
    add_precision(g.mean(), g.precision());
  }

  /// Adds a factor given by mean and covariance (factorises the covariance in the workspace).
  template <typename DerivedM, typename DerivedS>
  void add(const Eigen::MatrixBase<DerivedM>& mean, const Eigen::MatrixBase<DerivedS>& covariance) noexcept {
    if (mean.size() != dim() || covariance.rows() != dim() || covariance.cols() != dim()) {
      pending_ = GaussianProductStatus::kDimensionMismatch;
      return;
    }
    scratch_matrix_ = covariance;
    scratch_vector_ = mean;
    add_factor_from_scratch();
  }

  /// Adds the factor N(A μ + b, A Σ Aᵀ): a frame-local Gaussian mapped into the world by a task frame.
  template <typename DerivedA, typename DerivedB, typename DerivedM, typename DerivedS>
  void add_affine(const Eigen::MatrixBase<DerivedA>& A, const Eigen::MatrixBase<DerivedB>& b,
                  const Eigen::MatrixBase<DerivedM>& mean, const Eigen::MatrixBase<DerivedS>& covariance) noexcept {
    if (A.rows() != dim() || A.cols() != dim() || b.size() != dim() || mean.size() != dim() ||
        covariance.rows() != dim() || covariance.cols() != dim()) {
      pending_ = GaussianProductStatus::kDimensionMismatch;
      return;
    }
    scratch_vector_.noalias() = A * mean;
    scratch_vector_ += b;
    scratch_matrix2_.noalias() = A * covariance;
    scratch_matrix_.noalias() = scratch_matrix2_ * A.transpose();
    add_factor_from_scratch();
  }

  /// Computes Σ and μ of Eq. (4) from the factors added since reset(). Returns (and stores) the status;
  /// on failure mean() and covariance() are zero.
  GaussianProductStatus finish() noexcept {
    if (pending_ != GaussianProductStatus::kOk) return fail(pending_);
    if (count_ == 0) return fail(GaussianProductStatus::kEmpty);
    if (!detail::all_finite_values(precision_sum_) || !detail::all_finite_values(eta_))
      return fail(GaussianProductStatus::kNonFinite);
    detail::symmetrize_in_place(precision_sum_);
    llt_.compute(precision_sum_);
    if (llt_.info() != Eigen::Success) return fail(GaussianProductStatus::kNotPositiveDefinite);
    covariance_.setIdentity();
    llt_.solveInPlace(covariance_);
    detail::symmetrize_in_place(covariance_);
    mean_ = eta_;
    llt_.solveInPlace(mean_);
    if (!detail::all_finite_values(mean_) || !detail::all_finite_values(covariance_))
      return fail(GaussianProductStatus::kNonFinite);
    status_ = GaussianProductStatus::kOk;
    return status_;
  }

  /// reset(), add() every Gaussian of [first, first + count), finish().
  template <int GDim>
  GaussianProductStatus multiply(const Gaussian<Scalar, GDim>* first, std::size_t count) noexcept {
    reset();
    for (std::size_t p = 0; p < count; ++p) add(first[p]);
    return finish();
  }

  /// Status of the last finish() (kEmpty before any).
  GaussianProductStatus status() const noexcept { return status_; }
  /// Number of factors added since reset().
  std::size_t count() const noexcept { return count_; }
  /// Mean μ of the product (valid when status() is kOk).
  const Vector& mean() const noexcept { return mean_; }
  /// Covariance Σ of the product (valid when status() is kOk).
  const Matrix& covariance() const noexcept { return covariance_; }
  /// Precision Σ_p Σ_p⁻¹ accumulated so far (the product's precision after finish()).
  const Matrix& precision() const noexcept { return precision_sum_; }
  /// Cholesky factorisation of the product's precision (valid when status() is kOk).
  const Eigen::LLT<Matrix>& precision_cholesky() const noexcept { return llt_; }

  /// The product as a Gaussian (allocates for Dynamic; throws std::runtime_error if status() is not kOk).
  Gaussian<Scalar, Dim> result() const {
    check_runtime(status_ == GaussianProductStatus::kOk,
                  "GaussianProductWorkspace::result: product failed: ", to_string(status_));
    return Gaussian<Scalar, Dim>(mean_, covariance_);
  }

 private:
  // Factorises scratch_matrix_ (a covariance) and adds its inverse and inverse * scratch_vector_.
  void add_factor_from_scratch() noexcept {
    if (!detail::all_finite_values(scratch_matrix_) || !detail::all_finite_values(scratch_vector_)) {
      pending_ = GaussianProductStatus::kNonFinite;
      return;
    }
    detail::symmetrize_in_place(scratch_matrix_);
    llt_.compute(scratch_matrix_);
    if (llt_.info() != Eigen::Success) {
      pending_ = GaussianProductStatus::kNotPositiveDefinite;
      return;
    }
    scratch_matrix2_.setIdentity();
    llt_.solveInPlace(scratch_matrix2_);  // Σ_p⁻¹
    precision_sum_ += scratch_matrix2_;
    eta_.noalias() += scratch_matrix2_ * scratch_vector_;
    ++count_;
  }

  GaussianProductStatus fail(GaussianProductStatus why) noexcept {
    mean_.setZero();
    covariance_.setZero();
    status_ = why;
    return why;
  }

  Matrix precision_sum_;
  Vector eta_;
  Vector mean_;
  Matrix covariance_;
  Matrix scratch_matrix_;
  Matrix scratch_matrix2_;
  Vector scratch_vector_;
  Eigen::LLT<Matrix> llt_;
  std::size_t count_ = 0;
  GaussianProductStatus status_ = GaussianProductStatus::kEmpty;
  GaussianProductStatus pending_ = GaussianProductStatus::kOk;
};

/// Product of Gaussians, Eq. (4), returned as a Gaussian (setup-path convenience: allocates, and throws
/// std::invalid_argument for an empty list or mismatched sizes, std::runtime_error when Σ_p Σ_p⁻¹ is
/// not positive definite). The online path uses GaussianProductWorkspace.
template <typename Scalar, int Dim>
Gaussian<Scalar, Dim> gaussian_product(const Gaussian<Scalar, Dim>* first, std::size_t count) {
  check_argument(count > 0 && first != nullptr, "gaussian_product: no Gaussians to multiply");
  const Eigen::Index d = first[0].dim();
  for (std::size_t p = 0; p < count; ++p)
    check_argument(first[p].dim() == d, "gaussian_product: Gaussian ", p, " has dimension ", first[p].dim(),
                   ", Gaussian 0 has ", d);
  GaussianProductWorkspace<Scalar, Dim> ws(d);
  const GaussianProductStatus status = ws.multiply(first, count);
  check_runtime(status == GaussianProductStatus::kOk, "gaussian_product: ", to_string(status));
  return ws.result();
}

/// Product of Gaussians, Eq. (4), of every Gaussian in the vector (see the pointer overload).
template <typename Scalar, int Dim>
Gaussian<Scalar, Dim> gaussian_product(const std::vector<Gaussian<Scalar, Dim>>& gaussians) {
  return gaussian_product(gaussians.data(), gaussians.size());
}

}  // namespace rlfd
