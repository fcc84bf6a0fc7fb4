# Single-file examples: examples/<name>.cpp -> rlfd_example_<name>.
file(GLOB rlfd_example_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(source ${rlfd_example_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(rlfd_example_${name} ${source})
  target_link_libraries(rlfd_example_${name} PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)
endforeach()

# The `rlfd` command-line tool.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()

# The pick-and-pour experiment (the main demo).
add_subdirectory(pick_and_pour)
