# Driver for the consumer tests (run by ctest with cmake -P).
# Inputs: RLFD_SOURCE_DIR, MODE (install | subdirectory), WORK_DIR, CXX.
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "consumer test step failed (${rc}): ${cmd}")
  endif()
endfunction()

set(generator_args -G Ninja)
find_program(ninja_exe ninja)
if(NOT ninja_exe)
  set(generator_args)
endif()

if(MODE STREQUAL "install")
  run(${CMAKE_COMMAND} ${generator_args} -S "${RLFD_SOURCE_DIR}" -B "${WORK_DIR}/rlfd-build"
      -DCMAKE_CXX_COMPILER=${CXX} -DRLFD_BUILD_TESTS=OFF -DRLFD_BUILD_BENCHMARKS=OFF
      -DRLFD_BUILD_EXAMPLES=OFF -DCMAKE_INSTALL_PREFIX=${WORK_DIR}/prefix)
  run(${CMAKE_COMMAND} --install "${WORK_DIR}/rlfd-build")
  foreach(f include/rlfd/rlfd.hpp share/rlfd/cmake/rlfdConfig.cmake
            share/rlfd/cmake/rlfdConfigVersion.cmake share/rlfd/cmake/rlfdTargets.cmake
            share/pkgconfig/rlfd.pc)
    if(NOT EXISTS "${WORK_DIR}/prefix/${f}")
      message(FATAL_ERROR "the install is missing ${f}")
    endif()
  endforeach()
  set(consumer_args -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DRLFD_CONSUMER_MODE=install)
else()
  set(consumer_args -DRLFD_SOURCE_DIR=${RLFD_SOURCE_DIR} -DRLFD_CONSUMER_MODE=subdirectory)
endif()

run(${CMAKE_COMMAND} ${generator_args} -S "${CMAKE_CURRENT_LIST_DIR}" -B "${WORK_DIR}/consumer-build"
    -DCMAKE_CXX_COMPILER=${CXX} ${consumer_args})
run(${CMAKE_COMMAND} --build "${WORK_DIR}/consumer-build")
run("${WORK_DIR}/consumer-build/consumer")
