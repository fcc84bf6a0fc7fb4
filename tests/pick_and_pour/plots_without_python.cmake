# The pick-and-pour figures' test where CMake found no Python 3: skipped (CTest matches RLFD_PLOTS_SKIPPED),
# or failed when RLFD_REQUIRE_PLOTS=1 (CI).
if("$ENV{RLFD_REQUIRE_PLOTS}" STREQUAL "1")
  message(FATAL_ERROR "RLFD_REQUIRE_PLOTS=1 but no Python 3 was found when CMake configured this build")
endif()
message("RLFD_PLOTS_SKIPPED: no Python 3 found at configure time (Debian: python3-matplotlib python3-numpy python3-pil)")
