#pragma once
// Seeded synthetic mixtures for the learning tests: well-separated D-dimensional Gaussian mixtures and
// samples drawn from them with the project's own PRNG (reproducible on every standard library).

#include "rlfd/learn/detail/random.hpp"
#include "rlfd/learn/gmm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>

#include <vector>

namespace rlfd {
namespace test {

/// A random K-component mixture in `dim` dimensions whose means are `separation` apart (at least) in
/// units of the largest standard deviation; covariances are random SPD with eigenvalues in [0.25, 1].
inline GaussianMixture<double> random_mixture(int k, int dim, double separation, std::uint64_t seed) {
  detail::Rng rng(seed);
  GaussianMixture<double> g(k, dim);
  for (int i = 0; i < k; ++i) {
    Eigen::MatrixXd q = Eigen::MatrixXd::Zero(dim, dim);
    for (int r = 0; r < dim; ++r)
      for (int c = 0; c < dim; ++c) q(r, c) = rng.normal();
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(q);
    const Eigen::MatrixXd u = qr.householderQ();
    Eigen::VectorXd ev(dim);
    for (int r = 0; r < dim; ++r) ev(r) = 0.25 + 0.75 * rng.uniform();
    g.covariances[static_cast<std::size_t>(i)] = u * ev.asDiagonal() * u.transpose();
    g.priors(i) = 1.0 + rng.uniform();
  }
  g.priors /= g.priors.sum();
  // means on a random simplex-like arrangement, rejected until separated
  for (int i = 0; i < k; ++i) {
    for (int attempt = 0;; ++attempt) {
      Eigen::VectorXd m(dim);
      for (int r = 0; r < dim; ++r) m(r) = separation * 1.5 * (2.0 * rng.uniform() - 1.0);
      bool ok = true;
      for (int j = 0; j < i; ++j)
        if ((m - g.means[static_cast<std::size_t>(j)]).norm() < separation) ok = false;
      if (ok || attempt > 10000) {
        g.means[static_cast<std::size_t>(i)] = m;
        break;
      }
    }
  }
  return g;
}

/// N samples from a mixture (D×N) and the true component of each.
inline Eigen::MatrixXd sample_mixture(const GaussianMixture<double>& g, int n, std::uint64_t seed,
                                      std::vector<int>* labels = nullptr) {
  detail::Rng rng(seed);
  const int dim = g.dim();
  std::vector<Eigen::MatrixXd> chol;
  for (const auto& c : g.covariances) chol.push_back(Eigen::LLT<Eigen::MatrixXd>(c).matrixL());
  Eigen::MatrixXd x(dim, n);
  if (labels) labels->assign(static_cast<std::size_t>(n), 0);
  for (int j = 0; j < n; ++j) {
    double u = rng.uniform(), acc = 0.0;
    int comp = g.num_components() - 1;
    for (int i = 0; i < g.num_components(); ++i) {
      acc += g.priors(i);
      if (u < acc) {
        comp = i;
        break;
      }
    }
    Eigen::VectorXd z(dim);
    for (int r = 0; r < dim; ++r) z(r) = rng.normal();
    x.col(j) = g.means[static_cast<std::size_t>(comp)] + chol[static_cast<std::size_t>(comp)] * z;
    if (labels) (*labels)[static_cast<std::size_t>(j)] = comp;
  }
  return x;
}

}  // namespace test
}  // namespace rlfd
