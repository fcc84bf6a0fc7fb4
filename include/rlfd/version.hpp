#pragma once
/// \file
/// The library version. CMake reads these three lines; keep them the only place it is written.

#define RLFD_VERSION_MAJOR 0
#define RLFD_VERSION_MINOR 1
#define RLFD_VERSION_PATCH 0

namespace rlfd {
/// The version as integers, for run-time checks by consumers.
struct Version {
  int major;
  int minor;
  int patch;
};
inline constexpr Version kVersion{RLFD_VERSION_MAJOR, RLFD_VERSION_MINOR, RLFD_VERSION_PATCH};
}  // namespace rlfd
