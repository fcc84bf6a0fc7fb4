#include "support/no_alloc.hpp"

#include <Eigen/Core>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <new>

namespace {

thread_local std::size_t t_operator_new_calls = 0;
thread_local std::size_t t_eigen_mallocs = 0;
thread_local int t_active_scopes = 0;

void* counted_allocate(std::size_t size) {
  ++t_operator_new_calls;
  if (size == 0) size = 1;
  if (void* p = std::malloc(size)) return p;
  throw std::bad_alloc();
}

void* counted_allocate_aligned(std::size_t size, std::align_val_t alignment) {
  ++t_operator_new_calls;
  const std::size_t a = static_cast<std::size_t>(alignment);
  std::size_t rounded = (size + a - 1) / a * a;
  if (rounded == 0) rounded = a;
  if (void* p = std::aligned_alloc(a, rounded)) return p;
  throw std::bad_alloc();
}

}  // namespace

// Replacements of the global allocation functions; they only count and forward to malloc.
void* operator new(std::size_t size) { return counted_allocate(size); }
void* operator new[](std::size_t size) { return counted_allocate(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocate(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  try {
    return counted_allocate(size);
  } catch (...) {
    return nullptr;
  }
}
void* operator new(std::size_t size, std::align_val_t a) { return counted_allocate_aligned(size, a); }
void* operator new[](std::size_t size, std::align_val_t a) { return counted_allocate_aligned(size, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace rlfd {
namespace test {

void eigen_assert_failed(const char* expression, const char* file, int line) {
  if (t_active_scopes > 0 && std::strstr(expression, "is_malloc_allowed") != nullptr) {
    ++t_eigen_mallocs;  // Eigen goes on to allocate; the guard reports it at the end of the block.
    return;
  }
  std::fprintf(stderr, "%s:%d: Eigen assertion failed: %s\n", file, line, expression);
  std::abort();
}

AllocationCounter::AllocationCounter() noexcept
    : new_at_start_(t_operator_new_calls), eigen_at_start_(t_eigen_mallocs) {
  ++t_active_scopes;
  Eigen::internal::set_is_malloc_allowed(false);
}

AllocationCounter::~AllocationCounter() { stop(); }

void AllocationCounter::stop() noexcept {
  if (!running_) return;
  new_at_stop_ = t_operator_new_calls;
  eigen_at_stop_ = t_eigen_mallocs;
  running_ = false;
  if (--t_active_scopes == 0) Eigen::internal::set_is_malloc_allowed(true);
}

std::size_t AllocationCounter::operator_new_calls() const noexcept {
  return (running_ ? t_operator_new_calls : new_at_stop_) - new_at_start_;
}

std::size_t AllocationCounter::eigen_mallocs() const noexcept {
  return (running_ ? t_eigen_mallocs : eigen_at_stop_) - eigen_at_start_;
}

}  // namespace test
}  // namespace rlfd
