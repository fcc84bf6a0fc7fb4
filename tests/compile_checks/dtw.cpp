// Compile-only check of learn/dtw.hpp: DTW with the Euclidean and the pose cost (Eq. 1), the reference
// choice (Eq. 3) and the alignment, for float and double (the learned-weights loop adds EM and GMR, which
// gmm.cpp covers).
#include "rlfd/learn/dtw.hpp"

#include <vector>

namespace rlfd_compile_check {

template <typename Scalar>
using MatrixX = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
template <typename Scalar>
using VectorX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;

template <typename Scalar>
Scalar pairwise(const MatrixX<Scalar>& a, const MatrixX<Scalar>& b, const VectorX<Scalar>& alpha,
                const VectorX<Scalar>& beta, const rlfd::DtwOptions& options) {
  return rlfd::dtw_euclidean<Scalar>(a, b, options).cost + rlfd::dtw_pose<Scalar>(a, b, alpha, beta, options).cost;
}

template <typename Scalar>
Eigen::Index batch(const std::vector<MatrixX<Scalar>>& demos, const std::vector<VectorX<Scalar>>& alpha,
                   const std::vector<VectorX<Scalar>>& beta) {
  const auto euclidean = rlfd::select_reference_euclidean<Scalar>(demos);
  const auto pose = rlfd::select_reference_pose<Scalar>(demos, alpha, beta);
  const auto aligned = rlfd::align_pose<Scalar>(demos, pose.reference, alpha[0], beta[0]);
  return euclidean.reference + pose.reference + static_cast<Eigen::Index>(aligned.paths.size());
}

template float pairwise<float>(const MatrixX<float>&, const MatrixX<float>&, const VectorX<float>&,
                               const VectorX<float>&, const rlfd::DtwOptions&);
template double pairwise<double>(const MatrixX<double>&, const MatrixX<double>&, const VectorX<double>&,
                                 const VectorX<double>&, const rlfd::DtwOptions&);
template Eigen::Index batch<float>(const std::vector<MatrixX<float>>&, const std::vector<VectorX<float>>&,
                                   const std::vector<VectorX<float>>&);
template Eigen::Index batch<double>(const std::vector<MatrixX<double>>&, const std::vector<VectorX<double>>&,
                                    const std::vector<VectorX<double>>&);

}  // namespace rlfd_compile_check
