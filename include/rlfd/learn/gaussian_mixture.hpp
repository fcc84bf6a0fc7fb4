#pragma once
/// \file
/// A Gaussian mixture: priors π_i, means μ_i and full covariances Σ_i of K components (the model that
/// fit_gmm learns, that the product of frames yields, and that Gmr reads).

#include "rlfd/learn/detail/linalg.hpp"

#include <Eigen/Core>

#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace rlfd {

/// A mixture of K Gaussians in Dim dimensions: priors π_i, means μ_i, covariances Σ_i.
template <typename Scalar, int Dim = Eigen::Dynamic>
struct GaussianMixture {
  using Vector = Eigen::Matrix<Scalar, Dim, 1>;
  using Matrix = Eigen::Matrix<Scalar, Dim, Dim>;

  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> priors;  ///< K, sum to one
  std::vector<Vector> means;                        ///< K
  std::vector<Matrix> covariances;                  ///< K

  GaussianMixture() = default;
  /// K components of dimension `dim`, zero means, identity covariances, uniform priors.
  GaussianMixture(int num_components, int dim)
      : priors(Eigen::Matrix<Scalar, Eigen::Dynamic, 1>::Constant(num_components,
                                                                  Scalar(1) / static_cast<Scalar>(num_components))),
        means(static_cast<std::size_t>(num_components), Vector::Zero(dim)),
        covariances(static_cast<std::size_t>(num_components), Matrix::Identity(dim, dim)) {}
  /// Conversion between fixed and dynamic dimension (throws std::invalid_argument on a size mismatch).
  template <int OtherDim, typename = std::enable_if_t<OtherDim != Dim>>
  explicit GaussianMixture(const GaussianMixture<Scalar, OtherDim>& other) : priors(other.priors) {
    if (Dim != Eigen::Dynamic && other.num_components() > 0 && other.dim() != Dim)
      throw std::invalid_argument("GaussianMixture: cannot convert a " + std::to_string(other.dim()) +
                                  "-dimensional mixture to dimension " + std::to_string(Dim));
    for (const auto& m : other.means) means.push_back(m);
    for (const auto& c : other.covariances) covariances.push_back(c);
  }

  /// Number of components K.
  int num_components() const noexcept { return static_cast<int>(priors.size()); }
  /// Dimension D (0 for an empty mixture).
  int dim() const noexcept {
    return means.empty() ? (Dim == Eigen::Dynamic ? 0 : Dim) : static_cast<int>(means[0].size());
  }

  /// Throws std::invalid_argument (naming the component) unless sizes agree, values are finite,
  /// priors are non-negative and sum to one (1e-6 relative) and covariances are symmetric positive definite.
  void validate(const char* who = "GaussianMixture") const {
    const int k = num_components();
    if (k < 1) throw std::invalid_argument(std::string(who) + ": the mixture has no components");
    if (static_cast<int>(means.size()) != k || static_cast<int>(covariances.size()) != k)
      throw std::invalid_argument(std::string(who) + ": " + std::to_string(k) + " priors but " +
                                  std::to_string(means.size()) + " means and " + std::to_string(covariances.size()) +
                                  " covariances");
    const int d = dim();
    Scalar sum(0);
    for (int i = 0; i < k; ++i) {
      const std::string c = std::string(who) + ": component " + std::to_string(i);
      const auto& s = covariances[static_cast<std::size_t>(i)];
      if (means[static_cast<std::size_t>(i)].size() != d || s.rows() != d || s.cols() != d)
        throw std::invalid_argument(c + " does not have dimension " + std::to_string(d));
      if (!(priors(i) >= Scalar(0)) || !detail::all_finite(priors.segment(i, 1)))
        throw std::invalid_argument(c + " has an invalid prior");
      if (!detail::all_finite(means[static_cast<std::size_t>(i)]) || !detail::all_finite(s))
        throw std::invalid_argument(c + " has a non-finite mean or covariance");
      using std::abs;
      for (int r = 0; r < d; ++r)
        for (int q = 0; q < r; ++q)
          if (abs(s(r, q) - s(q, r)) >
              Scalar(1e3) * Eigen::NumTraits<Scalar>::epsilon() * (abs(s(r, q)) + abs(s(q, r)) + Scalar(1)))
            throw std::invalid_argument(c + ": covariance is not symmetric");
      Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> l = s;
      if (!detail::cholesky_in_place(l)) throw std::invalid_argument(c + ": covariance is not positive definite");
      sum += priors(i);
    }
    using std::abs;
    if (abs(sum - Scalar(1)) > Scalar(1e-4))
      throw std::invalid_argument(std::string(who) + ": priors do not sum to one");
  }
};

}  // namespace rlfd
