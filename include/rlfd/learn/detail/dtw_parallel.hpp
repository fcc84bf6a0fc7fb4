#pragma once
/// \file
/// Internals of learn/dtw.hpp: a small fork-join loop over independent tasks with std::thread.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <thread>
#include <vector>

namespace rlfd {
namespace detail {

/// Number of worker threads for `requested` (0 = one per hardware core), never more than `tasks`.
inline int dtw_thread_count(int requested, std::size_t tasks) {
  unsigned hw = std::thread::hardware_concurrency();
  if (hw == 0) hw = 1;
  const std::size_t want = requested > 0 ? static_cast<std::size_t>(requested) : static_cast<std::size_t>(hw);
  return static_cast<int>(std::max<std::size_t>(1, std::min(want, tasks)));
}

/// Runs body(task, worker) for task in [0, tasks) on `workers` threads (the calling thread is worker 0).
/// Tasks are handed out one at a time from an atomic counter. The first exception thrown by any
/// task is rethrown here after all workers have stopped.
template <typename Body>
void dtw_parallel_for(std::size_t tasks, int workers, Body&& body) {
  if (workers <= 1 || tasks <= 1) {
    for (std::size_t t = 0; t < tasks; ++t) body(t, 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::vector<std::exception_ptr> errors(static_cast<std::size_t>(workers));
  auto run = [&](int worker) {
    try {
      for (;;) {
        if (failed.load(std::memory_order_relaxed)) return;
        const std::size_t t = next.fetch_add(1, std::memory_order_relaxed);
        if (t >= tasks) return;
        body(t, worker);
      }
    } catch (...) {
      errors[static_cast<std::size_t>(worker)] = std::current_exception();
      failed.store(true, std::memory_order_relaxed);
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(static_cast<std::size_t>(workers - 1));
  for (int w = 1; w < workers; ++w) {
    try {
      threads.emplace_back(run, w);
    } catch (...) {
      break;  // could not start another thread: the ones running (and this one) do all tasks
    }
  }
  run(0);
  for (auto& th : threads) th.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace detail
}  // namespace rlfd
