#pragma once
/// \file
/// Scalar-generic numeric helpers (they work for float, double, long double and autodiff-like
/// scalars, for which std::isfinite and Eigen's allFinite() are not available). The library's one
/// finiteness test: it reads the exponent bits of IEEE scalars, so it holds under -ffast-math and
/// -ffinite-math-only too, where std::isfinite and `x - x == 0` fold to true.

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>
#include <utility>

namespace rlfd {
namespace detail {

/// True when T has a member value() (Eigen::AutoDiffScalar and similar: finite when its value is).
template <typename T, typename = void>
struct HasScalarValue : std::false_type {};
template <typename T>
struct HasScalarValue<T, std::void_t<decltype(std::declval<const T&>().value())>> : std::true_type {};

/// True when the target stores scalars least significant byte first.
constexpr bool little_endian_target() noexcept {
#if defined(__BYTE_ORDER__) && defined(__ORDER_LITTLE_ENDIAN__)
  return __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
#elif defined(_M_X64) || defined(_M_IX86) || defined(_M_ARM64)
  return true;
#else
  return false;
#endif
}

/// True when the IEEE exponent field (`exponent_mask` of the unsigned integer U read from the bytes
/// [offset, offset + sizeof(U)) of x) is not all ones.
template <typename U, typename T>
inline bool exponent_not_all_ones(const T& x, std::size_t offset, U exponent_mask) noexcept {
  U bits;
  std::memcpy(&bits, reinterpret_cast<const unsigned char*>(&x) + offset, sizeof(U));
  return (bits & exponent_mask) != exponent_mask;
}

/// True when x is neither NaN nor ±inf. float, double, long double: the exponent bits (not all
/// ones); a scalar with value() (autodiff): its value; any other scalar: x − x == 0 (0 exactly for
/// every finite x and NaN otherwise in IEEE arithmetic without -ffinite-math-only).
template <typename Scalar>
inline bool is_finite_value(const Scalar& x) noexcept {
  if constexpr (std::is_same<Scalar, double>::value) {
    return exponent_not_all_ones<std::uint64_t>(x, 0, 0x7FF0000000000000ULL);
  } else if constexpr (std::is_same<Scalar, float>::value) {
    return exponent_not_all_ones<std::uint32_t>(x, 0, 0x7F800000U);
  } else if constexpr (std::is_same<Scalar, long double>::value &&
                       std::numeric_limits<long double>::digits == std::numeric_limits<double>::digits) {
    return is_finite_value(static_cast<double>(x));  // long double is double
  } else if constexpr (std::is_same<Scalar, long double>::value && std::numeric_limits<long double>::digits == 64 &&
                       little_endian_target()) {
    return exponent_not_all_ones<std::uint16_t>(x, 8, 0x7FFFU);  // x87 extended: sign and exponent in bytes 8-9
  } else if constexpr (std::is_same<Scalar, long double>::value && std::numeric_limits<long double>::digits == 113 &&
                       little_endian_target()) {
    return exponent_not_all_ones<std::uint16_t>(x, 14, 0x7FFFU);  // binary128: bytes 14-15
  } else if constexpr (std::is_integral<Scalar>::value) {
    return true;
  } else if constexpr (HasScalarValue<Scalar>::value) {
    return is_finite_value(x.value());
  } else {
    return x - x == Scalar(0);  // NOLINT(misc-redundant-expression): the IEEE self-subtraction is the test
  }
}

/// True when every entry of m is finite (see is_finite_value).
template <typename Derived>
bool all_finite_values(const Eigen::DenseBase<Derived>& m) noexcept {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!is_finite_value(m(i, j))) return false;
  return true;
}

}  // namespace detail
}  // namespace rlfd
