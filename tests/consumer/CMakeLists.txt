# A user's project. MODE=install: rlfd found with find_package after `cmake --install`;
# MODE=subdirectory: rlfd's source tree added with add_subdirectory.
cmake_minimum_required(VERSION 3.16)
project(rlfd_consumer LANGUAGES CXX)

if(RLFD_CONSUMER_MODE STREQUAL "subdirectory")
  add_subdirectory(${RLFD_SOURCE_DIR} rlfd)
  foreach(option RLFD_BUILD_TESTS RLFD_BUILD_BENCHMARKS RLFD_BUILD_EXAMPLES)
    if(${option})
      message(FATAL_ERROR "${option} must default to OFF when rlfd is a subdirectory")
    endif()
  endforeach()
else()
  find_package(rlfd 0.1 CONFIG REQUIRED)
endif()

add_executable(consumer main.cpp)
target_compile_options(consumer PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror)
target_link_libraries(consumer PRIVATE rlfd::rlfd)
