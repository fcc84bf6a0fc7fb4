#pragma once
/// \file
/// A vectorised, division-free e^x for the log-sum-exp of the EM E-step, where every argument is
/// x = L − max ≤ 0. Range reduction x = n·ln 2 + r (|r| ≤ ln 2 / 2, Cody–Waite split of ln 2), a
/// degree-13 Taylor polynomial in r by Horner (truncation < 5e-18 relative), and 2^n built in the
/// exponent bits. Accurate to a few ulp over [−708, 0] (tests/learn/em_kernels.test.cpp samples it
/// densely against std::exp). AVX2+FMA, SSE2 and scalar variants share the algorithm.
// Deviation: results below 2^−1022 (x < −708) are flushed to zero instead of going subnormal, and
// em_exp_rows writes 0 for a whole packet whose arguments are all below −73.5 (e^x < 2^−106): in the
// E-step these responsibilities are added to a sum ≥ 1 (the column maximum contributes e^0), where
// they vanish below the rounding of the sum, and to the component's moments, where they are below
// 2^−106 per sample — far below double rounding for any component above the collapse floor
// (10·ε·N). NaN propagates (a NaN lane never takes the shortcut); −∞ gives 0.

#include <Eigen/Core>

#include <cstdint>
#include <cstring>

#if defined(__SSE2__) || defined(__AVX2__)
#include <immintrin.h>
#endif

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

/// e^x for x ≤ 0 (scalar variant of the vector kernels below).
inline double em_exp_nonpositive(double x) noexcept {
  using C = EmExpConstants;
  if (x < C::kUnderflow) return 0.0;
  const double t = x * C::kLog2e + C::kShifter;
  const double n = t - C::kShifter;
  double r = x - n * C::kLn2Hi;
  r = r - n * C::kLn2Lo;
  double p = C::kC[13];
  for (int k = 12; k >= 0; --k) p = p * r + C::kC[k];
  std::uint64_t bits;
  std::memcpy(&bits, &t, sizeof bits);
  bits = (bits + 1023u) << 52;
  double scale;
  std::memcpy(&scale, &bits, sizeof scale);
  return p * scale;
}

#if defined(__AVX2__) && defined(__FMA__)
/// e^x for four x ≤ 0 (AVX2 + FMA).
inline __m256d em_exp_nonpositive(__m256d x) noexcept {
  using C = EmExpConstants;
  const __m256d t = _mm256_fmadd_pd(x, _mm256_set1_pd(C::kLog2e), _mm256_set1_pd(C::kShifter));
  const __m256d n = _mm256_sub_pd(t, _mm256_set1_pd(C::kShifter));
  __m256d r = _mm256_fnmadd_pd(n, _mm256_set1_pd(C::kLn2Hi), x);
  r = _mm256_fnmadd_pd(n, _mm256_set1_pd(C::kLn2Lo), r);
  __m256d p = _mm256_set1_pd(C::kC[13]);
  for (int k = 12; k >= 0; --k) p = _mm256_fmadd_pd(p, r, _mm256_set1_pd(C::kC[k]));
  const __m256i e = _mm256_slli_epi64(_mm256_add_epi64(_mm256_castpd_si256(t), _mm256_set1_epi64x(1023)), 52);
  const __m256d v = _mm256_mul_pd(p, _mm256_castsi256_pd(e));
  const __m256d under = _mm256_cmp_pd(x, _mm256_set1_pd(C::kUnderflow), _CMP_LT_OQ);
  return _mm256_andnot_pd(under, v);
}
#endif

#if defined(__SSE2__)
/// e^x for two x ≤ 0 (SSE2, no FMA).
inline __m128d em_exp_nonpositive(__m128d x) noexcept {
  using C = EmExpConstants;
  const __m128d t = _mm_add_pd(_mm_mul_pd(x, _mm_set1_pd(C::kLog2e)), _mm_set1_pd(C::kShifter));
  const __m128d n = _mm_sub_pd(t, _mm_set1_pd(C::kShifter));
  __m128d r = _mm_sub_pd(x, _mm_mul_pd(n, _mm_set1_pd(C::kLn2Hi)));
  r = _mm_sub_pd(r, _mm_mul_pd(n, _mm_set1_pd(C::kLn2Lo)));
  __m128d p = _mm_set1_pd(C::kC[13]);
  for (int k = 12; k >= 0; --k) p = _mm_add_pd(_mm_mul_pd(p, r), _mm_set1_pd(C::kC[k]));
  const __m128i e = _mm_slli_epi64(_mm_add_epi64(_mm_castpd_si128(t), _mm_set1_epi64x(1023)), 52);
  const __m128d v = _mm_mul_pd(p, _mm_castsi128_pd(e));
  const __m128d under = _mm_cmplt_pd(x, _mm_set1_pd(C::kUnderflow));
  return _mm_andnot_pd(under, v);
}
#endif

/// For every row i of the k × c row-major block `l` (row stride c): l_i ← e^(l_i − mx), and
/// sum = Σ_i l_i (overwritten). Requires every l − mx ≤ 0 (mx the column maximum) or NaN; c must be a
/// multiple of 4.
inline void em_exp_rows(double* l, Eigen::Index k, Eigen::Index c, const double* mx, double* sum) noexcept {
#if defined(__AVX2__) && defined(__FMA__)
  for (Eigen::Index j = 0; j < c; j += 4) {
    const __m256d m = _mm256_loadu_pd(mx + j);
    __m256d s = _mm256_setzero_pd();
    for (Eigen::Index i = 0; i < k; ++i) {
      double* p = l + i * c + j;
      const __m256d x = _mm256_sub_pd(_mm256_loadu_pd(p), m);
      // a packet far below the column maximum is zero (< 2^-106 relative to the max): skip the exp
      if (_mm256_movemask_pd(_mm256_cmp_pd(x, _mm256_set1_pd(EmExpConstants::kNegligible), _CMP_NLT_UQ)) == 0) {
        _mm256_storeu_pd(p, _mm256_setzero_pd());
        continue;
      }
      const __m256d v = em_exp_nonpositive(x);
      _mm256_storeu_pd(p, v);
      s = _mm256_add_pd(s, v);
    }
    _mm256_storeu_pd(sum + j, s);
  }
#elif defined(__SSE2__)
  for (Eigen::Index j = 0; j < c; j += 2) {
    const __m128d m = _mm_loadu_pd(mx + j);
    __m128d s = _mm_setzero_pd();
    for (Eigen::Index i = 0; i < k; ++i) {
      double* p = l + i * c + j;
      const __m128d x = _mm_sub_pd(_mm_loadu_pd(p), m);
      if (_mm_movemask_pd(_mm_cmpnlt_pd(x, _mm_set1_pd(EmExpConstants::kNegligible))) == 0) {
        _mm_storeu_pd(p, _mm_setzero_pd());
        continue;
      }
      const __m128d v = em_exp_nonpositive(x);
      _mm_storeu_pd(p, v);
      s = _mm_add_pd(s, v);
    }
    _mm_storeu_pd(sum + j, s);
  }
#else
  for (Eigen::Index j = 0; j < c; ++j) {
    double s = 0.0;
    for (Eigen::Index i = 0; i < k; ++i) {
      double& v = l[i * c + j];
      const double x = v - mx[j];
      v = x < EmExpConstants::kNegligible ? 0.0 : em_exp_nonpositive(x);
      s += v;
    }
    sum[j] = s;
  }
#endif
}

}  // namespace detail
}  // namespace rlfd
