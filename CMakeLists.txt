cmake_minimum_required(VERSION 3.16)

# The version is written once, in include/rlfd/version.hpp.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/include/rlfd/version.hpp" rlfd_version_lines
     REGEX "^#define RLFD_VERSION_(MAJOR|MINOR|PATCH) [0-9]+$")
foreach(part MAJOR MINOR PATCH)
  string(REGEX REPLACE ".*RLFD_VERSION_${part} ([0-9]+).*" "\\1" RLFD_VERSION_${part} "${rlfd_version_lines}")
endforeach()

project(rlfd
  VERSION ${RLFD_VERSION_MAJOR}.${RLFD_VERSION_MINOR}.${RLFD_VERSION_PATCH}
  DESCRIPTION "Reactive learning from demonstration with real-time whole-arm collision avoidance"
  LANGUAGES CXX)

if(CMAKE_CURRENT_SOURCE_DIR STREQUAL CMAKE_SOURCE_DIR)
  set(rlfd_is_top_level ON)
else()
  set(rlfd_is_top_level OFF)
endif()

option(RLFD_BUILD_TESTS "Build the rlfd tests" ${rlfd_is_top_level})
option(RLFD_BUILD_BENCHMARKS "Build the rlfd benchmarks (Google Benchmark)" ${rlfd_is_top_level})
option(RLFD_BUILD_EXAMPLES "Build the rlfd examples and the rlfd command-line tool" ${rlfd_is_top_level})
option(RLFD_SANITIZE "Build tests with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RLFD_NATIVE "Use -march=native for the project's own examples and benchmarks" ON)
option(RLFD_BUILD_FUZZERS "Build the libFuzzer targets (Clang only)" OFF)
# -Werror belongs to CI and developers (.ci/run, the presets, scripts/compile-checks), not to a user's
# first build; a fuzzer build (a developer tool, scripts/fuzz) has it by default.
if(RLFD_BUILD_FUZZERS)
  set(rlfd_werror_default ON)
else()
  set(rlfd_werror_default OFF)
endif()
option(RLFD_WERROR "Treat warnings as errors in the project's own targets" ${rlfd_werror_default})
set(RLFD_COMPILE_CHECKS "" CACHE STRING
    "-march levels (e.g. x86-64-v4;x86-64-v3) at which to compile, without linking or running, one \
translation unit per SIMD kernel header (tests/compile_checks); empty = none")
set(RLFD_PEER_DATA_DIR "" CACHE PATH
    "Folder with peer reference data (pbdlib-oracle/, yumi/, lasa/); empty = look for ../shared/data")
option(RLFD_REQUIRE_PEER_DATA
       "Fail the oracle tests whose peer data is missing (CI) instead of skipping them with a message" OFF)
# The pick-and-pour example's MuJoCo backend (--sim mujoco): on where MuJoCo is found (Debian: libmujoco-dev).
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(MuJoCo 2.2 QUIET)
option(RLFD_BUILD_MUJOCO "Build the pick-and-pour example's MuJoCo backend (needs MuJoCo >= 2.2, Debian's libmujoco-dev)"
       ${MuJoCo_FOUND})
if(RLFD_BUILD_MUJOCO AND NOT MuJoCo_FOUND)
  message(FATAL_ERROR "RLFD_BUILD_MUJOCO=ON but MuJoCo was not found (Debian: apt-get install libmujoco-dev)")
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)  # the DTW reference choice runs pairwise costs on std::thread

# ---------------------------------------------------------------- the library
add_library(rlfd INTERFACE)
add_library(rlfd::rlfd ALIAS rlfd)
target_compile_features(rlfd INTERFACE cxx_std_17)
target_link_libraries(rlfd INTERFACE Eigen3::Eigen Threads::Threads)
target_include_directories(rlfd INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)

# ---------------------------------------------------------------- install and export
install(DIRECTORY include/rlfd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(TARGETS rlfd EXPORT rlfdTargets)
set(rlfd_cmake_dir ${CMAKE_INSTALL_DATADIR}/rlfd/cmake)
install(EXPORT rlfdTargets NAMESPACE rlfd:: DESTINATION ${rlfd_cmake_dir})
configure_package_config_file(cmake/rlfdConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/rlfdConfig.cmake INSTALL_DESTINATION ${rlfd_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rlfdConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion ARCH_INDEPENDENT)
configure_file(cmake/rlfd.pc.in ${CMAKE_CURRENT_BINARY_DIR}/rlfd.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rlfdConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/rlfdConfigVersion.cmake
  DESTINATION ${rlfd_cmake_dir})
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rlfd.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)

# ---------------------------------------------------------------- the project's own programs
if(NOT rlfd_is_top_level)
  return()
endif()

# compile_commands.json in the build directory, for editors and clang-based tools.
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(RLFD_PEER_DATA_DIR STREQUAL "" AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")
  get_filename_component(rlfd_peer_data "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" ABSOLUTE)
else()
  set(rlfd_peer_data "${RLFD_PEER_DATA_DIR}")
endif()
if(RLFD_BUILD_TESTS)
  if(RLFD_REQUIRE_PEER_DATA AND NOT IS_DIRECTORY "${rlfd_peer_data}")
    message(FATAL_ERROR "RLFD_REQUIRE_PEER_DATA=ON but the peer data folder '${rlfd_peer_data}' does not exist "
                        "(set RLFD_PEER_DATA_DIR)")
  elseif(NOT IS_DIRECTORY "${rlfd_peer_data}")
    message(STATUS "rlfd: no peer data folder ('${rlfd_peer_data}'): the oracle tests against pbdlib and "
                   "RobotStudio will be skipped (ctest lists them as skipped)")
  endif()
endif()

# Build time of the project's own targets (never forced on consumers):
# - the tests share one precompiled header (RLFD_PCH; tests/CMakeLists.txt);
# - lld links them where the compiler can use it (RLFD_USE_LLD; Debian: lld), several times faster than
#   ld.bfd on the large test objects; the compiler's default linker otherwise;
# - under RLFD_SANITIZE, RelWithDebInfo has line tables instead of full debug info (Clang
#   -gline-tables-only, GCC -g1): ASan's and UBSan's stack traces keep their file:line, and the
#   compile and the link have far less to write. Debug keeps the full -g for a debugger.
option(RLFD_PCH "Build the tests with one shared precompiled header" ON)
option(RLFD_USE_LLD "Link the project's own programs with lld where the compiler can use it" ON)
if(RLFD_USE_LLD)
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fuse-ld=lld)
  set(CMAKE_REQUIRED_QUIET ON)
  check_cxx_source_compiles("int main() { return 0; }" rlfd_have_lld)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  unset(CMAKE_REQUIRED_QUIET)
  if(rlfd_have_lld)
    add_link_options(-fuse-ld=lld)
  else()
    message(STATUS "rlfd: lld not found (Debian: lld); linking with the compiler's default linker")
  endif()
endif()
if(RLFD_SANITIZE)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    add_compile_options($<$<CONFIG:RelWithDebInfo>:-gline-tables-only>)
  else()
    add_compile_options($<$<CONFIG:RelWithDebInfo>:-g1>)
  endif()
endif()

# Warnings for everything the project compiles itself (never forced on consumers). They are errors
# only with RLFD_WERROR (CI, the presets): a user's first build passes where a newer or different
# compiler warns, while CI fails on any warning of ours.
add_library(rlfd_warnings INTERFACE)
target_compile_options(rlfd_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  $<$<BOOL:${RLFD_WERROR}>:-Werror>)

# rlfd_arch_options(<out_var> <arch>): the compile options for code built with -march=<arch>.
# GCC 12 (12.2 on Debian 12) reports the deliberately self-initialised placeholder of its own AVX-512
# intrinsics (`__m256d __Y = __Y;` in _mm256_undefined_pd, an operand of _mm512_extractf64x4_pd and
# many others, which Eigen's 512-bit reductions call) as "'__Y' (may be) used uninitialized" once the
# intrinsic is inlined into our code, so a system header's inlined code breaks -Werror (GCC PR 105593).
# C++'s -Wall enables -Winit-self, which is what makes `x = x` count as a use of an uninitialised
# value. Where a probe shows that the compiler does this at <arch>, -Wno-init-self is added for the
# targets built at that level only: it silences self-initialisation alone (real, maybe-uninitialised
# reads are still reported), and every other target keeps -Winit-self.
function(rlfd_arch_options out_var arch)
  include(CheckCXXSourceCompiles)
  string(MAKE_C_IDENTIFIER "${arch}" arch_id)
  set(probe [=[
#include <immintrin.h>
#if defined(__AVX512F__)
__m256d rlfd_probe(__m512d x) { return _mm512_extractf64x4_pd(x, 1); }
#endif
int main() { return 0; }
]=])
  set(CMAKE_REQUIRED_QUIET ON)
  set(CMAKE_REQUIRED_FLAGS "-march=${arch} -O2 -Wall -Werror")
  check_cxx_source_compiles("${probe}" rlfd_intrinsics_clean_${arch_id})
  set(options -march=${arch})
  if(NOT rlfd_intrinsics_clean_${arch_id})
    set(CMAKE_REQUIRED_FLAGS "-march=${arch} -O2 -Wall -Werror -Wno-init-self")
    check_cxx_source_compiles("${probe}" rlfd_intrinsics_clean_without_init_self_${arch_id})
    if(rlfd_intrinsics_clean_without_init_self_${arch_id})
      message(STATUS "rlfd: -march=${arch}: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} flags its own "
                     "AVX-512 intrinsics (GCC PR 105593); -Wno-init-self for the targets built at this level")
      list(APPEND options -Wno-init-self)
    endif()
  endif()
  set(${out_var} ${options} PARENT_SCOPE)
endfunction()

# -march=native: the native kernel tests and (with RLFD_NATIVE) the examples and benchmarks.
add_library(rlfd_native INTERFACE)
rlfd_arch_options(rlfd_native_options native)
target_compile_options(rlfd_native INTERFACE ${rlfd_native_options})

# Speed flags for examples and benchmarks in optimised builds (never forced on consumers).
# Without -fno-math-errno GCC does not vectorise loops that call sqrt.
add_library(rlfd_speed INTERFACE)
target_compile_options(rlfd_speed INTERFACE
  $<$<NOT:$<CONFIG:Debug>>:-O3 -fno-math-errno>
  "$<$<AND:$<NOT:$<CONFIG:Debug>>,$<BOOL:${RLFD_NATIVE}>>:${rlfd_native_options}>")

if(RLFD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RLFD_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(RLFD_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(RLFD_COMPILE_CHECKS)
  add_subdirectory(tests/compile_checks)
endif()

# Python bindings (python/, module `rlfd`, pybind11) for Debian's /usr/bin/python3 (the first python3 on PATH
# may be another install without Debian's modules); on by default where pybind11 and Python's headers are
# found. Their pytest tests (tests/python/) say they are skipped without them, and fail where
# RLFD_REQUIRE_PYTHON=1 (CI).
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 of the bindings and their tests")
endif()
set(rlfd_pybind11_default OFF)
if(PYTHON_EXECUTABLE)
  execute_process(COMMAND ${PYTHON_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('include'))"
                  OUTPUT_VARIABLE rlfd_python_include OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(rlfd_python_include AND EXISTS "${rlfd_python_include}/Python.h")
    find_package(pybind11 2.6 CONFIG QUIET)
    set(rlfd_pybind11_default ${pybind11_FOUND})
  endif()
endif()
option(RLFD_BUILD_PYTHON "Build the Python bindings (python/; Debian: pybind11-dev python3-dev python3-numpy)" ${rlfd_pybind11_default})
if(RLFD_BUILD_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "RLFD_BUILD_PYTHON=ON but pybind11 (with Python's headers) was not found for ${PYTHON_EXECUTABLE}")
  endif()
  add_subdirectory(python)
endif()
if(RLFD_BUILD_TESTS)
  add_subdirectory(tests/python)
endif()
if(RLFD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RLFD_BUILD_FUZZERS needs Clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_subdirectory(tests/fuzz)
endif()
