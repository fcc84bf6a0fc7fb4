// Compile-only check of learn/detail/dtw_math.hpp: the arcsine polynomials and the strip loops of the
// pose and Euclidean local costs, for float and double.
#include "rlfd/learn/detail/dtw_math.hpp"

namespace rlfd_compile_check {

template <typename Scalar>
Scalar arcsine(Scalar x) noexcept {
  return rlfd::detail::dtw_asin_small<Scalar>(x, x * x) + (rlfd::detail::is_finite_value(x) ? Scalar(1) : Scalar(0));
}

template <typename Scalar>
void pose_strip(const Scalar* a, Eigen::Index na, const Scalar* b, Eigen::Index nb, Scalar* out,
                Eigen::Index count) noexcept {
  rlfd::detail::dtw_pose_strip(a, na, b, nb, out, count);
}

template <typename Scalar>
void euclidean_strip(const Scalar* a, const Scalar* b, Scalar w, Scalar* out, Eigen::Index count) noexcept {
  rlfd::detail::dtw_fill_zero(out, count);
  rlfd::detail::dtw_add_weighted_square(a, b, w, out, count);
  rlfd::detail::dtw_sqrt_in_place(out, count);
}

template float arcsine<float>(float) noexcept;
template double arcsine<double>(double) noexcept;
template void pose_strip<float>(const float*, Eigen::Index, const float*, Eigen::Index, float*, Eigen::Index) noexcept;
template void pose_strip<double>(const double*, Eigen::Index, const double*, Eigen::Index, double*,
                                 Eigen::Index) noexcept;
template void euclidean_strip<float>(const float*, const float*, float, float*, Eigen::Index) noexcept;
template void euclidean_strip<double>(const double*, const double*, double, double*, Eigen::Index) noexcept;

}  // namespace rlfd_compile_check
