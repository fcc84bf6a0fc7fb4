// Compile-only check of learn/detail/em_kernels.hpp: the E-step and M-step register blocks of every
// remainder and the packet reduction, for float and double (the engine that runs them: gmm.cpp).
#include "rlfd/learn/detail/em_kernels.hpp"

namespace rlfd_compile_check {

template <typename Scalar>
Scalar em_chunk(const Scalar* w, Eigen::Index k_count, Eigen::Index nf, const Scalar* feat, Scalar* logdens,
                const Scalar* r, const Eigen::Index* active, Eigen::Index n_active, Scalar* acc) noexcept {
  rlfd::detail::em_logdens_chunk<Scalar>(w, k_count, nf, feat, logdens);
  rlfd::detail::em_moments_chunk<Scalar>(feat, nf, r, active, n_active, k_count, acc);
  return rlfd::detail::em_reduce_packet<Scalar>(acc);
}

template float em_chunk<float>(const float*, Eigen::Index, Eigen::Index, const float*, float*, const float*,
                               const Eigen::Index*, Eigen::Index, float*) noexcept;
template double em_chunk<double>(const double*, Eigen::Index, Eigen::Index, const double*, double*, const double*,
                                 const Eigen::Index*, Eigen::Index, double*) noexcept;

}  // namespace rlfd_compile_check
