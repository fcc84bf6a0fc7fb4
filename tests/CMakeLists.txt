find_package(Catch2 2 REQUIRED)
include(Catch)

# One compiled Catch2 main and the shared helpers (tests/support/).
add_library(rlfd_testing STATIC support/catch_main.cpp support/no_alloc.cpp)
target_link_libraries(rlfd_testing PUBLIC rlfd::rlfd Catch2::Catch2 rlfd_warnings)
target_include_directories(rlfd_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Every test TU sees tests/support/eigen_config.hpp first: EIGEN_RUNTIME_NO_MALLOC and an
# eigen_assert that stays on in optimised builds and reports heap use to the no-allocation guard.
# It is force-included, except in targets with RLFD_TEST_PCH set (rlfd_test_use_pch below), where it is
# the first header of the shared precompiled header instead.
target_compile_options(rlfd_testing PUBLIC
  "$<$<NOT:$<BOOL:$<TARGET_PROPERTY:RLFD_TEST_PCH>>>:SHELL:-include ${CMAKE_CURRENT_SOURCE_DIR}/support/eigen_config.hpp>")
target_compile_definitions(rlfd_testing PUBLIC
  RLFD_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  RLFD_PEER_DATA_DIR="${rlfd_peer_data}"
  RLFD_REQUIRE_PEER_DATA=$<BOOL:${RLFD_REQUIRE_PEER_DATA}>)
# An oracle test without its peer data prints RLFD_PEER_DATA_SKIPPED (support/peer_data.hpp): ctest lists it
# as skipped. Under RLFD_REQUIRE_PEER_DATA it fails instead.
set(rlfd_peer_skip PROPERTIES SKIP_REGULAR_EXPRESSION "RLFD_PEER_DATA_SKIPPED")
if(RLFD_SANITIZE)
  target_compile_options(rlfd_testing PUBLIC
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(rlfd_testing PUBLIC -fsanitize=address,undefined)
endif()
find_package(orocos_kdl QUIET)

# One precompiled header for the test executables (RLFD_PCH): eigen_config.hpp first, then Eigen, Catch2
# and the standard headers most tests use. It is built once, in rlfd_testing (by no_alloc.cpp; the Catch2
# main defines CATCH_CONFIG_MAIN before catch.hpp and so compiles without it), and reused by every test
# target whose compile options are rlfd_testing's own: a PCH built with other options is rejected by Clang
# and ignored by GCC (CMake passes -Winvalid-pch with the PCH, so that warns, an error under RLFD_WERROR),
# so the targets with their own -march or -ffast-math keep the force-included eigen_config.hpp and parse
# the headers themselves.
if(RLFD_PCH)
  set_target_properties(rlfd_testing PROPERTIES RLFD_TEST_PCH ON)
  target_precompile_headers(rlfd_testing PRIVATE
    ${CMAKE_CURRENT_SOURCE_DIR}/support/eigen_config.hpp
    <Eigen/Dense> <catch2/catch.hpp>
    <algorithm> <cmath> <fstream> <limits> <random> <sstream> <stdexcept> <string> <vector>)
  set_source_files_properties(support/catch_main.cpp PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()
# rlfd_test_use_pch(<target>): <target> (linking rlfd_testing, no options of its own) uses the shared PCH.
function(rlfd_test_use_pch target)
  if(RLFD_PCH)
    set_target_properties(${target} PROPERTIES RLFD_TEST_PCH ON)
    target_precompile_headers(${target} REUSE_FROM rlfd_testing)
  endif()
endfunction()

# The tests of the kernels on the SIMD lanes of core/detail/simd.hpp (ctest label "kernel", target
# rlfd_kernel_tests): built again with -march=native below, and by themselves with RLFD_DISABLE_SIMD
# (the one-lane paths) in CI.
set(rlfd_kernel_tests learn/dtw_kernel learn/em_kernels safety/esf safety/esf_batch safety/avoidance
                      safety/avoidance_culling safety/avoidance_scalar_path)
add_custom_target(rlfd_kernel_tests)

# One executable per test file: tests/<module>/<name>.test.cpp -> rlfd_test_<module>_<name>.
# The files mirror include/rlfd/<module>/<name>.hpp; small executables keep builds parallel and
# let one header's tests build while another header is being edited.
foreach(module support core learn robot safety control io)
  file(GLOB rlfd_module_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.test.cpp)
  foreach(source ${rlfd_module_tests})
    get_filename_component(name ${source} NAME)
    string(REPLACE ".test.cpp" "" name ${name})
    set(target rlfd_test_${module}_${name})
    add_executable(${target} ${source})
    target_link_libraries(${target} PRIVATE rlfd_testing)
    rlfd_test_use_pch(${target})
    if("${module}/${name}" IN_LIST rlfd_kernel_tests)
      catch_discover_tests(${target} TEST_PREFIX "${module}/${name}: " ${rlfd_peer_skip} LABELS kernel)
      add_dependencies(rlfd_kernel_tests ${target})
    else()
      catch_discover_tests(${target} TEST_PREFIX "${module}/${name}: " ${rlfd_peer_skip})
    endif()
  endforeach()
endforeach()

# The NaN guards under -ffast-math (where `x - x == 0` and std::isfinite fold to true): the same test
# file built with the suite's flags and with -ffast-math.
foreach(variant default fast_math)
  set(target rlfd_test_nan_guards_${variant})
  add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/fast_math/nan_guards.test.cpp)
  target_link_libraries(${target} PRIVATE rlfd_testing)
  if(variant STREQUAL "fast_math")
    target_compile_options(${target} PRIVATE -ffast-math)
  else()
    rlfd_test_use_pch(${target})
  endif()
  catch_discover_tests(${target} TEST_PREFIX "nan_guards (${variant}): " PROPERTIES LABELS kernel)
  add_dependencies(rlfd_kernel_tests ${target})
endforeach()

# Two translation units of one program built for different instruction sets (x86-64 and
# x86-64-v3), both using the whole-arm avoidance (tests/odr/): separate lane code, one layout,
# the same results. The x86-64-v3 unit runs only where the CPU has AVX2 and FMA.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-march=x86-64-v3 rlfd_tests_have_march_v3)
if(rlfd_tests_have_march_v3 AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  rlfd_arch_options(rlfd_odr_wide_options x86-64-v3)
  add_executable(rlfd_test_odr odr/odr.test.cpp odr/odr_baseline.cpp odr/odr_wide.cpp)
  target_link_libraries(rlfd_test_odr PRIVATE rlfd_testing)
  set_source_files_properties(odr/odr_baseline.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64")
  set_source_files_properties(odr/odr_wide.cpp PROPERTIES COMPILE_OPTIONS "${rlfd_odr_wide_options}")
  catch_discover_tests(rlfd_test_odr TEST_PREFIX "odr: " PROPERTIES LABELS kernel)
  add_dependencies(rlfd_kernel_tests rlfd_test_odr)
endif()

# The SIMD kernels have AVX2/FMA variants that only a -march=native build selects (the benchmarks
# use them): build their tests a second time with it, so both the baseline and the native paths run
# (the whole-arm avoidance too: its capsule, bound and pair passes run in the same lanes).
check_cxx_compiler_flag(-march=native rlfd_tests_have_march_native)
if(rlfd_tests_have_march_native)
  foreach(kernel_test learn/dtw_kernel learn/em_kernels learn/tpgmm_soa_product safety/esf_batch
                      safety/avoidance safety/avoidance_culling)
    string(REPLACE "/" "_" name ${kernel_test})
    set(target rlfd_test_${name}_native)
    add_executable(${target} ${CMAKE_CURRENT_SOURCE_DIR}/${kernel_test}.test.cpp)
    target_link_libraries(${target} PRIVATE rlfd_testing rlfd_native)
    catch_discover_tests(${target} TEST_PREFIX "${kernel_test} (native): ")
  endforeach()
endif()

# The `rlfd` command-line tool, tested through its executable (built with the examples).
if(RLFD_BUILD_EXAMPLES)
  add_executable(rlfd_test_cli_cli cli/cli.test.cpp)
  target_link_libraries(rlfd_test_cli_cli PRIVATE rlfd_testing)
  rlfd_test_use_pch(rlfd_test_cli_cli)
  target_compile_definitions(rlfd_test_cli_cli PRIVATE RLFD_CLI_PATH="$<TARGET_FILE:rlfd_cli>")
  add_dependencies(rlfd_test_cli_cli rlfd_cli)
  catch_discover_tests(rlfd_test_cli_cli TEST_PREFIX "cli/cli: " ${rlfd_peer_skip})
  add_executable(rlfd_test_cli_cli_online cli/cli_online.test.cpp)
  target_link_libraries(rlfd_test_cli_cli_online PRIVATE rlfd_testing)
  rlfd_test_use_pch(rlfd_test_cli_cli_online)
  target_compile_definitions(rlfd_test_cli_cli_online PRIVATE RLFD_CLI_PATH="$<TARGET_FILE:rlfd_cli>")
  add_dependencies(rlfd_test_cli_cli_online rlfd_cli)
  catch_discover_tests(rlfd_test_cli_cli_online TEST_PREFIX "cli/cli_online: ")
endif()

# Consumer projects: rlfd through find_package after an install, and through add_subdirectory.
add_test(NAME consumer.find_package
  COMMAND ${CMAKE_COMMAND} -DRLFD_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DMODE=install
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-install -DCXX=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
add_test(NAME consumer.add_subdirectory
  COMMAND ${CMAKE_COMMAND} -DRLFD_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DMODE=subdirectory
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer-subdirectory -DCXX=${CMAKE_CXX_COMPILER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)

# The pick-and-pour example's success criteria: its headers are in examples/pick_and_pour/.
add_executable(rlfd_test_pick_and_pour_criteria pick_and_pour/criteria.test.cpp)
target_link_libraries(rlfd_test_pick_and_pour_criteria PRIVATE rlfd_testing)
rlfd_test_use_pch(rlfd_test_pick_and_pour_criteria)
target_include_directories(rlfd_test_pick_and_pour_criteria PRIVATE ${PROJECT_SOURCE_DIR}/examples/pick_and_pour)
catch_discover_tests(rlfd_test_pick_and_pour_criteria TEST_PREFIX "pick_and_pour/criteria: ")

# The pick-and-pour figures: the example with tiny settings, then its plot script (Debian's Python with
# NumPy, Matplotlib and Pillow). Skipped without them, failed instead where RLFD_REQUIRE_PLOTS=1 (CI).
if(RLFD_BUILD_EXAMPLES)
  if(EXISTS /usr/bin/python3)
    set(rlfd_plot_python_default /usr/bin/python3)
  else()
    find_program(rlfd_plot_python_default NAMES python3)
  endif()
  set(RLFD_PLOT_PYTHON "${rlfd_plot_python_default}" CACHE FILEPATH "Python 3 with NumPy, Matplotlib and Pillow for the figures' test")
  if(RLFD_PLOT_PYTHON)
    add_test(NAME pick_and_pour/plots
      COMMAND ${RLFD_PLOT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/pick_and_pour/plots.test.py
              $<TARGET_FILE:rlfd_pick_and_pour> ${PROJECT_SOURCE_DIR}/examples/pick_and_pour/plot_figures.py
              ${CMAKE_CURRENT_BINARY_DIR}/pick_and_pour_plots)
  else()
    add_test(NAME pick_and_pour/plots COMMAND ${CMAKE_COMMAND} -P ${CMAKE_CURRENT_SOURCE_DIR}/pick_and_pour/plots_without_python.cmake)
  endif()
  set_tests_properties(pick_and_pour/plots PROPERTIES SKIP_REGULAR_EXPRESSION "RLFD_PLOTS_SKIPPED" TIMEOUT 900)
endif()
