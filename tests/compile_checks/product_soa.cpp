// Compile-only check of learn/detail/product_soa.hpp: the structure-of-arrays product of frames (Eq. 4)
// for the 8-D rigid layout, setup and compute, for float and double.
#include "rlfd/learn/detail/product_soa.hpp"

#include <vector>

namespace rlfd_compile_check {

template <typename Scalar>
bool product(rlfd::detail::RigidProductSoa<Scalar>& soa, const std::vector<Eigen::Matrix<Scalar, 8, 8>>& lambda,
             const std::vector<Eigen::Matrix<Scalar, 8, 1>>& eta, int components, int frames,
             const Eigen::Matrix<Scalar, 8, 8>* bt, const Eigen::Matrix<Scalar, 8, 1>* c,
             Eigen::Matrix<Scalar, 8, 1>* means, Eigen::Matrix<Scalar, 8, 8>* covs, std::vector<bool>& valid) {
  soa.setup(lambda, eta, components, frames);
  return soa.compute(bt, c, means, covs, valid);
}

#define RLFD_CHECK_PRODUCT(Scalar)                                                                      \
  template bool product<Scalar>(rlfd::detail::RigidProductSoa<Scalar>&,                                 \
                                const std::vector<Eigen::Matrix<Scalar, 8, 8>>&,                        \
                                const std::vector<Eigen::Matrix<Scalar, 8, 1>>&, int, int,              \
                                const Eigen::Matrix<Scalar, 8, 8>*, const Eigen::Matrix<Scalar, 8, 1>*, \
                                Eigen::Matrix<Scalar, 8, 1>*, Eigen::Matrix<Scalar, 8, 8>*, std::vector<bool>&);
RLFD_CHECK_PRODUCT(float)
RLFD_CHECK_PRODUCT(double)

}  // namespace rlfd_compile_check
