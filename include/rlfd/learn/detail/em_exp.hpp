#pragma once
/// \file
/// A vectorised, division-free e^x for the log-sum-exp of the EM E-step, where every argument is
/// x = L − max ≤ 0. Range reduction x = n·ln 2 + r (|r| ≤ ln 2 / 2, Cody–Waite split of ln 2), a
/// degree-13 Taylor polynomial in r by Horner (truncation < 5e-18 relative), and 2^n built in the
/// exponent bits. Accurate to a few ulp over [−708, 0] (tests/learn/em_kernels.test.cpp samples it
/// densely against std::exp). One implementation on the lanes of core/detail/simd.hpp: the native
/// vector for em_exp_rows, one lane for the scalar em_exp_nonpositive (and everything with
/// RLFD_DISABLE_SIMD); the products and sums are fused where the target has FMA.
// Deviation: results below 2^−1022 (x < −708) are flushed to zero instead of going subnormal, and
// em_exp_rows writes 0 for a whole packet whose arguments are all below −73.5 (e^x < 2^−106): in the
// E-step these responsibilities are added to a sum ≥ 1 (the column maximum contributes e^0), where
// they vanish below the rounding of the sum, and to the component's moments, where they are below
// 2^−106 per sample — far below double rounding for any component above the collapse floor
// (10·ε·N). NaN propagates (a NaN lane never takes the shortcut); −∞ gives 0.

#include "rlfd/core/detail/simd.hpp"

#include <Eigen/Core>

namespace rlfd {
namespace detail {

struct EmExpConstants {
  static constexpr double kLog2e = 1.4426950408889634074;
  static constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3FE62E42FEE00000: n·kLn2Hi exact for |n| < 2^21
  static constexpr double kLn2Lo = 1.90821492927058770002e-10;  // ln 2 − kLn2Hi
  static constexpr double kShifter = 6755399441055744.0;        // 1.5·2^52: x + kShifter rounds x to an integer
  static constexpr double kUnderflow = -708.0;                  // below: flushed to zero
  static constexpr double kNegligible = -73.5;                  // e^x < 2^-106 here: em_exp_rows writes 0
  static constexpr double kC[14] = {1.0,
                                    1.0,
                                    1.0 / 2.0,
                                    1.0 / 6.0,
                                    1.0 / 24.0,
                                    1.0 / 120.0,
                                    1.0 / 720.0,
                                    1.0 / 5040.0,
                                    1.0 / 40320.0,
                                    1.0 / 362880.0,
                                    1.0 / 3628800.0,
                                    1.0 / 39916800.0,
                                    1.0 / 479001600.0,
                                    1.0 / 6227020800.0};
};

inline namespace RLFD_SIMD_ISA {

/// e^x for the lanes x ≤ 0 of L (simd::Lanes<double, N>).
template <typename L>
RLFD_SIMD_INLINE typename L::V em_exp_lanes(typename L::V x) noexcept {
  using C = EmExpConstants;
  using V = typename L::V;
  // (t hidden from the compiler: under -ffast-math it could fold (y + kShifter) − kShifter to y)
  const V t = L::opaque(L::fma(x, L::splat(C::kLog2e), L::splat(C::kShifter)));
  const V n = t - L::splat(C::kShifter);
  V r = L::fma(-n, L::splat(C::kLn2Hi), x);
  r = L::fma(-n, L::splat(C::kLn2Lo), r);
  V p = L::splat(C::kC[13]);
  for (int k = 12; k >= 0; --k) p = L::fma(p, r, L::splat(C::kC[k]));
  const V v = p * L::pow2_of_shifted(t);
  return L::sel(L::lt(x, L::splat(C::kUnderflow)), L::splat(0.0), v);
}

/// e^x for x ≤ 0 (one lane of em_exp_lanes).
inline double em_exp_nonpositive(double x) noexcept { return em_exp_lanes<simd::Lanes<double, 1>>(x); }

/// For every row i of the k × c row-major block `l` (row stride c): l_i ← e^(l_i − mx), and
/// sum = Σ_i l_i (overwritten). Requires every l − mx ≤ 0 (mx the column maximum) or NaN; c must be a
/// multiple of 4.
inline void em_exp_rows(double* l, Eigen::Index k, Eigen::Index c, const double* mx, double* sum) noexcept {
  using L = simd::Lanes<double>;
  using V = L::V;
  const V zero = L::splat(0.0), negligible = L::splat(EmExpConstants::kNegligible);
  for (Eigen::Index j = 0; j < c; j += L::kN) {
    const V m = L::load(mx + j);
    V s = zero;
    for (Eigen::Index i = 0; i < k; ++i) {
      double* p = l + i * c + j;
      const V x = L::load(p) - m;
      // a packet far below the column maximum is zero (< 2^-106 relative to the max): skip the exp
      // (a NaN lane is never below it)
      if (!L::any(~L::lt(x, negligible))) {
        L::store(p, zero);
        continue;
      }
      const V v = em_exp_lanes<L>(x);
      L::store(p, v);
      s = s + v;
    }
    L::store(sum + j, s);
  }
}

}  // namespace RLFD_SIMD_ISA
}  // namespace detail
}  // namespace rlfd
