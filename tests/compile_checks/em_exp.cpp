// Compile-only check of learn/detail/em_exp.hpp (the E-step exponential; double only, as the kernel).
#include "rlfd/learn/detail/em_exp.hpp"

namespace rlfd_compile_check {

double em_exp_scalar(double x) noexcept { return rlfd::detail::em_exp_nonpositive(x); }

void em_exp_rows(double* l, Eigen::Index k, Eigen::Index c, const double* mx, double* sum) noexcept {
  rlfd::detail::em_exp_rows(l, k, c, mx, sum);
}

}  // namespace rlfd_compile_check
