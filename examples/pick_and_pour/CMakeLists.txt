# The pick-and-pour experiment (the main demo): rlfd_pick_and_pour. Its headers (examples/pick_and_pour/*.hpp)
# are also what tests/pick_and_pour/ checks. Three translation units so that the stages compile in parallel.
add_executable(rlfd_pick_and_pour main.cpp learn.cpp trials.cpp)
set_target_properties(rlfd_pick_and_pour PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(rlfd_pick_and_pour PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)
