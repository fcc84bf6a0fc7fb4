find_package(benchmark REQUIRED)
find_package(orocos_kdl QUIET)

# One benchmark binary per stage: benchmarks/<stage>.bench.cpp -> rlfd_bench_<stage>.
# Orocos KDL, when installed, is linked in so that peers run side by side in the same binary.
# build_context.cpp, compiled into each binary with its flags, prints what the kernels were built for
# (instruction sets, Eigen's packet and rlfd's lane widths) next to the CPU Google Benchmark reports.
file(GLOB rlfd_benchmark_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.bench.cpp)
foreach(source ${rlfd_benchmark_sources})
  get_filename_component(stage ${source} NAME_WE)
  add_executable(rlfd_bench_${stage} ${source} ${CMAKE_CURRENT_SOURCE_DIR}/build_context.cpp)
  target_link_libraries(rlfd_bench_${stage} PRIVATE rlfd::rlfd benchmark::benchmark_main rlfd_speed rlfd_warnings)
  target_include_directories(rlfd_bench_${stage} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(orocos_kdl_FOUND)
    target_compile_definitions(rlfd_bench_${stage} PRIVATE RLFD_HAVE_KDL=1)
    target_include_directories(rlfd_bench_${stage} SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
    target_link_libraries(rlfd_bench_${stage} PRIVATE ${orocos_kdl_LIBRARIES})
  endif()
endforeach()
