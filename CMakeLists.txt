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
set(RLFD_PEER_DATA_DIR "" CACHE PATH
    "Folder with peer reference data (pbdlib-oracle/, yumi/, lasa/); empty = look for ../shared/data")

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

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(RLFD_PEER_DATA_DIR STREQUAL "" AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data")
  get_filename_component(rlfd_peer_data "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" ABSOLUTE)
else()
  set(rlfd_peer_data "${RLFD_PEER_DATA_DIR}")
endif()

# Warnings for everything the project compiles itself (never forced on consumers).
add_library(rlfd_warnings INTERFACE)
target_compile_options(rlfd_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)

# Speed flags for examples and benchmarks in optimised builds (never forced on consumers).
# Without -fno-math-errno GCC does not vectorise loops that call sqrt.
add_library(rlfd_speed INTERFACE)
target_compile_options(rlfd_speed INTERFACE
  $<$<NOT:$<CONFIG:Debug>>:-O3 -fno-math-errno>
  $<$<AND:$<NOT:$<CONFIG:Debug>>,$<BOOL:${RLFD_NATIVE}>>:-march=native>)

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
if(RLFD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RLFD_BUILD_FUZZERS needs Clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_subdirectory(tests/fuzz)
endif()
