// Compile-only check of learn/gmm.hpp: EM fits of a Gaussian mixture on dynamic-size Eigen data (k-means++
// initialisation, the fused E/M pass, Eigen's dynamic-size reductions), for float and double.
#include "rlfd/learn/gmm.hpp"

namespace rlfd_compile_check {

template <typename Scalar>
Scalar fit(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& data, int components,
           const rlfd::EmOptions<Scalar>& options) {
  const rlfd::GmmFit<Scalar> result = rlfd::fit_gmm<Scalar>(data, components, options);
  return rlfd::log_likelihood<Scalar>(result.model, data);
}

template float fit<float>(const Eigen::MatrixXf&, int, const rlfd::EmOptions<float>&);
template double fit<double>(const Eigen::MatrixXd&, int, const rlfd::EmOptions<double>&);

}  // namespace rlfd_compile_check
