#pragma once
/// \file
/// Dynamic time warping with the paper's pose cost (Eqs. 1–3): the DTW core, local costs,
/// reference selection, and alignment onto the reference's time base. The learned-weights loop, which
/// fits a GMM and a GMR on the aligned set, is learn/dtw_weights.hpp.
///
/// Conventions
/// - A sequence is a matrix whose columns are samples. The first sequence ("reference", index i,
///   length N) and the second ("query", index j, length M) are not interchangeable when the local
///   cost has per-reference-time weights.
/// - Recursion: D(i,j) = c(i,j) + min(D(i-1,j-1), D(i-1,j), D(i,j-1)), D(0,0) = c(0,0); the DTW cost
///   is D(N-1, M-1). The path starts at (0,0) and ends at (N-1,M-1) (both end pairs included).
/// - Ties are broken deterministically: the diagonal predecessor (i-1,j-1) wins, then (i-1,j), then
///   (i,j-1) (a later candidate replaces the best only when strictly smaller).
/// - Band (Sakoe–Chiba): only cells with |i - j| <= w are allowed; w is widened to |N - M| so the end
///   pair stays reachable (pbdlib's DTW.m rule), or, with widen_band = false, a narrower band throws.
/// - pbdlib's DTW is reproduced by EuclideanDtwCost (local cost = Euclidean norm; pbdlib's weighted
///   variant = sqrt(w)-scaled inputs = EuclideanDtwCost with weights w) and the band above; its returned
///   path omits the final (N-1, M-1) pair, ours includes it.

#include "rlfd/core/quaternion.hpp"
#include "rlfd/learn/detail/dtw_math.hpp"
#include "rlfd/learn/detail/dtw_parallel.hpp"
#include "rlfd/learn/detail/dtw_sweep.hpp"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd {

/// Options of one DTW alignment.
struct DtwOptions {
  /// Sakoe–Chiba half-width w (cells with |i - j| <= w). Negative: no band.
  Eigen::Index band = -1;
  /// Widen a band narrower than |N - M| to |N - M| (true, pbdlib's rule) or throw (false).
  bool widen_band = true;
};

/// One pair of the warping path: reference sample i matched with query sample j.
struct DtwPair {
  Eigen::Index i;
  Eigen::Index j;
  friend bool operator==(const DtwPair& a, const DtwPair& b) noexcept { return a.i == b.i && a.j == b.j; }
  friend bool operator!=(const DtwPair& a, const DtwPair& b) noexcept { return !(a == b); }
};

/// Cost and optimal warping path.
template <typename Scalar>
struct DtwResult {
  Scalar cost = Scalar(0);
  std::vector<DtwPair> path;
};

/// Reusable buffers: after the first call with a given (or larger) size, dtw_cost / dtw_path with the
/// same workspace do not allocate. Contents are internal.
template <typename Scalar>
class DtwWorkspace {
 public:
  DtwWorkspace() = default;
  /// Reserves room for sequences of lengths n and m (and the path form when with_path).
  DtwWorkspace(Eigen::Index n, Eigen::Index m, bool with_path = true) { reserve(n, m, with_path); }
  /// Reserves room for sequences of lengths n and m (and the path form when with_path).
  void reserve(Eigen::Index n, Eigen::Index m, bool with_path = true) { buffers.reserve(n, m, with_path); }

  detail::DtwBuffers<Scalar> buffers;  ///< internal
};

namespace detail {
inline void check_dtw_lengths(Eigen::Index n, Eigen::Index m, const char* who) {
  if (n <= 0 || m <= 0) {
    std::ostringstream os;
    os << who << ": " << (n <= 0 ? "the reference" : "the query") << " sequence is empty (" << (n <= 0 ? n : m)
       << " samples); DTW needs at least one sample on each side";
    throw std::invalid_argument(os.str());
  }
}
}  // namespace detail

/// DTW cost only, O(min(N, M)) memory. `cost` is either a callable cost(i, j) -> Scalar for
/// 0 <= i < n, 0 <= j < m, or a cost object with fill_antidiagonal (EuclideanDtwCost, PoseDtwCost).
/// Throws std::invalid_argument for an empty sequence, a band that cannot reach the end, or a local
/// cost that is NaN, infinite or negative (naming the pair).
template <typename Scalar, typename Cost>
Scalar dtw_cost(const Cost& cost, Eigen::Index n, Eigen::Index m, const DtwOptions& options,
                DtwWorkspace<Scalar>& workspace) {
  detail::check_dtw_lengths(n, m, "dtw_cost");
  const Eigen::Index w = detail::dtw_effective_band(n, m, options.band, options.widen_band, "dtw_cost");
  return detail::dtw_sweep<false, Scalar>(cost, n, m, w, workspace.buffers, static_cast<std::vector<DtwPair>*>(nullptr),
                                          "dtw_cost");
}

/// DTW cost and optimal warping path (written to `path`, from (0,0) to (n-1,m-1)); two step bits per
/// cell (N·M/4 bytes) in the workspace. Same cost forms and errors as dtw_cost.
template <typename Scalar, typename Cost>
Scalar dtw_path(const Cost& cost, Eigen::Index n, Eigen::Index m, const DtwOptions& options,
                DtwWorkspace<Scalar>& workspace, std::vector<DtwPair>& path) {
  detail::check_dtw_lengths(n, m, "dtw_path");
  const Eigen::Index w = detail::dtw_effective_band(n, m, options.band, options.widen_band, "dtw_path");
  return detail::dtw_sweep<true, Scalar>(cost, n, m, w, workspace.buffers, &path, "dtw_path");
}

/// dtw_cost for a cost object that knows its sizes (rows() = N, cols() = M).
template <typename Scalar, typename Cost>
Scalar dtw_cost(const Cost& cost, const DtwOptions& options, DtwWorkspace<Scalar>& workspace) {
  return dtw_cost<Scalar>(cost, cost.rows(), cost.cols(), options, workspace);
}

/// dtw_path for a cost object that knows its sizes (rows() = N, cols() = M).
template <typename Scalar, typename Cost>
Scalar dtw_path(const Cost& cost, const DtwOptions& options, DtwWorkspace<Scalar>& workspace,
                std::vector<DtwPair>& path) {
  return dtw_path<Scalar>(cost, cost.rows(), cost.cols(), options, workspace, path);
}

namespace detail {
template <typename Scalar>
void check_finite_sequence(const Eigen::Ref<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& x,
                           const char* who, const std::string& name) {
  if (x.cols() == 0) {
    throw std::invalid_argument(std::string(who) + ": " + name + " is empty (0 samples)");
  }
  if (x.rows() == 0) {
    throw std::invalid_argument(std::string(who) + ": " + name + " has 0 rows (dimension 0)");
  }
  for (Eigen::Index s = 0; s < x.cols(); ++s) {
    for (Eigen::Index r = 0; r < x.rows(); ++r) {
      if (!detail::is_finite_value(x(r, s))) {
        std::ostringstream os;
        os << who << ": " << name << ", sample " << s << ", row " << r << " is " << x(r, s)
           << " (samples must be finite)";
        throw std::invalid_argument(os.str());
      }
    }
  }
}
}  // namespace detail

/// Weighted Euclidean local cost c(i,j) = sqrt(sum_d w_d (a_d,i - b_d,j)^2), for any dimension
/// (2-D handwriting, joint angles, ...). Weights default to 1; a zero weight ignores a row (e.g. time).
/// The data are copied into a structure-of-arrays layout (query reversed) so anti-diagonal strips are
/// contiguous; assign() reuses the buffers and does not allocate once they are large enough.
template <typename Scalar>
class EuclideanDtwCost {
 public:
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  EuclideanDtwCost() = default;
  /// See assign().
  EuclideanDtwCost(const Eigen::Ref<const MatrixX>& reference, const Eigen::Ref<const MatrixX>& query,
                   const Eigen::Ref<const VectorX>& weights = VectorX()) {
    assign(reference, query, weights);
  }

  /// Sets the sequences (D×N and D×M) and the per-dimension weights (size D, >= 0, or empty = all 1).
  /// Throws std::invalid_argument on empty input, mismatched dimensions, non-finite samples or bad weights.
  void assign(const Eigen::Ref<const MatrixX>& reference, const Eigen::Ref<const MatrixX>& query,
              const Eigen::Ref<const VectorX>& weights = VectorX()) {
    detail::check_finite_sequence<Scalar>(reference, "EuclideanDtwCost", "the reference");
    detail::check_finite_sequence<Scalar>(query, "EuclideanDtwCost", "the query");
    if (reference.rows() != query.rows()) {
      std::ostringstream os;
      os << "EuclideanDtwCost: dimension mismatch: the reference has " << reference.rows() << " rows, the query "
         << query.rows();
      throw std::invalid_argument(os.str());
    }
    if (weights.size() != 0 && weights.size() != reference.rows()) {
      std::ostringstream os;
      os << "EuclideanDtwCost: " << weights.size() << " weights for dimension " << reference.rows();
      throw std::invalid_argument(os.str());
    }
    dim_ = reference.rows();
    n_ = reference.cols();
    m_ = query.cols();
    w_.resize(static_cast<std::size_t>(dim_));
    for (Eigen::Index d = 0; d < dim_; ++d) {
      const Scalar wd = weights.size() == 0 ? Scalar(1) : weights(d);
      if (!(wd >= Scalar(0)) || !detail::is_finite_value(wd)) {
        std::ostringstream os;
        os << "EuclideanDtwCost: weight " << d << " is " << wd << " (must be finite and >= 0)";
        throw std::invalid_argument(os.str());
      }
      w_[static_cast<std::size_t>(d)] = wd;
    }
    a_.resize(static_cast<std::size_t>(dim_ * n_));
    b_.resize(static_cast<std::size_t>(dim_ * m_));
    for (Eigen::Index d = 0; d < dim_; ++d) {
      for (Eigen::Index s = 0; s < n_; ++s) a_[static_cast<std::size_t>(d * n_ + s)] = reference(d, s);
      for (Eigen::Index s = 0; s < m_; ++s) b_[static_cast<std::size_t>(d * m_ + (m_ - 1 - s))] = query(d, s);
    }
  }

  Eigen::Index rows() const noexcept { return n_; }  ///< N, reference length
  Eigen::Index cols() const noexcept { return m_; }  ///< M, query length
  Eigen::Index dim() const noexcept { return dim_; }

  /// Local cost of reference sample i and query sample j.
  Scalar operator()(Eigen::Index i, Eigen::Index j) const noexcept {
    Scalar out;
    fill_antidiagonal(i, i + j, 1, &out);
    return out;
  }

  /// out[t] = c(i_begin + t, k - i_begin - t), t < count (an anti-diagonal strip).
  void fill_antidiagonal(Eigen::Index i_begin, Eigen::Index k, Eigen::Index count, Scalar* out) const noexcept {
    const Eigen::Index r0 = m_ - 1 - (k - i_begin);
    detail::dtw_fill_zero(out, count);
    for (Eigen::Index d = 0; d < dim_; ++d) {
      const Scalar wd = w_[static_cast<std::size_t>(d)];
      if (wd == Scalar(0)) continue;
      detail::dtw_add_weighted_square(a_.data() + d * n_ + i_begin, b_.data() + d * m_ + r0, wd, out, count);
    }
    detail::dtw_sqrt_in_place(out, count);
  }

 private:
  Eigen::Index dim_ = 0;
  Eigen::Index n_ = 0;
  Eigen::Index m_ = 0;
  std::vector<Scalar> w_;
  std::vector<Scalar> a_;  // dim_ × n_, row-major (one contiguous array per dimension)
  std::vector<Scalar> b_;  // dim_ × m_, each row reversed in time
};

/// Row layout of the paper's pose samples: [t, x, y, z, qw, qx, qy, qz].
constexpr int kPoseRows = 8;
constexpr int kPoseTimeRow = 0;
constexpr int kPosePositionRow = 1;
constexpr int kPoseQuaternionRow = 4;

/// The paper's local cost for pose samples, Eq. (1): c(i,j) = alpha_i ‖p_i − p_j‖ + beta_i θ(q_i, q_j),
/// θ the sign-invariant rotation angle in [0, π]; alpha_i, beta_i are the weights at reference time i
/// (Eq. 2). The time row is not part of the cost.
/// θ is computed as 4·asin(‖q_i − s q_j‖ / 2), s = sign(q_i·q_j), on unit quaternions: exact (no acos
/// near 1, no cancellation at small angles) and branch-free (detail::dtw_pose_strip: a vectorised
/// two-pass kernel over structure-of-arrays strips for float and double).
/// Quaternions are normalised when assigned (a zero or non-finite quaternion throws).
template <typename Scalar>
class PoseDtwCost {
 public:
  using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

  PoseDtwCost() = default;
  /// See assign().
  PoseDtwCost(const Eigen::Ref<const MatrixX>& reference, const Eigen::Ref<const MatrixX>& query,
              const Eigen::Ref<const VectorX>& alpha, const Eigen::Ref<const VectorX>& beta) {
    assign(reference, query, alpha, beta);
  }

  /// Sets 8×N reference and 8×M query pose sequences and the per-reference-time weights alpha, beta
  /// (size N each, finite, >= 0). Throws std::invalid_argument naming the input and the problem.
  void assign(const Eigen::Ref<const MatrixX>& reference, const Eigen::Ref<const MatrixX>& query,
              const Eigen::Ref<const VectorX>& alpha, const Eigen::Ref<const VectorX>& beta) {
    check_pose(reference, "the reference");
    check_pose(query, "the query");
    n_ = reference.cols();
    m_ = query.cols();
    if (alpha.size() != n_ || beta.size() != n_) {
      std::ostringstream os;
      os << "PoseDtwCost: alpha has " << alpha.size() << " and beta " << beta.size()
         << " entries; both need one per reference sample (" << n_ << ")";
      throw std::invalid_argument(os.str());
    }
    for (Eigen::Index s = 0; s < n_; ++s) {
      if (!(alpha(s) >= Scalar(0)) || !detail::is_finite_value(alpha(s)) || !(beta(s) >= Scalar(0)) ||
          !detail::is_finite_value(beta(s))) {
        std::ostringstream os;
        os << "PoseDtwCost: weights at reference sample " << s << " are alpha = " << alpha(s) << ", beta = " << beta(s)
           << " (must be finite and >= 0)";
        throw std::invalid_argument(os.str());
      }
    }
    a_.resize(static_cast<std::size_t>(10 * n_));
    b_.resize(static_cast<std::size_t>(7 * m_));
    store(reference, a_.data(), n_, false);
    store(query, b_.data(), m_, true);
    for (Eigen::Index s = 0; s < n_; ++s) {
      a_[static_cast<std::size_t>(7 * n_ + s)] = alpha(s);
      a_[static_cast<std::size_t>(8 * n_ + s)] = beta(s);
      // 2·beta for the fast kernel: the factor 2 is exact in binary floating point (see dtw_pose_strip).
      a_[static_cast<std::size_t>(9 * n_ + s)] = Scalar(2) * beta(s);
    }
  }

  /// assign() with the same alpha and beta at every reference time.
  void assign(const Eigen::Ref<const MatrixX>& reference, const Eigen::Ref<const MatrixX>& query, Scalar alpha,
              Scalar beta) {
    const VectorX a = VectorX::Constant(reference.cols(), alpha);
    const VectorX b = VectorX::Constant(reference.cols(), beta);
    assign(reference, query, a, b);
  }

  Eigen::Index rows() const noexcept { return n_; }  ///< N, reference length
  Eigen::Index cols() const noexcept { return m_; }  ///< M, query length

  /// Local cost of reference sample i and query sample j, Eq. (1).
  Scalar operator()(Eigen::Index i, Eigen::Index j) const noexcept {
    Scalar out;
    fill_antidiagonal(i, i + j, 1, &out);
    return out;
  }

  /// out[t] = c(i_begin + t, k - i_begin - t), t < count (an anti-diagonal strip), Eq. (1).
  void fill_antidiagonal(Eigen::Index i_begin, Eigen::Index k, Eigen::Index count, Scalar* out) const noexcept {
    const Eigen::Index r0 = m_ - 1 - (k - i_begin);
    detail::dtw_pose_strip(a_.data() + i_begin, n_, b_.data() + r0, m_, out, count);
  }

 private:
  static void check_pose(const Eigen::Ref<const MatrixX>& x, const char* name) {
    if (x.rows() != kPoseRows) {
      std::ostringstream os;
      os << "PoseDtwCost: " << name << " has " << x.rows()
         << " rows; pose samples have 8: [t, x, y, z, qw, qx, qy, qz]";
      throw std::invalid_argument(os.str());
    }
    detail::check_finite_sequence<Scalar>(x, "PoseDtwCost", name);
    for (Eigen::Index s = 0; s < x.cols(); ++s) {
      if (!(x.col(s).template segment<4>(kPoseQuaternionRow).squaredNorm() > std::numeric_limits<Scalar>::min())) {
        std::ostringstream os;
        os << "PoseDtwCost: " << name << ", sample " << s << ": the quaternion is zero";
        throw std::invalid_argument(os.str());
      }
    }
  }

  // SoA rows: x, y, z, qw, qx, qy, qz (unit) [, alpha, beta for the reference]; the query reversed in time.
  static void store(const Eigen::Ref<const MatrixX>& x, Scalar* dst, Eigen::Index len, bool reversed) {
    using std::sqrt;
    for (Eigen::Index s = 0; s < len; ++s) {
      const Eigen::Index c = reversed ? len - 1 - s : s;
      const Scalar inv = Scalar(1) / sqrt(x.col(s).template segment<4>(kPoseQuaternionRow).squaredNorm());
      for (int r = 0; r < 3; ++r) dst[r * len + c] = x(kPosePositionRow + r, s);
      for (int r = 0; r < 4; ++r) dst[(3 + r) * len + c] = x(kPoseQuaternionRow + r, s) * inv;
    }
  }

  Eigen::Index n_ = 0;
  Eigen::Index m_ = 0;
  std::vector<Scalar> a_;  // 10 × n_: x, y, z, qw, qx, qy, qz, alpha, beta, 2·beta
  std::vector<Scalar> b_;  // 7 × m_, reversed
};

/// DTW of two sequences with the weighted Euclidean cost (weights per dimension, empty = 1): cost and path.
template <typename Scalar>
DtwResult<Scalar> dtw_euclidean(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& reference,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& query, const DtwOptions& options = {},
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& weights = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>()) {
  const EuclideanDtwCost<Scalar> cost(reference, query, weights);
  DtwWorkspace<Scalar> ws;
  DtwResult<Scalar> result;
  result.cost = dtw_path<Scalar>(cost, options, ws, result.path);
  return result;
}

/// DTW of two pose sequences (8×N, 8×M) with the cost of Eq. (1) and weights alpha, beta per
/// reference sample: cost and path.
template <typename Scalar>
DtwResult<Scalar> dtw_pose(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& reference,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& query,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& alpha,
                           const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& beta, const DtwOptions& options = {}) {
  const PoseDtwCost<Scalar> cost(reference, query, alpha, beta);
  DtwWorkspace<Scalar> ws;
  DtwResult<Scalar> result;
  result.cost = dtw_path<Scalar>(cost, options, ws, result.path);
  return result;
}

// ------------------------------------------------------------------------------------------------
// Reference selection (Eq. 3) and alignment

/// Options for DTW over a set of demonstrations.
struct DtwBatchOptions {
  DtwOptions dtw;
  /// Worker threads for the independent pairwise DTWs: 0 = one per hardware core, 1 = serial.
  int num_threads = 0;
  /// Compute DTW(i, j) and DTW(j, i) once when the cost is symmetric (constant weights). With
  /// per-reference-time weights the cost is not symmetric and both are always computed.
  bool exploit_symmetry = true;
};

/// Result of the reference choice, Eq. (3).
template <typename Scalar>
struct DtwReferenceChoice {
  Eigen::Index reference = 0;                                      ///< argmin of similarity (lowest index on ties)
  Eigen::Matrix<Scalar, Eigen::Dynamic, 1> similarity;             ///< similarity(i) = sum_j DTW(i, j)
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> pairwise;  ///< DTW(i as reference, j)
  bool used_symmetry = false;                                      ///< true when each unordered pair was computed once
};

/// Alignment of every demonstration onto the reference's time base.
template <typename Scalar>
struct DtwAlignment {
  Eigen::Index reference = 0;
  std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>> aligned;  ///< each D × N_ref
  std::vector<std::vector<DtwPair>> paths;  ///< path (i_ref, j_demo) per demonstration
  std::vector<Scalar> costs;                ///< DTW(reference, demo) per demonstration
};

/// Which rows of a sample are time and which are a (w, x, y, z) quaternion (-1: none).
struct DtwSampleLayout {
  int time_row = -1;
  int quaternion_row = -1;
};

/// The paper's pose layout [t, x, y, z, qw, qx, qy, qz].
inline DtwSampleLayout pose_sample_layout() noexcept { return DtwSampleLayout{kPoseTimeRow, kPoseQuaternionRow}; }

namespace detail {

template <typename Scalar>
using DtwMatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
template <typename Scalar>
using DtwVectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

template <typename Scalar>
void check_demo_set(const std::vector<DtwMatrixX<Scalar>>& demos, const char* who, Eigen::Index rows_required) {
  if (demos.empty()) throw std::invalid_argument(std::string(who) + ": no demonstrations");
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const std::string name = "demonstration " + std::to_string(d);
    check_finite_sequence<Scalar>(demos[d], who, name);
    const Eigen::Index want = rows_required > 0 ? rows_required : demos[0].rows();
    if (demos[d].rows() != want) {
      std::ostringstream os;
      os << who << ": " << name << " has " << demos[d].rows() << " rows, expected " << want
         << (rows_required > 0 ? " ([t, x, y, z, qw, qx, qy, qz])" : " (as demonstration 0)");
      throw std::invalid_argument(os.str());
    }
    if (rows_required == kPoseRows) {
      for (Eigen::Index s = 0; s < demos[d].cols(); ++s) {
        if (!(demos[d].col(s).template segment<4>(kPoseQuaternionRow).squaredNorm() >
              std::numeric_limits<Scalar>::min())) {
          std::ostringstream os;
          os << who << ": " << name << ", sample " << s << ": the quaternion is zero";
          throw std::invalid_argument(os.str());
        }
      }
    }
  }
}

/// Pairwise DTW costs with one cost object and workspace per worker. `make_cost(cost, i, j)` assigns
/// demos i (reference) and j into `cost`.
template <typename Scalar, typename CostObject, typename Assign>
DtwReferenceChoice<Scalar> choose_reference_impl(std::size_t count, bool symmetric, const DtwBatchOptions& options,
                                                 Assign&& assign_pair) {
  DtwReferenceChoice<Scalar> out;
  const auto n = static_cast<Eigen::Index>(count);
  out.pairwise = DtwMatrixX<Scalar>::Zero(n, n);
  out.used_symmetry = symmetric && options.exploit_symmetry;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> tasks;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;  // DTW(i, i) = 0: the diagonal path has zero local cost
      if (out.used_symmetry && j < i) continue;
      tasks.emplace_back(i, j);
    }
  }
  const int workers = dtw_thread_count(options.num_threads, tasks.size());
  std::vector<CostObject> costs(static_cast<std::size_t>(workers));
  std::vector<DtwWorkspace<Scalar>> spaces(static_cast<std::size_t>(workers));
  std::vector<Scalar> results(tasks.size());
  dtw_parallel_for(tasks.size(), workers, [&](std::size_t t, int worker) {
    CostObject& c = costs[static_cast<std::size_t>(worker)];
    assign_pair(c, tasks[t].first, tasks[t].second);
    results[t] = dtw_cost<Scalar>(c, options.dtw, spaces[static_cast<std::size_t>(worker)]);
  });
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    out.pairwise(tasks[t].first, tasks[t].second) = results[t];
    if (out.used_symmetry) out.pairwise(tasks[t].second, tasks[t].first) = results[t];
  }
  out.similarity = out.pairwise.rowwise().sum();
  Eigen::Index best = 0;
  for (Eigen::Index i = 1; i < n; ++i) {
    if (out.similarity(i) < out.similarity(best)) best = i;
  }
  out.reference = best;
  return out;
}

}  // namespace detail

/// Reference choice, Eq. (3), with the weighted Euclidean cost: all pairwise DTW costs,
/// similarity(i) = sum_j DTW(i, j), reference = argmin. The cost is symmetric (constant weights), so
/// each unordered pair is computed once unless options.exploit_symmetry is false. Pairs run in parallel.
template <typename Scalar>
DtwReferenceChoice<Scalar> select_reference_euclidean(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& demos,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& weights = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>(),
    const DtwBatchOptions& options = {}) {
  detail::check_demo_set<Scalar>(demos, "select_reference_euclidean", 0);
  // Validate the weights once here so worker threads only see good input.
  { const EuclideanDtwCost<Scalar> probe(demos[0].leftCols(1), demos[0].leftCols(1), weights); }
  return detail::choose_reference_impl<Scalar, EuclideanDtwCost<Scalar>>(
      demos.size(), true, options, [&](EuclideanDtwCost<Scalar>& c, Eigen::Index i, Eigen::Index j) {
        c.assign(demos[static_cast<std::size_t>(i)], demos[static_cast<std::size_t>(j)], weights);
      });
}

/// Reference choice, Eq. (3), with the pose cost of Eq. (1). alpha[d], beta[d] are the weights on
/// demonstration d's own samples, used when d is the reference of a pair (DTW(d, j)). The cost is
/// symmetric only when every weight is the same constant; symmetry is exploited only then.
template <typename Scalar>
DtwReferenceChoice<Scalar> select_reference_pose(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& demos,
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>& alpha,
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, 1>>& beta, const DtwBatchOptions& options = {}) {
  detail::check_demo_set<Scalar>(demos, "select_reference_pose", kPoseRows);
  if (alpha.size() != demos.size() || beta.size() != demos.size()) {
    throw std::invalid_argument("select_reference_pose: alpha and beta need one weight vector per demonstration");
  }
  bool symmetric = true;
  for (std::size_t d = 0; d < demos.size(); ++d) {
    if (alpha[d].size() != demos[d].cols() || beta[d].size() != demos[d].cols()) {
      std::ostringstream os;
      os << "select_reference_pose: demonstration " << d << " has " << demos[d].cols() << " samples but "
         << alpha[d].size() << " alpha and " << beta[d].size() << " beta weights";
      throw std::invalid_argument(os.str());
    }
    symmetric = symmetric && (alpha[d].array() == alpha[0](0)).all() && (beta[d].array() == beta[0](0)).all();
  }
  for (std::size_t d = 0; d < demos.size(); ++d) {
    // Validate every weight here so worker threads only see good input.
    const PoseDtwCost<Scalar> probe(demos[d], demos[d].leftCols(1), alpha[d], beta[d]);
  }
  return detail::choose_reference_impl<Scalar, PoseDtwCost<Scalar>>(
      demos.size(), symmetric, options, [&](PoseDtwCost<Scalar>& c, Eigen::Index i, Eigen::Index j) {
        const auto si = static_cast<std::size_t>(i);
        c.assign(demos[si], demos[static_cast<std::size_t>(j)], alpha[si], beta[si]);
      });
}

/// Warps `demo` onto the reference's time base along `path` (pairs (i_ref, j_demo)): column i of the
/// result is the mean of the demo samples matched with reference sample i. A quaternion block
/// (layout.quaternion_row) is averaged after sign alignment with the first matched sample, re-normalised,
/// and given the sign closest to the reference's quaternion at i; the time row takes the reference's time.
template <typename Scalar>
Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> warp_to_reference(
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& reference,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& demo, const std::vector<DtwPair>& path,
    const DtwSampleLayout& layout = {}) {
  using Index = Eigen::Index;
  using std::sqrt;
  const Index n = reference.cols();
  const Index dim = demo.rows();
  if (reference.rows() != dim) {
    std::ostringstream os;
    os << "warp_to_reference: the reference has " << reference.rows() << " rows, the demonstration " << dim;
    throw std::invalid_argument(os.str());
  }
  if (layout.time_row >= dim || (layout.quaternion_row >= 0 && layout.quaternion_row + 4 > dim)) {
    throw std::invalid_argument("warp_to_reference: the sample layout does not fit the " + std::to_string(dim) +
                                "-row samples");
  }
  if (path.empty() || path.front() != DtwPair{0, 0} || path.back() != DtwPair{n - 1, demo.cols() - 1}) {
    throw std::invalid_argument("warp_to_reference: the path must run from (0, 0) to (N-1, M-1) of these sequences");
  }
  Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> out =
      Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>::Zero(dim, n);
  std::vector<Index> counts(static_cast<std::size_t>(n), 0);
  const int qr = layout.quaternion_row;
  Eigen::Matrix<Scalar, 4, 1> anchor = Eigen::Matrix<Scalar, 4, 1>::Zero();
  Index previous_i = -1;
  for (std::size_t p = 0; p < path.size(); ++p) {
    const DtwPair& pr = path[p];
    if (pr.i < 0 || pr.i >= n || pr.j < 0 || pr.j >= demo.cols() ||
        (p > 0 && (pr.i < path[p - 1].i || pr.j < path[p - 1].j || pr.i > path[p - 1].i + 1 ||
                   pr.j > path[p - 1].j + 1 || pr == path[p - 1]))) {
      std::ostringstream os;
      os << "warp_to_reference: path pair " << p << " (" << pr.i << ", " << pr.j
         << ") is not a monotone unit step inside the sequences";
      throw std::invalid_argument(os.str());
    }
    auto col = out.col(pr.i);
    col += demo.col(pr.j);
    if (qr >= 0) {
      const Eigen::Matrix<Scalar, 4, 1> q = demo.col(pr.j).template segment<4>(qr);
      if (pr.i != previous_i) anchor = q;
      if (anchor.dot(q) < Scalar(0)) col.template segment<4>(qr) -= Scalar(2) * q;  // use −q instead of q
    }
    previous_i = pr.i;
    ++counts[static_cast<std::size_t>(pr.i)];
  }
  for (Index i = 0; i < n; ++i) {
    auto col = out.col(i);
    col /= static_cast<Scalar>(counts[static_cast<std::size_t>(i)]);
    if (qr >= 0) {
      auto q = col.template segment<4>(qr);
      const Scalar norm = sqrt(q.squaredNorm());
      if (norm > Scalar(0)) q /= norm;
      if (q.dot(reference.col(i).template segment<4>(qr)) < Scalar(0)) q = -q;
    }
    if (layout.time_row >= 0) out(layout.time_row, i) = reference(layout.time_row, i);
  }
  return out;
}

namespace detail {
template <typename Scalar, typename CostObject, typename Assign>
DtwAlignment<Scalar> align_impl(const std::vector<DtwMatrixX<Scalar>>& demos, Eigen::Index reference,
                                const DtwBatchOptions& options, const DtwSampleLayout& layout, Assign&& assign_pair) {
  const std::size_t count = demos.size();
  if (reference < 0 || static_cast<std::size_t>(reference) >= count) {
    throw std::invalid_argument("align: reference index " + std::to_string(reference) + " is not one of the " +
                                std::to_string(count) + " demonstrations");
  }
  DtwAlignment<Scalar> out;
  out.reference = reference;
  out.aligned.resize(count);
  out.paths.resize(count);
  out.costs.assign(count, Scalar(0));
  const int workers = dtw_thread_count(options.num_threads, count);
  std::vector<CostObject> costs(static_cast<std::size_t>(workers));
  std::vector<DtwWorkspace<Scalar>> spaces(static_cast<std::size_t>(workers));
  const auto& ref = demos[static_cast<std::size_t>(reference)];
  dtw_parallel_for(count, workers, [&](std::size_t d, int worker) {
    CostObject& c = costs[static_cast<std::size_t>(worker)];
    assign_pair(c, d);
    out.costs[d] = dtw_path<Scalar>(c, options.dtw, spaces[static_cast<std::size_t>(worker)], out.paths[d]);
    out.aligned[d] = warp_to_reference<Scalar>(ref, demos[d], out.paths[d], layout);
  });
  return out;
}
}  // namespace detail

/// Aligns every demonstration onto demonstration `reference` with the weighted Euclidean cost:
/// DTW path per demonstration, then warp_to_reference (layout: which rows are time / a quaternion).
template <typename Scalar>
DtwAlignment<Scalar> align_euclidean(
    const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& demos, Eigen::Index reference,
    const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& weights = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>(),
    const DtwBatchOptions& options = {}, const DtwSampleLayout& layout = {}) {
  detail::check_demo_set<Scalar>(demos, "align_euclidean", 0);
  { const EuclideanDtwCost<Scalar> probe(demos[0].leftCols(1), demos[0].leftCols(1), weights); }
  return detail::align_impl<Scalar, EuclideanDtwCost<Scalar>>(
      demos, reference, options, layout, [&](EuclideanDtwCost<Scalar>& c, std::size_t d) {
        c.assign(demos[static_cast<std::size_t>(reference)], demos[d], weights);
      });
}

/// Aligns every pose demonstration (8 rows) onto demonstration `reference` with the cost of Eq. (1)
/// and the reference's weights alpha, beta (one per reference sample).
template <typename Scalar>
DtwAlignment<Scalar> align_pose(const std::vector<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>>& demos,
                                Eigen::Index reference, const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& alpha,
                                const Eigen::Matrix<Scalar, Eigen::Dynamic, 1>& beta,
                                const DtwBatchOptions& options = {}) {
  detail::check_demo_set<Scalar>(demos, "align_pose", kPoseRows);
  if (reference < 0 || static_cast<std::size_t>(reference) >= demos.size()) {
    throw std::invalid_argument("align_pose: reference index " + std::to_string(reference) + " is not one of the " +
                                std::to_string(demos.size()) + " demonstrations");
  }
  const auto& ref = demos[static_cast<std::size_t>(reference)];
  { const PoseDtwCost<Scalar> probe(ref, ref.leftCols(1), alpha, beta); }
  return detail::align_impl<Scalar, PoseDtwCost<Scalar>>(
      demos, reference, options, pose_sample_layout(),
      [&](PoseDtwCost<Scalar>& c, std::size_t d) { c.assign(ref, demos[d], alpha, beta); });
}

}  // namespace rlfd
