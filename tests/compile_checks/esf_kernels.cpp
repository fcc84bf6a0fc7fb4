// Compile-only check of safety/detail/esf_kernels.hpp (the exact minimum of the ESF along a link axis)
// and of the scalar link ESF built on it (safety/esf.hpp, Eqs. (8)–(11)), for float and double.
#include "rlfd/safety/detail/esf_kernels.hpp"
#include "rlfd/safety/esf.hpp"

namespace rlfd_compile_check {

template <typename Scalar>
Scalar axis_minimum(Scalar ta, Scalar tb, Scalar h2, Scalar m0, Scalar n1, Scalar alpha, Scalar radii,
                    Scalar& inv_rho) noexcept {
  Scalar f_best;
  const Scalar t = rlfd::detail::esf_axis_minimum(ta, tb, h2, m0, n1, alpha, radii, f_best, inv_rho);
  const Scalar root = rlfd::detail::esf_convex_cubic_root(h2, m0, ta, tb);
  return t + f_best + root;
}

template <typename Scalar>
void link_field(const rlfd::MovingCapsule<Scalar>& link, const rlfd::Obstacle<Scalar>& obstacle, Scalar alpha,
                rlfd::LinkEsf<Scalar>& out) noexcept {
  out = rlfd::link_esf(link, obstacle, alpha);
}

template float axis_minimum<float>(float, float, float, float, float, float, float, float&) noexcept;
template double axis_minimum<double>(double, double, double, double, double, double, double, double&) noexcept;
template void link_field<float>(const rlfd::MovingCapsule<float>&, const rlfd::Obstacle<float>&, float,
                                rlfd::LinkEsf<float>&) noexcept;
template void link_field<double>(const rlfd::MovingCapsule<double>&, const rlfd::Obstacle<double>&, double,
                                 rlfd::LinkEsf<double>&) noexcept;

}  // namespace rlfd_compile_check
