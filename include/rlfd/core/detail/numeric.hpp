#pragma once
/// \file
/// Scalar-generic numeric helpers (they work for float, double and autodiff-like scalars, for which
/// std::isfinite and Eigen's allFinite() are not available).

#include <Eigen/Core>

namespace rlfd {
namespace detail {

/// True when x is neither NaN nor ±inf: x − x is 0 exactly for every finite x and NaN otherwise.
template <typename Scalar>
bool is_finite_value(const Scalar& x) noexcept {
  return x - x == Scalar(0);
}

/// True when every entry of m is finite (see is_finite_value).
template <typename Derived>
bool all_finite_values(const Eigen::DenseBase<Derived>& m) noexcept {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!is_finite_value(m(i, j))) return false;
  return true;
}

}  // namespace detail
}  // namespace rlfd
