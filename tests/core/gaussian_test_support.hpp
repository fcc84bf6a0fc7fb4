#pragma once
// Oracles shared by the Gaussian tests (gaussian.test.cpp, gaussian_product.test.cpp): random SPD
// matrices, long-double direct formulas with explicit inverses, and a minimal CSV reader for the peer data.

#include <Eigen/Dense>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace gaussian_test {
using LongMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using LongVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

// A random SPD matrix Q diag(λ) Qᵀ with eigenvalues λ in [lo, hi] (condition number ≤ hi/lo), computed in
// double and rounded to Scalar, then made exactly symmetric.
template <typename Scalar, int Dim>
Eigen::Matrix<Scalar, Dim, Dim> random_spd(std::mt19937& rng, Eigen::Index d, double lo = 0.2, double hi = 5.0) {
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(lo, hi);
  Eigen::MatrixXd m(d, d);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = normal(rng);
  const Eigen::MatrixXd q = Eigen::HouseholderQR<Eigen::MatrixXd>(m).householderQ();
  Eigen::VectorXd lambda(d);
  for (Eigen::Index i = 0; i < d; ++i) lambda(i) = uniform(rng);
  Eigen::MatrixXd s = q * lambda.asDiagonal() * q.transpose();
  s = (0.5 * (s + s.transpose())).eval();
  Eigen::Matrix<Scalar, Dim, Dim> out = s.cast<Scalar>();
  out = (Scalar(0.5) * (out + out.transpose())).eval();
  return out;
}

template <typename Scalar, int Dim>
Eigen::Matrix<Scalar, Dim, 1> random_vector(std::mt19937& rng, Eigen::Index d, double scale = 1.0) {
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::Matrix<Scalar, Dim, 1> v(d);
  for (Eigen::Index i = 0; i < d; ++i) v(i) = Scalar(normal(rng));
  return v;
}

template <typename Derived>
LongMatrix to_long(const Eigen::MatrixBase<Derived>& m) {
  return m.template cast<long double>();
}

// Direct Eq. (4) with explicit inverses, in long double: Σ = (Σ_p Σ_p⁻¹)⁻¹, μ = Σ Σ_p Σ_p⁻¹ μ_p.
inline std::pair<LongVector, LongMatrix> direct_product(const std::vector<LongVector>& means,
                                                        const std::vector<LongMatrix>& covs) {
  const Eigen::Index d = means[0].size();
  LongMatrix precision_sum = LongMatrix::Zero(d, d);
  LongVector eta = LongVector::Zero(d);
  for (std::size_t p = 0; p < means.size(); ++p) {
    const LongMatrix inv = covs[p].inverse();
    precision_sum += inv;
    eta += inv * means[p];
  }
  const LongMatrix sigma = precision_sum.inverse();
  return {sigma * eta, sigma};
}

inline long double direct_log_density(const LongVector& x, const LongVector& mu, const LongMatrix& sigma) {
  const LongVector diff = x - mu;
  const long double quad = diff.dot(sigma.inverse() * diff);
  const long double two_pi = 6.283185307179586476925286766559L;
  return -0.5L * (static_cast<long double>(x.size()) * std::log(two_pi) + std::log(sigma.determinant()) + quad);
}

// Minimal CSV reader for the peer data: header line, then numbers. Returns rows of doubles keyed by the header.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  std::size_t column(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::runtime_error("column " + name + " not found");
  }
};

inline bool read_csv(const std::string& path, Csv& csv) {
  std::ifstream in(path);
  if (!in) return false;
  std::string line;
  if (!std::getline(in, line)) return false;
  std::stringstream hs(line);
  std::string cell;
  while (std::getline(hs, cell, ',')) csv.header.push_back(cell);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ls(line);
    std::vector<double> row;
    while (std::getline(ls, cell, ',')) row.push_back(std::stod(cell));
    csv.rows.push_back(row);
  }
  return true;
}

}  // namespace gaussian_test
