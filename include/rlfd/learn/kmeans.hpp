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
#include <type_traits>
#include <vector>

namespace rlfd {

/// Settings of kmeans().
template <typename Scalar>
struct KmeansOptions {
  int restarts = 4;          ///< independent k-means++ seedings; the lowest inertia is kept
  int max_iterations = 100;  ///< Lloyd iterations per restart
  std::uint64_t seed = 1;    ///< seed of the PRNG (results are reproducible from it)
  int local_trials = 0;      ///< greedy k-means++ candidates per centre; 0 = 2 + floor(ln K)
};

/// Outcome of kmeans().
template <typename Scalar>
struct KmeansResult {
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> centers;  ///< D×K, one centre per column
  std::vector<int> labels;                                        ///< N, cluster of each sample
  std::vector<int> counts;                                        ///< K, samples per cluster
  Scalar inertia = Scalar(0);  ///< Σ_n ‖x_n − c_{label(n)}‖² of the kept restart
  int iterations = 0;          ///< Lloyd iterations of the kept restart
  bool converged = false;      ///< labels stopped changing before max_iterations
};

namespace detail {

/// Throws std::invalid_argument unless every entry of a D×N data block is finite; names the sample.
template <typename Scalar>
void require_finite_data(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, const char* who,
                         const char* what = "data") {
  for (Eigen::Index n = 0; n < data.cols(); ++n)
    for (Eigen::Index d = 0; d < data.rows(); ++d) {
      if (!detail::is_finite_value(data(d, n))) {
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

/// Packet width used by the vectorised assignment step (1 when Scalar has no SIMD packet).
template <typename Scalar>
constexpr int kmeans_packet_size() noexcept {
  if constexpr (std::is_floating_point<Scalar>::value)
    return Eigen::internal::packet_traits<Scalar>::size;
  else
    return 1;
}

/// Samples per block of the vectorised kernels below: four packets (independent FMA chains).
template <typename Scalar>
constexpr Eigen::Index kmeans_block() noexcept {
  return 4 * kmeans_packet_size<Scalar>();
}

/// Lloyd assignment step, vectorised over samples: for every sample j of the dim × np row-major copy
/// `xt` (np a multiple of kmeans_block()) the nearest centre arg[j] (as a Scalar) and its squared
/// distance best[j] = max(‖c‖² − 2cᵀx + ‖x‖², 0) — the same expansion, clamp and first-minimum tie rule
/// as squared_distances followed by minCoeff, without forming the K × N matrix.
template <typename Scalar>
void assign_nearest(const Scalar* xt, Eigen::Index dim, Eigen::Index np, const Scalar* xn, const Scalar* centers,
                    const Scalar* cn, Eigen::Index k_count, Scalar* best, Scalar* arg) noexcept {
  using P = typename Eigen::internal::packet_traits<Scalar>::type;
  constexpr Eigen::Index ps = kmeans_packet_size<Scalar>();
  constexpr int kQ = 4;
  namespace ei = Eigen::internal;
  const P zero = ei::pset1<P>(Scalar(0));
  const P minus_two = ei::pset1<P>(Scalar(-2));
  for (Eigen::Index j = 0; j < np; j += kQ * ps) {
    P b[kQ], a[kQ];
    for (int q = 0; q < kQ; ++q) {
      b[q] = zero;
      a[q] = zero;
    }
    for (Eigen::Index k = 0; k < k_count; ++k) {
      const Scalar* c = centers + k * dim;
      P s[kQ];
      for (int q = 0; q < kQ; ++q) s[q] = zero;
      for (Eigen::Index d = 0; d < dim; ++d) {
        const P cv = ei::pset1<P>(c[d]);
        const Scalar* x = xt + d * np + j;
        for (int q = 0; q < kQ; ++q) s[q] = ei::pmadd(cv, ei::ploadu<P>(x + q * ps), s[q]);
      }
      const P ck = ei::pset1<P>(cn[k]);
      const P kv = ei::pset1<P>(static_cast<Scalar>(k));
      for (int q = 0; q < kQ; ++q) {
        const P dq = ei::pmax(ei::padd(ei::pmadd(minus_two, s[q], ck), ei::ploadu<P>(xn + j + q * ps)), zero);
        if (k == 0) {
          b[q] = dq;
        } else {
          const P m = ei::pcmp_lt(dq, b[q]);
          b[q] = ei::pselect(m, dq, b[q]);
          a[q] = ei::pselect(m, kv, a[q]);
        }
      }
    }
    for (int q = 0; q < kQ; ++q) {
      ei::pstoreu(best + j + q * ps, b[q]);
      ei::pstoreu(arg + j + q * ps, a[q]);
    }
  }
}

/// out[j] = Σ_d (xt(d, j) − point_d)² for the np columns of the dim × np row-major block `xt`.
template <typename Scalar>
void squared_distances_to_point(const Scalar* xt, Eigen::Index dim, Eigen::Index np, const Scalar* point,
                                Scalar* out) noexcept {
  using P = typename Eigen::internal::packet_traits<Scalar>::type;
  constexpr Eigen::Index ps = kmeans_packet_size<Scalar>();
  namespace ei = Eigen::internal;
  for (Eigen::Index j = 0; j < np; j += 2 * ps) {  // np is a multiple of kmeans_block()
    P s0 = ei::pset1<P>(Scalar(0)), s1 = s0;
    for (Eigen::Index d = 0; d < dim; ++d) {
      const P c = ei::pset1<P>(point[d]);
      const P e0 = ei::psub(ei::ploadu<P>(xt + d * np + j), c);
      const P e1 = ei::psub(ei::ploadu<P>(xt + d * np + j + ps), c);
      s0 = ei::pmadd(e0, e0, s0);
      s1 = ei::pmadd(e1, e1, s1);
    }
    ei::pstoreu(out + j, s0);
    ei::pstoreu(out + j + ps, s1);
  }
}

/// centers.col(k) = Σ_{j: labels[j] = k} data.col(j), summed in sample order. A run of consecutive
/// samples with the same label is accumulated in a register-resident vector (fixed size Dim), which
/// performs exactly the same additions as adding the columns one by one into the matrix.
template <int Dim, typename Scalar>
void cluster_sums_fixed(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data,
                        const std::vector<int>& labels,
                        Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& centers) {
  using Vec = Eigen::Matrix<Scalar, Dim, 1>;
  const Eigen::Index dim = data.rows();
  const Eigen::Index n = data.cols();
  centers.setZero();
  Eigen::Index j = 0;
  while (j < n) {
    const int l = labels[static_cast<std::size_t>(j)];
    Eigen::Map<Vec> c(centers.data() + static_cast<Eigen::Index>(l) * dim, dim);
    Vec acc = c;
    for (; j < n && labels[static_cast<std::size_t>(j)] == l; ++j)
      acc += Eigen::Map<const Vec>(data.data() + j * dim, dim);
    c = acc;
  }
}

/// Cluster sums (update step of Lloyd), fixed-size accumulators for the common dimensions.
template <typename Scalar>
void cluster_sums(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, const std::vector<int>& labels,
                  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& centers) {
  switch (data.rows()) {
    case 2: cluster_sums_fixed<2>(data, labels, centers); break;
    case 3: cluster_sums_fixed<3>(data, labels, centers); break;
    case 4: cluster_sums_fixed<4>(data, labels, centers); break;
    case 7: cluster_sums_fixed<7>(data, labels, centers); break;
    case 8: cluster_sums_fixed<8>(data, labels, centers); break;
    default: {
      const Eigen::Index dim = data.rows();
      centers.setZero();
      for (Eigen::Index j = 0; j < data.cols(); ++j) {
        Scalar* c = centers.data() + static_cast<Eigen::Index>(labels[static_cast<std::size_t>(j)]) * dim;
        const Scalar* xj = data.data() + j * dim;
        for (Eigen::Index d = 0; d < dim; ++d) c[d] += xj[d];
      }
      break;
    }
  }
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
  if (dim == 0 || n == 0)
    throw std::invalid_argument("kmeans: data is empty (" + std::to_string(dim) + "x" + std::to_string(n) + ")");
  if (num_clusters < 1)
    throw std::invalid_argument("kmeans: number of clusters must be >= 1, got " + std::to_string(num_clusters));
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
  VectorX closest(n), candidate_d(n);
  std::vector<int> labels(static_cast<std::size_t>(n)), counts(static_cast<std::size_t>(k_count));
  // Vectorised assignment and seeding distances (float, double): a row-major copy of the samples, padded
  // to a multiple of kmeans_block() columns (the padding is never read back).
  constexpr bool kVectorAssign = detail::kmeans_packet_size<Scalar>() > 1;
  constexpr Eigen::Index kPack = detail::kmeans_block<Scalar>();
  const Eigen::Index np = kVectorAssign ? (n + kPack - 1) / kPack * kPack : 0;
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> xt;
  VectorX xn_pad, best_d, best_arg, center_norms, seed_d, best_closest(n);
  if constexpr (kVectorAssign) {
    xt.setZero(dim, np);
    xt.leftCols(n) = data;
    xn_pad.setZero(np);
    xn_pad.head(n) = sq_norms;
    best_d.resize(np);
    best_arg.resize(np);
    center_norms.resize(k_count);
    seed_d.resize(np);
  }
  MatrixX dist(kVectorAssign ? 0 : k_count, kVectorAssign ? 0 : n);

  for (int restart = 0; restart < options.restarts; ++restart) {
    // --- greedy k-means++ seeding
    Eigen::Index first = static_cast<Eigen::Index>(rng.uniform_int(static_cast<std::uint64_t>(n)));
    centers.col(0) = data.col(first);
    // ‖x_j − x_c‖² of every sample j to sample c
    auto distances_to = [&](Eigen::Index c, VectorX& out) {
      if constexpr (kVectorAssign) {
        detail::squared_distances_to_point(xt.data(), dim, np, data.col(c).data(), seed_d.data());
        out = seed_d.head(n);
      } else {
        out = (data.colwise() - data.col(c)).colwise().squaredNorm().transpose();
      }
    };
    distances_to(first, closest);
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
        distances_to(cand, candidate_d);
        candidate_d = candidate_d.cwiseMin(closest);
        const double pot = static_cast<double>(candidate_d.sum());
        if (pot < best_potential) {
          best_potential = pot;
          best_candidate = cand;
          best_closest.swap(candidate_d);
        }
      }
      centers.col(k) = data.col(best_candidate);
      closest.swap(best_closest);  // min(closest, distances to the new centre), kept from its trial
    }

    // --- Lloyd iterations
    std::fill(labels.begin(), labels.end(), -1);
    int iter = 0;
    bool converged = false;
    for (iter = 1; iter <= options.max_iterations; ++iter) {
      bool changed = false;
      if constexpr (kVectorAssign) {
        center_norms = centers.colwise().squaredNorm().transpose();
        detail::assign_nearest(xt.data(), dim, np, xn_pad.data(), centers.data(), center_norms.data(), k_count,
                               best_d.data(), best_arg.data());
        for (Eigen::Index j = 0; j < n; ++j) {
          closest(j) = best_d(j);
          const int arg = static_cast<int>(best_arg(j));
          if (labels[static_cast<std::size_t>(j)] != arg) {
            labels[static_cast<std::size_t>(j)] = arg;
            changed = true;
          }
        }
      } else {
        detail::squared_distances(data, sq_norms, centers, dist);
        for (Eigen::Index j = 0; j < n; ++j) {
          Eigen::Index arg;
          closest(j) = dist.col(j).minCoeff(&arg);
          if (labels[static_cast<std::size_t>(j)] != static_cast<int>(arg)) {
            labels[static_cast<std::size_t>(j)] = static_cast<int>(arg);
            changed = true;
          }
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
      detail::cluster_sums(data, labels, centers);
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
