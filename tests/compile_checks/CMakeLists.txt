# Compile-only checks (configured when RLFD_COMPILE_CHECKS lists -march levels; scripts/compile-checks).
# One small translation unit per SIMD kernel header instantiates its kernels for float and double; each
# level in RLFD_COMPILE_CHECKS compiles all of them into one object library (nothing is linked or run),
# with the project's warnings and the optimisation of the project's optimised targets (-O3 in Release;
# several warnings, maybe-uninitialized among them, only show with optimisation). So a warning or an
# error at AVX-512 (x86-64-v4) or AVX2 (x86-64-v3) shows on any machine, whatever its own CPU has.
include(CheckCXXCompilerFlag)
file(GLOB rlfd_compile_check_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(arch ${RLFD_COMPILE_CHECKS})
  string(MAKE_C_IDENTIFIER "${arch}" arch_id)
  check_cxx_compiler_flag(-march=${arch} rlfd_have_march_${arch_id})
  if(NOT rlfd_have_march_${arch_id})
    message(FATAL_ERROR "RLFD_COMPILE_CHECKS: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} does not "
                        "accept -march=${arch}")
  endif()
  rlfd_arch_options(rlfd_check_options ${arch})
  set(target rlfd_compile_checks_${arch_id})
  add_library(${target} OBJECT ${rlfd_compile_check_sources})
  target_link_libraries(${target} PRIVATE rlfd::rlfd rlfd_warnings)
  # -fno-math-errno as in rlfd_speed: the examples and benchmarks build the kernels with it, and it
  # changes what GCC vectorises (loops that call sqrt).
  target_compile_options(${target} PRIVATE ${rlfd_check_options} -fno-math-errno)
endforeach()
