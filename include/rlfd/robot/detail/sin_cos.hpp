#pragma once
/// \file
/// Internals of robot/dh_chain.hpp: sine and cosine of all joint angles of a chain at once.
///
/// Forward kinematics is dominated by sin/cos (one pair per joint). For double (and float, which
/// goes through double) the angles are processed as one batch by straight-line code the compiler
/// vectorises: Cody–Waite reduction by pi/2 (three-part constant, exact products for |x| < 2^29) to
/// |r| <= pi/4, then Taylor polynomials of degree 17 (sin) and 16 (cos) by Estrin's scheme, whose
/// truncation error at pi/4 is below 1e-17, and the quadrant by selection. Angles beyond |x| = 1e5 and non-finite ones
/// take std::sin/std::cos. Other scalar types (autodiff, Jets) use ADL sin/cos per element.
/// tests/robot/dh_chain.test.cpp compares the batch with std::sin/std::cos.

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace rlfd {
namespace detail {

/// sin and cos of one angle; generic scalars (found by ADL, e.g. Eigen::AutoDiffScalar).
template <typename Scalar>
inline void sin_cos(const Scalar& x, Scalar& s, Scalar& c) noexcept {
  using std::cos;
  using std::sin;
  s = sin(x);
  c = cos(x);
}

/// Batched sin/cos of N doubles (see the file comment); s[i] = sin(x[i]), c[i] = cos(x[i]).
template <std::size_t N>
inline void sin_cos_batch(const std::array<double, N>& x, std::array<double, N>& s, std::array<double, N>& c) noexcept {
  constexpr double kTwoOverPi = 0.636619772367581343075535053490057448;
  // pi/2 = kPio2a + kPio2b + kPio2c; kPio2a and kPio2b have 25 significant bits.
  constexpr double kPio2a = 1.5707962512969970703125;
  constexpr double kPio2b = 7.549789415861596353352069854736328125e-08;
  constexpr double kPio2c = 5.39030285815811905290e-15;
  constexpr double kFastLimit = 1e5;
  for (std::size_t i = 0; i < N; ++i) {
#if defined(__FAST_MATH__)
    // -ffast-math may fold (y + magic) - magic to y: round with the library instead.
    const double k = std::nearbyint(x[i] * kTwoOverPi);
    const std::int64_t bits = std::abs(k) < 1e15 ? static_cast<std::int64_t>(k) : 0;
#else
    constexpr double kRoundMagic = 6755399441055744.0;  // 1.5 * 2^52: adding it rounds to an integer
    const double t = x[i] * kTwoOverPi + kRoundMagic;
    std::int64_t bits;
    std::memcpy(&bits, &t, sizeof bits);
    const double k = t - kRoundMagic;  // nearest integer to x * 2/pi
#endif
    const double r = ((x[i] - k * kPio2a) - k * kPio2b) - k * kPio2c;
    // Taylor polynomials in u = r^2, evaluated by Estrin's scheme (short dependency chains).
    const double u = r * r;
    const double u2 = u * u;
    const double u4 = u2 * u2;
    // sin r = r + r u (s0 + s1 u + ... + s7 u^7), s_k = (-1)^(k+1) / (2k+3)!
    const double s01 = -1.0 / 6.0 + u * (1.0 / 120.0);
    const double s23 = -1.0 / 5040.0 + u * (1.0 / 362880.0);
    const double s45 = -1.0 / 39916800.0 + u * (1.0 / 6227020800.0);
    const double s67 = -1.0 / 1307674368000.0 + u * (1.0 / 355687428096000.0);
    const double ps = r + (r * u) * ((s01 + u2 * s23) + u4 * (s45 + u2 * s67));
    // cos r = 1 + u (c0 + c1 u + ... + c7 u^7), c_k = (-1)^(k+1) / (2k+2)!
    const double c01 = -0.5 + u * (1.0 / 24.0);
    const double c23 = -1.0 / 720.0 + u * (1.0 / 40320.0);
    const double c45 = -1.0 / 3628800.0 + u * (1.0 / 479001600.0);
    const double c67 = -1.0 / 87178291200.0 + u * (1.0 / 20922789888000.0);
    const double pc = 1.0 + u * ((c01 + u2 * c23) + u4 * (c45 + u2 * c67));
    const std::int64_t quadrant = bits & 3;  // k mod 4 (two's complement low bits)
    const double sin_abs = (quadrant & 1) ? pc : ps;
    const double cos_abs = (quadrant & 1) ? ps : pc;
    s[i] = (quadrant & 2) ? -sin_abs : sin_abs;
    c[i] = ((quadrant + 1) & 2) ? -cos_abs : cos_abs;
  }
  for (std::size_t i = 0; i < N; ++i) {
    if (!(std::abs(x[i]) <= kFastLimit)) {  // huge or non-finite: the library's own reduction
      s[i] = std::sin(x[i]);
      c[i] = std::cos(x[i]);
    }
  }
}

/// sin/cos of N angles of any scalar: batched for double and float, element-wise otherwise.
template <typename Scalar, std::size_t N>
struct SinCosArray {
  static void run(const std::array<Scalar, N>& x, std::array<Scalar, N>& s, std::array<Scalar, N>& c) noexcept {
    for (std::size_t i = 0; i < N; ++i) sin_cos(x[i], s[i], c[i]);
  }
};

template <std::size_t N>
struct SinCosArray<double, N> {
  static void run(const std::array<double, N>& x, std::array<double, N>& s, std::array<double, N>& c) noexcept {
    sin_cos_batch<N>(x, s, c);
  }
};

template <std::size_t N>
struct SinCosArray<float, N> {
  static void run(const std::array<float, N>& x, std::array<float, N>& s, std::array<float, N>& c) noexcept {
    std::array<double, N> xd, sd, cd;
    for (std::size_t i = 0; i < N; ++i) xd[i] = static_cast<double>(x[i]);
    sin_cos_batch<N>(xd, sd, cd);
    for (std::size_t i = 0; i < N; ++i) {
      s[i] = static_cast<float>(sd[i]);
      c[i] = static_cast<float>(cd[i]);
    }
  }
};

/// Rounds N up to a multiple of 4 (a whole number of AVX2 double vectors).
constexpr std::size_t padded_size(std::size_t n) noexcept { return (n + 3) / 4 * 4; }

}  // namespace detail
}  // namespace rlfd
