#pragma once
/// \file
/// k-means clustering with k-means++ seeding, several seeded restarts (the best inertia wins) and
/// empty-cluster repair. Used to initialise EM (learn/gmm.hpp, learn/tpgmm.hpp).

#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/detail/random.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// Settings of kmeans().
template <typename Scalar>
struct KmeansOptions {
  int restarts = 4;            ///< independent k-means++ seedings; the lowest inertia is kept
  int max_iterations = 100;    ///< Lloyd iterations per restart
  std::uint64_t seed = 1;      ///< seed of the PRNG (results are reproducible from it)
  int local_trials = 0;        ///< greedy k-means++ candidates per centre; 0 = 2 + floor(ln K)
};

/// Outcome of kmeans().
template <typename Scalar>
struct KmeansResult {
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> centers;  ///< D×K, one centre per column
  std::vector<int> labels;                                        ///< N, cluster of each sample
  std::vector<int> counts;                                        ///< K, samples per cluster
  Scalar inertia = Scalar(0);   ///< Σ_n ‖x_n − c_{label(n)}‖² of the kept restart
  int iterations = 0;           ///< Lloyd iterations of the kept restart
  bool converged = false;       ///< labels stopped changing before max_iterations
};

namespace detail {

/// Throws std::invalid_argument unless every entry of a D×N data block is finite; names the sample.
template <typename Scalar>
void require_finite_data(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, const char* who,
                         const char* what = "data") {
  for (Eigen::Index n = 0; n < data.cols(); ++n)
    for (Eigen::Index d = 0; d < data.rows(); ++d) {
      const Scalar v = data(d, n);
      if (!(v == v) || !(v < Eigen::NumTraits<Scalar>::highest()) || !(v > Eigen::NumTraits<Scalar>::lowest())) {
        std::ostringstream os;
        os << who << ": " << what << " sample " << n << ", dimension " << d << " is not finite";
        throw std::invalid_argument(os.str());
      }
    }
}

/// Squared distances dist(k, n) = ‖x_n − c_k‖² via the expansion ‖c‖² − 2cᵀx + ‖x‖² (one matrix
/// product), clamped at zero.
template <typename Scalar>
void squared_distances(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                       const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& data_sq_norms,
                       const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& centers,
                       Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& dist) {
  dist.noalias() = Scalar(-2) * centers.transpose() * data;
  dist.colwise() += centers.colwise().squaredNorm().transpose();
  dist.rowwise() += data_sq_norms.transpose();
  dist = dist.cwiseMax(Scalar(0));
}

}  // namespace detail

/// k-means (Lloyd) of the columns of `data` (D×N) into K clusters, seeded by greedy k-means++ and
/// restarted `options.restarts` times; the restart with the lowest inertia is returned. A cluster that
/// becomes empty is re-seeded with the sample farthest from its centre.
/// Throws std::invalid_argument for empty data, K < 1, K > N, non-finite samples or bad options.
template <typename Scalar>
KmeansResult<Scalar> kmeans(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int num_clusters,
                            const KmeansOptions<Scalar>& options = {}) {
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using std::log;
  const Eigen::Index dim = data.rows();
  const Eigen::Index n = data.cols();
  if (dim == 0 || n == 0) throw std::invalid_argument("kmeans: data is empty (" + std::to_string(dim) + "x" +
                                                      std::to_string(n) + ")");
  if (num_clusters < 1) throw std::invalid_argument("kmeans: number of clusters must be >= 1, got " +
                                                    std::to_string(num_clusters));
  if (num_clusters > n)
    throw std::invalid_argument("kmeans: number of clusters (" + std::to_string(num_clusters) +
                                ") exceeds the number of samples (" + std::to_string(n) + ")");
  if (options.restarts < 1 || options.max_iterations < 1)
    throw std::invalid_argument("kmeans: restarts and max_iterations must be >= 1");
  detail::require_finite_data(data, "kmeans");

  const Eigen::Index k_count = num_clusters;
  const int trials = options.local_trials > 0
                         ? options.local_trials
                         : 2 + static_cast<int>(std::floor(std::log(static_cast<double>(num_clusters))));
  detail::Rng rng(options.seed);
  const VectorX sq_norms = data.colwise().squaredNorm().transpose();

  KmeansResult<Scalar> best;
  bool have_best = false;
  MatrixX centers(dim, k_count);
  MatrixX dist(k_count, n);
  VectorX closest(n), candidate_d(n);
  std::vector<int> labels(static_cast<std::size_t>(n)), counts(static_cast<std::size_t>(k_count));

  for (int restart = 0; restart < options.restarts; ++restart) {
    // --- greedy k-means++ seeding
    Eigen::Index first = static_cast<Eigen::Index>(rng.uniform_int(static_cast<std::uint64_t>(n)));
    centers.col(0) = data.col(first);
    closest = (data.colwise() - centers.col(0)).colwise().squaredNorm().transpose();
    for (Eigen::Index k = 1; k < k_count; ++k) {
      const double potential = static_cast<double>(closest.sum());
      Eigen::Index best_candidate = -1;
      double best_potential = std::numeric_limits<double>::infinity();
      for (int trial = 0; trial < trials; ++trial) {
        Eigen::Index cand = n - 1;
        if (potential > 0.0) {
          const double target = rng.uniform() * potential;
          double acc = 0.0;
          for (Eigen::Index j = 0; j < n; ++j) {
            acc += static_cast<double>(closest(j));
            if (acc > target) {
              cand = j;
              break;
            }
          }
        } else {
          cand = static_cast<Eigen::Index>(rng.uniform_int(static_cast<std::uint64_t>(n)));
        }
        candidate_d = (data.colwise() - data.col(cand)).colwise().squaredNorm().transpose().cwiseMin(closest);
        const double pot = static_cast<double>(candidate_d.sum());
        if (pot < best_potential) {
          best_potential = pot;
          best_candidate = cand;
        }
      }
      centers.col(k) = data.col(best_candidate);
      closest = closest.cwiseMin((data.colwise() - centers.col(k)).colwise().squaredNorm().transpose());
    }

    // --- Lloyd iterations
    std::fill(labels.begin(), labels.end(), -1);
    int iter = 0;
    bool converged = false;
    for (iter = 1; iter <= options.max_iterations; ++iter) {
      detail::squared_distances(data, sq_norms, centers, dist);
      bool changed = false;
      for (Eigen::Index j = 0; j < n; ++j) {
        Eigen::Index arg;
        closest(j) = dist.col(j).minCoeff(&arg);
        if (labels[static_cast<std::size_t>(j)] != static_cast<int>(arg)) {
          labels[static_cast<std::size_t>(j)] = static_cast<int>(arg);
          changed = true;
        }
      }
      // Empty-cluster repair: move the sample farthest from its centre into the empty cluster.
      std::fill(counts.begin(), counts.end(), 0);
      for (int l : labels) ++counts[static_cast<std::size_t>(l)];
      for (Eigen::Index k = 0; k < k_count; ++k) {
        if (counts[static_cast<std::size_t>(k)] > 0) continue;
        Eigen::Index far = 0;
        Scalar far_d(-1);
        for (Eigen::Index j = 0; j < n; ++j) {
          if (counts[static_cast<std::size_t>(labels[static_cast<std::size_t>(j)])] > 1 && closest(j) > far_d) {
            far_d = closest(j);
            far = j;
          }
        }
        --counts[static_cast<std::size_t>(labels[static_cast<std::size_t>(far)])];
        labels[static_cast<std::size_t>(far)] = static_cast<int>(k);
        counts[static_cast<std::size_t>(k)] = 1;
        closest(far) = Scalar(0);
        changed = true;
      }
      // Update step.
      centers.setZero();
      for (Eigen::Index j = 0; j < n; ++j) centers.col(labels[static_cast<std::size_t>(j)]) += data.col(j);
      for (Eigen::Index k = 0; k < k_count; ++k)
        centers.col(k) /= static_cast<Scalar>(counts[static_cast<std::size_t>(k)]);
      if (!changed) {
        converged = true;
        break;
      }
    }
    if (iter > options.max_iterations) iter = options.max_iterations;
    // Exact inertia of the final assignment.
    Scalar inertia(0);
    for (Eigen::Index j = 0; j < n; ++j)
      inertia += (data.col(j) - centers.col(labels[static_cast<std::size_t>(j)])).squaredNorm();
    if (!have_best || inertia < best.inertia) {
      have_best = true;
      best.centers = centers;
      best.labels = labels;
      best.counts = counts;
      best.inertia = inertia;
      best.iterations = iter;
      best.converged = converged;
    }
  }
  return best;
}

}  // namespace rlfd
