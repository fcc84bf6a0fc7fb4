#pragma once
// Force-included into every test translation unit (see tests/CMakeLists.txt), before Eigen.
// - EIGEN_RUNTIME_NO_MALLOC lets the no-allocation guard forbid Eigen's heap use in a block.
// - eigen_assert stays active in optimised test builds; a forbidden heap allocation is counted
//   by the guard (the test then fails with a message) instead of aborting the whole run.

#define EIGEN_RUNTIME_NO_MALLOC

namespace rlfd {
namespace test {
void eigen_assert_failed(const char* expression, const char* file, int line);
}  // namespace test
}  // namespace rlfd

#define eigen_assert(x)                                          \
  do {                                                           \
    if (!static_cast<bool>(x)) {                                 \
      ::rlfd::test::eigen_assert_failed(#x, __FILE__, __LINE__); \
    }                                                            \
  } while (false)
