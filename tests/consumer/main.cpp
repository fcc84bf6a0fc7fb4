// A consumer of the installed (or added) rlfd package: includes everything, uses a little of it.
#include <rlfd/rlfd.hpp>

#include <cstdio>

int main() {
  static_assert(RLFD_VERSION_MAJOR == rlfd::kVersion.major, "version macros and constants agree");
  std::printf("rlfd %d.%d.%d\n", rlfd::kVersion.major, rlfd::kVersion.minor, rlfd::kVersion.patch);
  return 0;
}
