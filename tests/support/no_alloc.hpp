#pragma once
/// \file
/// A guard that proves a block of code does not touch the heap:
///
///     RLFD_REQUIRE_NO_ALLOC { controller.step(state, command); }
///
/// It counts calls of the global operator new (all forms) made by this thread inside the block, and
/// Eigen heap allocations (EIGEN_RUNTIME_NO_MALLOC: Eigen allocates with std::malloc, not new).
/// The block fails the test, naming the count, when either is non-zero.

#include <catch2/catch.hpp>

#include <cstddef>

namespace rlfd {
namespace test {

/// Counts heap allocations made by the current thread while it is alive. Not nestable.
class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  /// Global operator new calls so far in this scope.
  std::size_t operator_new_calls() const noexcept;
  /// Eigen heap allocations so far in this scope.
  std::size_t eigen_mallocs() const noexcept;
  std::size_t total() const noexcept { return operator_new_calls() + eigen_mallocs(); }

  /// Stops counting (idempotent); the counts stay readable.
  void stop() noexcept;

 private:
  std::size_t new_at_start_;
  std::size_t eigen_at_start_;
  std::size_t new_at_stop_ = 0;
  std::size_t eigen_at_stop_ = 0;
  bool running_ = true;
};

/// Implementation of RLFD_REQUIRE_NO_ALLOC: runs the loop body exactly once.
class NoAllocScope {
 public:
  bool first_pass() const noexcept { return !done_; }
  void finish() {
    counter_.stop();
    done_ = true;
    INFO("operator new calls: " << counter_.operator_new_calls()
                                << ", Eigen heap allocations: " << counter_.eigen_mallocs());
    REQUIRE(counter_.total() == 0u);
  }

 private:
  AllocationCounter counter_;
  bool done_ = false;
};

}  // namespace test
}  // namespace rlfd

#define RLFD_REQUIRE_NO_ALLOC                                                              \
  for (::rlfd::test::NoAllocScope rlfd_no_alloc_scope_; rlfd_no_alloc_scope_.first_pass(); \
       rlfd_no_alloc_scope_.finish())
