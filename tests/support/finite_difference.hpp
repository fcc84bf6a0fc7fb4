#pragma once
/// \file
/// Central finite differences, the oracle for every analytic gradient and Jacobian.

#include <Eigen/Core>

#include <cmath>
#include <limits>

namespace rlfd {
namespace test {

/// A step that balances truncation (h²) and round-off (eps/h) for central differences: eps^(1/3).
template <typename Scalar>
Scalar central_difference_step() {
  using std::cbrt;
  return cbrt(std::numeric_limits<Scalar>::epsilon());
}

/// Jacobian of f: R^n -> R^m at x by central differences, column j = (f(x + h e_j) - f(x - h e_j)) / 2h.
/// `f` takes an Eigen vector and returns an Eigen vector (any expression convertible to VectorX).
template <typename Scalar, typename Function>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> central_jacobian(
    Function&& f, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& x, Scalar h = central_difference_step<Scalar>()) {
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  const VectorX f0 = f(x);
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> jac(f0.size(), x.size());
  VectorX xp = x;
  VectorX xm = x;
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    xp(j) = x(j) + h;
    xm(j) = x(j) - h;
    const VectorX fp = f(xp);
    const VectorX fm = f(xm);
    jac.col(j) = (fp - fm) / (Scalar(2) * h);
    xp(j) = x(j);
    xm(j) = x(j);
  }
  return jac;
}

/// Derivative of a scalar function of one variable by central differences.
template <typename Scalar, typename Function>
Scalar central_derivative(Function&& f, Scalar x, Scalar h = central_difference_step<Scalar>()) {
  return (f(x + h) - f(x - h)) / (Scalar(2) * h);
}

}  // namespace test
}  // namespace rlfd
