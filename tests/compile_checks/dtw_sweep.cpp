// Compile-only check of learn/detail/dtw_sweep.hpp: the anti-diagonal recursion with and without step bits,
// and the sweep over a cell-wise cost and over a strip cost, cost only and with the path, for float and double.
#include "rlfd/learn/detail/dtw_sweep.hpp"

#include <cstdint>
#include <vector>

namespace rlfd_compile_check {

struct SweepPair {
  Eigen::Index i;
  Eigen::Index j;
};

/// |a_i − b_j| over two scalar sequences, cell by cell.
template <typename Scalar>
struct CellCost {
  const Scalar* a;
  const Scalar* b;
  Scalar operator()(Eigen::Index i, Eigen::Index j) const noexcept {
    const Scalar d = a[i] - b[j];
    return d < Scalar(0) ? -d : d;
  }
};

/// The same cost with the strip form the sweep prefers.
template <typename Scalar>
struct StripCost : CellCost<Scalar> {
  void fill_antidiagonal(Eigen::Index i_begin, Eigen::Index k, Eigen::Index count, Scalar* out) const noexcept {
    for (Eigen::Index t = 0; t < count; ++t) out[t] = (*this)(i_begin + t, k - i_begin - t);
  }
};

template <typename Scalar>
bool recurse(const Scalar* diag, const Scalar* prev, const Scalar* local, Scalar* out, std::uint64_t* from_i,
             std::uint64_t* from_j, Eigen::Index count) noexcept {
  const bool plain = rlfd::detail::dtw_recurse(diag, prev, local, out, count);
  return rlfd::detail::dtw_recurse_with_step_bits(diag, prev, local, out, from_i, from_j, count) && plain;
}

template <typename Scalar>
Scalar sweep(const Scalar* a, Eigen::Index n, const Scalar* b, Eigen::Index m, Eigen::Index band,
             rlfd::detail::DtwBuffers<Scalar>& ws, std::vector<SweepPair>& path) {
  const CellCost<Scalar> cell{a, b};
  const StripCost<Scalar> strip{{a, b}};
  const Eigen::Index w = rlfd::detail::dtw_effective_band(n, m, band, true, "compile check");
  const Scalar c0 = rlfd::detail::dtw_sweep<false, Scalar>(cell, n, m, w, ws, &path, "compile check");
  const Scalar c1 = rlfd::detail::dtw_sweep<true, Scalar>(cell, n, m, w, ws, &path, "compile check");
  const Scalar c2 = rlfd::detail::dtw_sweep<false, Scalar>(strip, n, m, w, ws, &path, "compile check");
  const Scalar c3 = rlfd::detail::dtw_sweep<true, Scalar>(strip, n, m, w, ws, &path, "compile check");
  return c0 + c1 + c2 + c3;
}

template bool recurse<float>(const float*, const float*, const float*, float*, std::uint64_t*, std::uint64_t*,
                             Eigen::Index) noexcept;
template bool recurse<double>(const double*, const double*, const double*, double*, std::uint64_t*, std::uint64_t*,
                              Eigen::Index) noexcept;
template float sweep<float>(const float*, Eigen::Index, const float*, Eigen::Index, Eigen::Index,
                            rlfd::detail::DtwBuffers<float>&, std::vector<SweepPair>&);
template double sweep<double>(const double*, Eigen::Index, const double*, Eigen::Index, Eigen::Index,
                              rlfd::detail::DtwBuffers<double>&, std::vector<SweepPair>&);

}  // namespace rlfd_compile_check
