# The Python bindings' tests where CMake did not build the bindings: skipped (CTest matches RLFD_PYTHON_SKIPPED),
# or failed when RLFD_REQUIRE_PYTHON=1 (CI).
if("$ENV{RLFD_REQUIRE_PYTHON}" STREQUAL "1")
  message(FATAL_ERROR "RLFD_REQUIRE_PYTHON=1 but the Python bindings were not built (RLFD_BUILD_PYTHON is OFF: "
                      "pybind11-dev or python3-dev missing when CMake configured this build)")
endif()
message("RLFD_PYTHON_SKIPPED: the Python bindings were not built (RLFD_BUILD_PYTHON=OFF; Debian: pybind11-dev python3-dev, scripts/deps)")
