#pragma once
/// \file
/// Small helpers that throw exceptions whose message names the input and the problem.
///
///     rlfd::check_argument(n > 0, "Demonstration '", label, "': no samples (N = 0)");
///
/// These are for setup and learning code only; the online path never throws.

#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace rlfd {

/// Concatenates the streamed representation of every argument into one string.
template <typename... Args>
std::string make_message(const Args&... args) {
  std::ostringstream os;
  os.precision(10);
  (void)std::initializer_list<int>{((void)(os << args), 0)...};
  return os.str();
}

/// Throws std::invalid_argument with the concatenated message.
template <typename... Args>
[[noreturn]] void throw_invalid_argument(const Args&... args) {
  throw std::invalid_argument(make_message(args...));
}

/// Throws std::runtime_error with the concatenated message.
template <typename... Args>
[[noreturn]] void throw_runtime_error(const Args&... args) {
  throw std::runtime_error(make_message(args...));
}

/// Throws std::invalid_argument with the concatenated message unless `condition` holds.
/// The message arguments are only formatted when the check fails.
template <typename... Args>
void check_argument(bool condition, const Args&... args) {
  if (!condition) throw_invalid_argument(args...);
}

/// Throws std::runtime_error with the concatenated message unless `condition` holds.
template <typename... Args>
void check_runtime(bool condition, const Args&... args) {
  if (!condition) throw_runtime_error(args...);
}

}  // namespace rlfd
