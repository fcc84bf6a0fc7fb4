#pragma once
/// \file
/// Approximate comparison of Eigen matrices for tests: |a - b| <= abs_tol + rel_tol * max(|a|, |b|)
/// element-wise. NaN-aware: NaN matches NaN only when both sides are NaN at the same place; an
/// infinity matches only the same infinity. On failure the message names the worst entry.

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

namespace rlfd {
namespace test {

/// Default tolerance for a scalar type: a few hundred ulps around 1 (≈ 4e-5 for float, 7e-14 for double).
template <typename Scalar>
constexpr Scalar default_tolerance() {
  return Scalar(300) * std::numeric_limits<Scalar>::epsilon();
}

struct ApproxReport {
  bool ok = true;
  std::string message;
};

template <typename DerivedA, typename DerivedB>
ApproxReport compare_approx(const Eigen::MatrixBase<DerivedA>& a, const Eigen::MatrixBase<DerivedB>& b, double abs_tol,
                            double rel_tol) {
  ApproxReport report;
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    std::ostringstream os;
    os << "shape mismatch: " << a.rows() << "x" << a.cols() << " vs " << b.rows() << "x" << b.cols();
    return {false, os.str()};
  }
  double worst_excess = -1.0;
  Eigen::Index wi = -1, wj = -1;
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      const double x = static_cast<double>(a(i, j));
      const double y = static_cast<double>(b(i, j));
      bool entry_ok;
      double excess = 0.0;
      if (std::isnan(x) || std::isnan(y)) {
        entry_ok = std::isnan(x) && std::isnan(y);
        excess = entry_ok ? 0.0 : std::numeric_limits<double>::infinity();
      } else if (std::isinf(x) || std::isinf(y)) {
        entry_ok = x == y;
        excess = entry_ok ? 0.0 : std::numeric_limits<double>::infinity();
      } else {
        const double diff = std::abs(x - y);
        const double allowed = abs_tol + rel_tol * std::max(std::abs(x), std::abs(y));
        entry_ok = diff <= allowed;
        excess = diff - allowed;
      }
      if (!entry_ok && excess > worst_excess) {
        worst_excess = excess;
        wi = i;
        wj = j;
      }
      report.ok = report.ok && entry_ok;
    }
  }
  if (!report.ok) {
    std::ostringstream os;
    os.precision(17);
    os << "worst entry (" << wi << "," << wj << "): " << static_cast<double>(a(wi, wj)) << " vs "
       << static_cast<double>(b(wi, wj)) << " (abs_tol " << abs_tol << ", rel_tol " << rel_tol << ")";
    if (a.size() <= 64) os << "\nleft:\n" << a << "\nright:\n" << b;
    report.message = os.str();
  }
  return report;
}

}  // namespace test
}  // namespace rlfd

/// CHECK that two Eigen expressions agree element-wise within abs + rel * max(|a|,|b|).
#define RLFD_CHECK_APPROX(a, b, abs_tol, rel_tol)                                                           \
  do {                                                                                                      \
    const auto rlfd_report_ =                                                                               \
        ::rlfd::test::compare_approx((a), (b), static_cast<double>(abs_tol), static_cast<double>(rel_tol)); \
    INFO(#a " ~ " #b ": " << rlfd_report_.message);                                                         \
    CHECK(rlfd_report_.ok);                                                                                 \
  } while (false)

#define RLFD_REQUIRE_APPROX(a, b, abs_tol, rel_tol)                                                         \
  do {                                                                                                      \
    const auto rlfd_report_ =                                                                               \
        ::rlfd::test::compare_approx((a), (b), static_cast<double>(abs_tol), static_cast<double>(rel_tol)); \
    INFO(#a " ~ " #b ": " << rlfd_report_.message);                                                         \
    REQUIRE(rlfd_report_.ok);                                                                               \
  } while (false)
