#pragma once
/// \file
/// The one SIMD layer of the library's kernels (the batched ESF, the whole-arm avoidance passes, the
/// EM exponential, the DTW steps): a lane type with the few operations they use. Not public API.
///
///     using L = rlfd::detail::simd::Lanes<double>;       // the native width: L::kN lanes
///     L::V x = L::load(p), y = L::splat(2.0);
///     L::M m = L::lt(x, y);                               // lane masks
///     L::store(p, L::sel(m, L::sqrt(x), y));
///
/// Lanes<T, N> for float and double and N > 1 is a GCC/Clang vector (`vector_size`): arithmetic by
/// the built-in operators, masks as integer vectors of the same width (all ones / all zeros per
/// lane, combined with & | ~). Lanes<T, 1> is the portable one-lane form for any scalar type
/// (float, double, long double, autodiff types): V = T, M a bool wrapper; every kernel written on
/// Lanes compiles to scalar code with it.
///
/// The width is chosen at compile time: 32 bytes (4 doubles, 8 floats) with AVX (AVX-512 too: the
/// kernels are laid out for 8 single-precision capsules per obstacle), 16 bytes with SSE2 or another
/// GCC/Clang target, one lane with RLFD_DISABLE_SIMD or another compiler. Everything is in an inline
/// namespace named after the instruction set the translation unit is built for (avx512, avx2, avx,
/// sse2, vec16, scalar), so translation units built with different -m flags never share a symbol of
/// the layer; a public entry point that runs lane code takes the tag simd::Isa as a defaulted
/// template argument for the same reason. No type with a lane member appears in a public struct.

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "rlfd/core/detail/numeric.hpp"

#if !defined(RLFD_DISABLE_SIMD) && (defined(__GNUC__) || defined(__clang__))
#define RLFD_SIMD_VECTOR 1
#if defined(__AVX512F__)
#define RLFD_SIMD_ISA avx512
#define RLFD_SIMD_BYTES 32
#elif defined(__AVX2__) && defined(__FMA__)
#define RLFD_SIMD_ISA avx2
#define RLFD_SIMD_BYTES 32
#elif defined(__AVX__)
#define RLFD_SIMD_ISA avx
#define RLFD_SIMD_BYTES 32
#elif defined(__SSE2__)
#define RLFD_SIMD_ISA sse2
#define RLFD_SIMD_BYTES 16
#else
#define RLFD_SIMD_ISA vec16
#define RLFD_SIMD_BYTES 16
#endif
#else
#define RLFD_SIMD_VECTOR 0
#define RLFD_SIMD_ISA scalar
#define RLFD_SIMD_BYTES 0
#endif

#if RLFD_SIMD_VECTOR && (defined(__SSE2__) || defined(__AVX__))
#include <immintrin.h>
#define RLFD_SIMD_X86 1
#else
#define RLFD_SIMD_X86 0
#endif

#if defined(__GNUC__) || defined(__clang__)
#define RLFD_SIMD_INLINE inline __attribute__((always_inline))
#define RLFD_SIMD_LAMBDA_INLINE __attribute__((always_inline))  // after a lambda's parameter list
// One copy of a function's machine code (never inlined): every caller then rounds alike, whatever
// the compiler would have contracted into FMAs in each inlined copy.
#define RLFD_SIMD_NOINLINE __attribute__((noinline))
#else
#define RLFD_SIMD_INLINE inline
#define RLFD_SIMD_LAMBDA_INLINE
#define RLFD_SIMD_NOINLINE
#endif

namespace rlfd {
namespace detail {
namespace simd {

/// The widest vector any build uses (bytes), whatever the instruction set: storage that lane code
/// reads or writes a whole vector at a time is padded to it, so that its size is the same in every
/// translation unit.
constexpr int kMaxVectorBytes = 32;
constexpr int kMaxFloatLanes = kMaxVectorBytes / 4;

inline namespace RLFD_SIMD_ISA {

/// The instruction-set tag: a defaulted template argument of the public entry points that run lane
/// code (so that their instantiations differ by name between translation units built differently).
struct Isa {};

/// Bytes of the native vector (0: one lane).
constexpr int kVectorBytes = RLFD_SIMD_BYTES;

#define RLFD_SIMD_STRING2(x) #x
#define RLFD_SIMD_STRING(x) RLFD_SIMD_STRING2(x)
/// The name of the inline namespace, i.e. of the instruction set this translation unit's lanes use.
constexpr const char* kIsaName = RLFD_SIMD_STRING(RLFD_SIMD_ISA);

/// True for the scalars the vector lanes hold (float, double).
template <typename T>
constexpr bool kVectorScalar = std::is_same<T, float>::value || std::is_same<T, double>::value;

/// Native lane count of T: kVectorBytes / sizeof(T) for float and double, 1 otherwise.
template <typename T>
constexpr int kNativeLanes = (kVectorScalar<T> && kVectorBytes > 0) ? kVectorBytes / static_cast<int>(sizeof(T)) : 1;

/// The integer type of T's bits (float, double) and its exponent field.
template <typename T>
struct Bits;
template <>
struct Bits<double> {
  using Int = std::int64_t;
  static constexpr Int kExponent = 0x7FF0000000000000LL;
  static constexpr Int kTwiceBias = 0x7FE0000000000000LL;  // bits(kTwiceBias - exponent(x)) = 2^-e
  static constexpr Int kSign = static_cast<Int>(0x8000000000000000ULL);
};
template <>
struct Bits<float> {
  using Int = std::int32_t;
  static constexpr Int kExponent = 0x7F800000;
  static constexpr Int kTwiceBias = 0x7F000000;
  static constexpr Int kSign = static_cast<Int>(0x80000000U);
};

template <typename To, typename From>
RLFD_SIMD_INLINE To bit_cast(const From& from) noexcept {
  static_assert(sizeof(To) == sizeof(From), "bit_cast between types of one size");
  To to;
  std::memcpy(&to, &from, sizeof(To));
  return to;
}

/// N lanes of T (the primary template: a GCC/Clang vector; N > 1, T float or double).
template <typename T, int N = kNativeLanes<T>>
struct Lanes {
#if RLFD_SIMD_VECTOR
  static_assert(kVectorScalar<T> && N > 1, "vector lanes hold float or double");
  static constexpr int kN = N;
  static constexpr int kBytes = N * static_cast<int>(sizeof(T));
  using Int = typename Bits<T>::Int;
  typedef T V __attribute__((vector_size(kBytes)));
  typedef Int M __attribute__((vector_size(kBytes)));

  static RLFD_SIMD_INLINE V splat(T s) noexcept {
#if RLFD_SIMD_X86
    // (one broadcast: V{} + s would also add the zero vector, which -0 + 0 = +0 keeps)
    if constexpr (kBytes == 32 && std::is_same<T, double>::value) return V(_mm256_set1_pd(s));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value) return V(_mm256_set1_ps(s));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value) return V(_mm_set1_pd(s));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value) return V(_mm_set1_ps(s));
#endif
    V v;
    for (int i = 0; i < N; ++i) v[i] = s;
    return v;
  }
  static RLFD_SIMD_INLINE M mask(bool b) noexcept {
    M m;
    for (int i = 0; i < N; ++i) m[i] = b ? Int(-1) : Int(0);
    return m;
  }
  static RLFD_SIMD_INLINE V load(const T* p) noexcept {
    V v;
    std::memcpy(&v, p, sizeof(V));
    return v;
  }
  static RLFD_SIMD_INLINE void store(T* p, const V& v) noexcept { std::memcpy(p, &v, sizeof(V)); }
  static RLFD_SIMD_INLINE T get(const V& v, int l) noexcept { return v[l]; }
  static RLFD_SIMD_INLINE bool get(const M& m, int l) noexcept { return m[l] != 0; }

  static RLFD_SIMD_INLINE M lt(V a, V b) noexcept { return (M)(a < b); }
  static RLFD_SIMD_INLINE M gt(V a, V b) noexcept { return (M)(a > b); }
  static RLFD_SIMD_INLINE M le(V a, V b) noexcept { return (M)(a <= b); }
  static RLFD_SIMD_INLINE M ge(V a, V b) noexcept { return (M)(a >= b); }
  /// m ? a : b, lane by lane.
  static RLFD_SIMD_INLINE V sel(M m, V a, V b) noexcept { return (V)(((M)a & m) | ((M)b & ~m)); }
  /// b < a ? b : a (NaN in a gives b, NaN in b gives a: the scalar select's rule).
  static RLFD_SIMD_INLINE V min(V a, V b) noexcept {
#if RLFD_SIMD_X86
    // minpd/minps(x, y) = x < y ? x : y
    if constexpr (kBytes == 32 && std::is_same<T, double>::value) return V(_mm256_min_pd(__m256d(b), __m256d(a)));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value) return V(_mm256_min_ps(__m256(b), __m256(a)));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value) return V(_mm_min_pd(__m128d(b), __m128d(a)));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value) return V(_mm_min_ps(__m128(b), __m128(a)));
#endif
    return sel(lt(b, a), b, a);
  }
  /// a < b ? b : a.
  static RLFD_SIMD_INLINE V max(V a, V b) noexcept {
#if RLFD_SIMD_X86
    if constexpr (kBytes == 32 && std::is_same<T, double>::value) return V(_mm256_max_pd(__m256d(b), __m256d(a)));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value) return V(_mm256_max_ps(__m256(b), __m256(a)));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value) return V(_mm_max_pd(__m128d(b), __m128d(a)));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value) return V(_mm_max_ps(__m128(b), __m128(a)));
#endif
    return sel(lt(a, b), b, a);
  }
  /// Correctly rounded square root, lane by lane.
  static RLFD_SIMD_INLINE V sqrt(V x) noexcept {
#if RLFD_SIMD_X86
    if constexpr (kBytes == 32 && std::is_same<T, double>::value) return V(_mm256_sqrt_pd(__m256d(x)));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value) return V(_mm256_sqrt_ps(__m256(x)));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value) return V(_mm_sqrt_pd(__m128d(x)));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value) return V(_mm_sqrt_ps(__m128(x)));
#endif
    V r = x;
    for (int i = 0; i < N; ++i) r[i] = std::sqrt(x[i]);
    return r;
  }
  /// a b + c, fused where the target has FMA (one rounding), else a product and a sum.
  static RLFD_SIMD_INLINE V fma(V a, V b, V c) noexcept {
#if RLFD_SIMD_X86 && defined(__FMA__)
    if constexpr (kBytes == 32 && std::is_same<T, double>::value)
      return V(_mm256_fmadd_pd(__m256d(a), __m256d(b), __m256d(c)));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value)
      return V(_mm256_fmadd_ps(__m256(a), __m256(b), __m256(c)));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value)
      return V(_mm_fmadd_pd(__m128d(a), __m128d(b), __m128d(c)));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value)
      return V(_mm_fmadd_ps(__m128(a), __m128(b), __m128(c)));
#endif
    return a * b + c;
  }
  /// |x| (the sign bit cleared).
  static RLFD_SIMD_INLINE V abs(V x) noexcept { return (V)((M)x & ~(M)splat(T(-0.0))); }
  /// x with the sign of y, for x >= 0 (the sign bit of y or-ed in).
  static RLFD_SIMD_INLINE V copysign(V x, V y) noexcept { return (V)((M)x | ((M)y & (M)splat(T(-0.0)))); }
  /// 2^-e for x > 0 normal, 2^e <= x < 2^(e+1) (exponent bits; no division).
  static RLFD_SIMD_INLINE V exp_scale(V x) noexcept { return (V)(Bits<T>::kTwiceBias - ((M)x & Bits<T>::kExponent)); }
  /// 2^n for integral n (as T) in the normal range, by the exponent bits of n + 2^52 (resp. 2^23)
  /// plus 1.5 * 2^52: `shifted` is n + 1.5 * 2^52 (double) or n + 1.5 * 2^23 (float).
  static RLFD_SIMD_INLINE V pow2_of_shifted(V shifted) noexcept {
    constexpr int kMantissa = std::is_same<T, double>::value ? 52 : 23;
    return (V)((((M)shifted) + Int((1 << (sizeof(T) == 8 ? 10 : 7)) - 1)) << kMantissa);
  }
  /// The lanes that are neither NaN nor infinite (the exponent field tested: holds under -ffast-math).
  static RLFD_SIMD_INLINE M finite(V x) noexcept { return (M)(((M)x & Bits<T>::kExponent) != Bits<T>::kExponent); }
  /// x itself, hidden from the compiler (no instruction): a product it must not contract into an FMA.
  static RLFD_SIMD_INLINE V opaque(V x) noexcept {
#if RLFD_SIMD_X86
    __asm__("" : "+x"(x));
#endif
    return x;
  }
  /// Bit l set when lane l of m is set.
  static RLFD_SIMD_INLINE unsigned bits(M m) noexcept {
#if RLFD_SIMD_X86
    if constexpr (kBytes == 32 && std::is_same<T, double>::value) return unsigned(_mm256_movemask_pd(__m256d(m)));
    if constexpr (kBytes == 32 && std::is_same<T, float>::value) return unsigned(_mm256_movemask_ps(__m256(m)));
    if constexpr (kBytes == 16 && std::is_same<T, double>::value) return unsigned(_mm_movemask_pd(__m128d(m)));
    if constexpr (kBytes == 16 && std::is_same<T, float>::value) return unsigned(_mm_movemask_ps(__m128(m)));
#endif
    unsigned r = 0;
    for (int i = 0; i < N; ++i) r |= (m[i] != 0 ? 1u : 0u) << i;
    return r;
  }
  static RLFD_SIMD_INLINE bool any(M m) noexcept { return bits(m) != 0u; }

  /// The vector {f(0), ..., f(N-1)} (built in registers, not through memory).
  template <typename F>
  static RLFD_SIMD_INLINE V gather(const F& f) noexcept {
    return gather_impl(f, std::make_integer_sequence<int, N>());
  }
  /// The mask {b(0), ..., b(N-1)} of bools (integer negation, no branch).
  template <typename F>
  static RLFD_SIMD_INLINE M gather_mask(const F& b) noexcept {
    return gather_mask_impl(b, std::make_integer_sequence<int, N>());
  }
  /// f(0), ..., f(N-1) unrolled with constant lane indices (so that v[l] is a register extract).
  template <typename F>
  static RLFD_SIMD_INLINE void each(const F& f) noexcept {
    each_impl(f, std::make_integer_sequence<int, N>());
  }
  /// Rows of K consecutive T, one per lane (rows[l] points to K scalars), as K vectors:
  /// out[k] = {rows[0][k], ..., rows[N-1][k]}. With AVX, for double K = 2 (a 4 × 2 transpose:
  /// 16-byte loads, vinsertf128, unpack) and for float K = 4 (8 × 4: 16-byte loads, vinsertf128,
  /// unpack of floats then of pairs); element by element otherwise.
  template <int K>
  static RLFD_SIMD_INLINE void load_rows(const T* const* rows, V (&out)[K]) noexcept {
#if RLFD_SIMD_X86 && defined(__AVX__)
    if constexpr (kBytes == 32 && std::is_same<T, double>::value && K == 2) {
      const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(rows[0])), _mm_loadu_pd(rows[2]), 1);
      const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(rows[1])), _mm_loadu_pd(rows[3]), 1);
      out[0] = V(_mm256_unpacklo_pd(a, b));
      out[1] = V(_mm256_unpackhi_pd(a, b));
      return;
    }
    if constexpr (kBytes == 32 && std::is_same<T, float>::value && K == 4) {
      const auto row = [&](int l) {  // objects l and l + 4 share a register
        return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(rows[l])), _mm_loadu_ps(rows[l + 4]), 1);
      };
      const __m256 r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
      const __m256d t0 = _mm256_castps_pd(_mm256_unpacklo_ps(r0, r1)),
                    t1 = _mm256_castps_pd(_mm256_unpackhi_ps(r0, r1));
      const __m256d t2 = _mm256_castps_pd(_mm256_unpacklo_ps(r2, r3)),
                    t3 = _mm256_castps_pd(_mm256_unpackhi_ps(r2, r3));
      out[0] = V(_mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2)));
      out[1] = V(_mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2)));
      out[2] = V(_mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3)));
      out[3] = V(_mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3)));
      return;
    }
#endif
    for (int k = 0; k < K; ++k) out[k] = gather([&](int l) { return rows[l][k]; });
  }
  /// The inverse of load_rows: lane l of in[0..K-1] to rows[l][0..K-1].
  template <int K>
  static RLFD_SIMD_INLINE void store_rows(T* const* rows, const V (&in)[K]) noexcept {
#if RLFD_SIMD_X86 && defined(__AVX__)
    if constexpr (kBytes == 32 && std::is_same<T, double>::value && K == 2) {
      const __m256d lo = _mm256_unpacklo_pd(__m256d(in[0]), __m256d(in[1]));
      const __m256d hi = _mm256_unpackhi_pd(__m256d(in[0]), __m256d(in[1]));
      _mm_storeu_pd(rows[0], _mm256_castpd256_pd128(lo));
      _mm_storeu_pd(rows[2], _mm256_extractf128_pd(lo, 1));
      _mm_storeu_pd(rows[1], _mm256_castpd256_pd128(hi));
      _mm_storeu_pd(rows[3], _mm256_extractf128_pd(hi, 1));
      return;
    }
    if constexpr (kBytes == 32 && std::is_same<T, float>::value && K == 4) {
      const __m256d t0 = _mm256_castps_pd(_mm256_unpacklo_ps(__m256(in[0]), __m256(in[1])));
      const __m256d t1 = _mm256_castps_pd(_mm256_unpackhi_ps(__m256(in[0]), __m256(in[1])));
      const __m256d t2 = _mm256_castps_pd(_mm256_unpacklo_ps(__m256(in[2]), __m256(in[3])));
      const __m256d t3 = _mm256_castps_pd(_mm256_unpackhi_ps(__m256(in[2]), __m256(in[3])));
      const __m256 r[4] = {_mm256_castpd_ps(_mm256_unpacklo_pd(t0, t2)), _mm256_castpd_ps(_mm256_unpackhi_pd(t0, t2)),
                           _mm256_castpd_ps(_mm256_unpacklo_pd(t1, t3)), _mm256_castpd_ps(_mm256_unpackhi_pd(t1, t3))};
      for (int l = 0; l < 4; ++l) {
        _mm_storeu_ps(rows[l], _mm256_castps256_ps128(r[l]));
        _mm_storeu_ps(rows[l + 4], _mm256_extractf128_ps(r[l], 1));
      }
      return;
    }
#endif
    each([&](int l) {
      for (int k = 0; k < K; ++k) rows[l][k] = in[k][l];
    });
  }
  /// Rows of K scalars per lane are read and written a whole row at a time (load_rows, store_rows).
  static constexpr int kRowScalars = RLFD_SIMD_X86 && kBytes == 32 ? (std::is_same<T, double>::value ? 2 : 4) : 1;
  /// The lanes as float (for double lanes: rounded to nearest).
  static RLFD_SIMD_INLINE typename Lanes<float, N>::V to_float(V x) noexcept {
    return __builtin_convertvector(x, typename Lanes<float, N>::V);
  }

 private:
  template <typename F, int... I>
  static RLFD_SIMD_INLINE V gather_impl(const F& f, std::integer_sequence<int, I...>) noexcept {
    return V{static_cast<T>(f(I))...};
  }
  template <typename F, int... I>
  static RLFD_SIMD_INLINE M gather_mask_impl(const F& b, std::integer_sequence<int, I...>) noexcept {
    return M{static_cast<Int>(-static_cast<Int>(b(I)))...};
  }
  template <typename F, int... I>
  static RLFD_SIMD_INLINE void each_impl(const F& f, std::integer_sequence<int, I...>) noexcept {
    (f(I), ...);
  }
#endif  // RLFD_SIMD_VECTOR
};

/// K vectors transposed once so that lane l's K values can be added to K consecutive scalars:
/// acc[k] += in[k][l]. With AVX and double (K even) the vectors are unpacked into pairs per lane
/// (no lane crossing), so that a lane adds with K/2 two-wide additions instead of K extracts and
/// scalar additions; the sums are the same, lane by lane in the same order.
template <typename T, int N, int K>
struct LaneRows {
  using L = Lanes<T, N>;
  using V = typename L::V;
#if RLFD_SIMD_X86 && defined(__AVX__)
  static constexpr bool kPairs = std::is_same<T, double>::value && N == 4 && K % 2 == 0;
#else
  static constexpr bool kPairs = false;
#endif
  RLFD_SIMD_INLINE explicit LaneRows(const V (&in)[K]) noexcept {
#if RLFD_SIMD_X86 && defined(__AVX__)
    if constexpr (kPairs) {
      for (int k = 0; k < K; k += 2) {  // unpacklo: lanes 0 (low half) and 2 (high half); unpackhi: 1 and 3
        const __m256d lo = _mm256_unpacklo_pd(__m256d(in[k]), __m256d(in[k + 1]));
        const __m256d hi = _mm256_unpackhi_pd(__m256d(in[k]), __m256d(in[k + 1]));
        pairs_[0][k / 2] = _mm256_castpd256_pd128(lo), pairs_[2][k / 2] = _mm256_extractf128_pd(lo, 1);
        pairs_[1][k / 2] = _mm256_castpd256_pd128(hi), pairs_[3][k / 2] = _mm256_extractf128_pd(hi, 1);
      }
      return;
    }
#endif
    for (int k = 0; k < K; ++k) in_[k] = in[k];
  }
  /// acc[k] += lane l of in[k], k = 0..K-1 (l a constant: Lanes::each).
  RLFD_SIMD_INLINE void add_to(int l, T* acc) const noexcept {
#if RLFD_SIMD_X86 && defined(__AVX__)
    if constexpr (kPairs) {
      for (int k = 0; k < K / 2; ++k) _mm_storeu_pd(acc + 2 * k, _mm_add_pd(_mm_loadu_pd(acc + 2 * k), pairs_[l][k]));
      return;
    }
#endif
    for (int k = 0; k < K; ++k) acc[k] += L::get(in_[k], l);
  }

 private:
#if RLFD_SIMD_X86 && defined(__AVX__)
  __m128d pairs_[kPairs ? 4 : 1][kPairs ? K / 2 : 1];
#endif
  V in_[kPairs ? 1 : K];
};

/// The mask of one lane.
struct Mask1 {
  bool b;
  friend RLFD_SIMD_INLINE Mask1 operator&(Mask1 x, Mask1 y) noexcept { return {x.b && y.b}; }
  friend RLFD_SIMD_INLINE Mask1 operator|(Mask1 x, Mask1 y) noexcept { return {x.b || y.b}; }
  friend RLFD_SIMD_INLINE Mask1 operator~(Mask1 x) noexcept { return {!x.b}; }
};

/// One lane of any scalar type: the portable form of every kernel (RLFD_DISABLE_SIMD, other
/// compilers, and the scalars that have no vector lanes).
template <typename T>
struct Lanes<T, 1> {
  using V = T;
  using M = Mask1;
  static constexpr int kN = 1;

  static RLFD_SIMD_INLINE V splat(const T& s) noexcept { return s; }
  static RLFD_SIMD_INLINE M mask(bool b) noexcept { return {b}; }
  static RLFD_SIMD_INLINE V load(const T* p) noexcept { return *p; }
  static RLFD_SIMD_INLINE void store(T* p, const V& v) noexcept { *p = v; }
  static RLFD_SIMD_INLINE T get(const V& v, int) noexcept { return v; }
  static RLFD_SIMD_INLINE bool get(const M& m, int) noexcept { return m.b; }

  static RLFD_SIMD_INLINE M lt(const V& a, const V& b) noexcept { return {a < b}; }
  static RLFD_SIMD_INLINE M gt(const V& a, const V& b) noexcept { return {a > b}; }
  static RLFD_SIMD_INLINE M le(const V& a, const V& b) noexcept { return {a <= b}; }
  static RLFD_SIMD_INLINE M ge(const V& a, const V& b) noexcept { return {a >= b}; }
  static RLFD_SIMD_INLINE V sel(M m, const V& a, const V& b) noexcept { return m.b ? a : b; }
  static RLFD_SIMD_INLINE V min(const V& a, const V& b) noexcept { return b < a ? b : a; }
  static RLFD_SIMD_INLINE V max(const V& a, const V& b) noexcept { return a < b ? b : a; }
  static RLFD_SIMD_INLINE V sqrt(const V& x) noexcept {
    using std::sqrt;
    return sqrt(x);
  }
  static RLFD_SIMD_INLINE V fma(const V& a, const V& b, const V& c) noexcept {
#if defined(__FMA__)
    if constexpr (kVectorScalar<T>) return std::fma(a, b, c);
#endif
    return a * b + c;
  }
  static RLFD_SIMD_INLINE V abs(const V& x) noexcept {
    if constexpr (kVectorScalar<T>) {
      return bit_cast<T>(bit_cast<typename Bits<T>::Int>(x) & ~Bits<T>::kSign);
    } else {
      return x < T(0) ? T(-x) : x;
    }
  }
  static RLFD_SIMD_INLINE V copysign(const V& x, const V& y) noexcept {
    if constexpr (kVectorScalar<T>) {
      using I = typename Bits<T>::Int;
      return bit_cast<T>(bit_cast<I>(x) | (bit_cast<I>(y) & Bits<T>::kSign));
    } else {
      return y < T(0) ? T(-x) : x;
    }
  }
  static RLFD_SIMD_INLINE V exp_scale(const V& x) noexcept {
    static_assert(kVectorScalar<T>, "exp_scale reads the bits of float or double");
    using I = typename Bits<T>::Int;
    return bit_cast<T>(static_cast<I>(Bits<T>::kTwiceBias - (bit_cast<I>(x) & Bits<T>::kExponent)));
  }
  static RLFD_SIMD_INLINE V pow2_of_shifted(const V& shifted) noexcept {
    static_assert(kVectorScalar<T>, "pow2_of_shifted writes the bits of float or double");
    using I = typename Bits<T>::Int;
    using U = std::make_unsigned_t<I>;
    constexpr int kMantissa = std::is_same<T, double>::value ? 52 : 23;
    const U bias = (1u << (sizeof(T) == 8 ? 10 : 7)) - 1u;
    return bit_cast<T>(static_cast<U>((bit_cast<U>(shifted) + bias) << kMantissa));
  }
  static RLFD_SIMD_INLINE M finite(const V& x) noexcept { return {is_finite_value(x)}; }
  static RLFD_SIMD_INLINE V opaque(V x) noexcept {
#if (defined(__GNUC__) || defined(__clang__)) && defined(__SSE2__)
    if constexpr (kVectorScalar<T>) __asm__("" : "+x"(x));  // (an empty statement: no instruction)
#endif
    return x;
  }
  static RLFD_SIMD_INLINE unsigned bits(M m) noexcept { return m.b ? 1u : 0u; }
  static RLFD_SIMD_INLINE bool any(M m) noexcept { return m.b; }
  template <typename F>
  static RLFD_SIMD_INLINE V gather(const F& f) noexcept {
    return static_cast<T>(f(0));
  }
  template <typename F>
  static RLFD_SIMD_INLINE M gather_mask(const F& b) noexcept {
    return {static_cast<bool>(b(0))};
  }
  template <typename F>
  static RLFD_SIMD_INLINE void each(const F& f) noexcept {
    f(0);
  }
  template <int K>
  static RLFD_SIMD_INLINE void load_rows(const T* const* rows, V (&out)[K]) noexcept {
    for (int k = 0; k < K; ++k) out[k] = rows[0][k];
  }
  template <int K>
  static RLFD_SIMD_INLINE void store_rows(T* const* rows, const V (&in)[K]) noexcept {
    for (int k = 0; k < K; ++k) rows[0][k] = in[k];
  }
  static constexpr int kRowScalars = 1;
  static RLFD_SIMD_INLINE float to_float(const V& x) noexcept { return static_cast<float>(x); }
};

// ---------------------------------------------------------------------------------------------
// Lane bit sets (bit l for lane l, up to 8 lanes) and their byte form (one byte 0 or 1 per lane,
// lane 0 first in memory).

/// Number of set bits.
RLFD_SIMD_INLINE int popcount(unsigned bits) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_popcount(bits);
#else
  int n = 0;
  for (; bits != 0u; bits &= bits - 1u) ++n;
  return n;
#endif
}

/// Index of the lowest set bit (bits != 0).
RLFD_SIMD_INLINE int lowest_bit(unsigned bits) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  return __builtin_ctz(bits);
#else
  int l = 0;
  while (((bits >> l) & 1u) == 0u) ++l;
  return l;
#endif
}

/// The byte form of every 8-bit set.
constexpr std::uint64_t byte_form(unsigned bits) noexcept {
  std::uint64_t bytes = 0;
  for (unsigned l = 0; l < 8; ++l) {
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    const unsigned shift = 8 * (7 - l);
#else
    const unsigned shift = 8 * l;
#endif
    bytes |= static_cast<std::uint64_t>((bits >> l) & 1u) << shift;
  }
  return bytes;
}
struct ByteFormTable {
  std::uint64_t bytes[256];
};
constexpr ByteFormTable make_byte_form_table() noexcept {
  ByteFormTable t{};
  for (unsigned bits = 0; bits < 256; ++bits) t.bytes[bits] = byte_form(bits);
  return t;
}
inline constexpr ByteFormTable kByteForm = make_byte_form_table();

/// The lane numbers of the set bits of every 8-bit set, increasing, one per byte from the lowest
/// byte (the rest 0).
struct SetLanesTable {
  std::uint64_t lanes[256];
};
constexpr SetLanesTable make_set_lanes_table() noexcept {
  SetLanesTable t{};
  for (unsigned bits = 0; bits < 256; ++bits) {
    unsigned n = 0;
    for (unsigned l = 0; l < 8; ++l)
      if ((bits >> l) & 1u) t.lanes[bits] |= static_cast<std::uint64_t>(l) << (8 * n++);
  }
  return t;
}
inline constexpr SetLanesTable kSetLanes = make_set_lanes_table();

/// The bit set of a byte form: bit l set when byte l of `bytes` is not 0.
RLFD_SIMD_INLINE unsigned bits_of_bytes(std::uint64_t bytes) noexcept {
#if RLFD_SIMD_X86 && defined(__x86_64__)
  const __m128i b = _mm_cvtsi64_si128(static_cast<long long>(bytes));
  return static_cast<unsigned>(_mm_movemask_epi8(_mm_cmpeq_epi8(b, _mm_setzero_si128()))) ^ 0xFFFFu;
#else
  unsigned bits = 0u;
  unsigned char b[8];
  std::memcpy(b, &bytes, 8);
  for (unsigned l = 0; l < 8; ++l) bits |= (b[l] != 0 ? 1u : 0u) << l;
  return bits & 0xFFu;
#endif
}

/// Appends idx0 + l for every set bit l of the 8-bit set `bits` to list[listed...]; returns the
/// new count. With AVX2 branch-free (one 8-int store: the list needs 8 ints of room beyond its
/// last entry).
RLFD_SIMD_INLINE int append_set_lanes(int* list, int listed, int idx0, unsigned bits) noexcept {
#if RLFD_SIMD_X86 && defined(__AVX2__)
  const __m256i lanes = _mm256_cvtepu8_epi32(_mm_cvtsi64_si128(static_cast<long long>(kSetLanes.lanes[bits & 0xFFu])));
  _mm256_storeu_si256(reinterpret_cast<__m256i*>(list + listed), _mm256_add_epi32(lanes, _mm256_set1_epi32(idx0)));
  return listed + popcount(bits);
#else
  for (; bits != 0u; bits &= bits - 1u) list[listed++] = idx0 + lowest_bit(bits);
  return listed;
#endif
}

}  // namespace RLFD_SIMD_ISA
}  // namespace simd
}  // namespace detail
}  // namespace rlfd
