# The pick-and-pour experiment (the main demo): rlfd_pick_and_pour. Its headers (examples/pick_and_pour/*.hpp)
# are also what tests/pick_and_pour/ checks. Three translation units so that the stages compile in parallel.
add_executable(rlfd_pick_and_pour main.cpp learn.cpp trials.cpp)
set_target_properties(rlfd_pick_and_pour PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(rlfd_pick_and_pour PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)

# The MuJoCo backend (--sim mujoco): the plant in its own library, the only code that includes MuJoCo.
if(RLFD_BUILD_MUJOCO)
  add_library(rlfd_pick_and_pour_mujoco STATIC mujoco_plant.cpp)
  target_link_libraries(rlfd_pick_and_pour_mujoco PUBLIC rlfd::rlfd PRIVATE MuJoCo::MuJoCo rlfd_speed rlfd_warnings)
  target_compile_definitions(rlfd_pick_and_pour_mujoco PRIVATE
    RLFD_PICK_AND_POUR_ASSETS="${CMAKE_CURRENT_SOURCE_DIR}/assets")
  # The MuJoCo trials in their own translation unit: trials.cpp compiles as it does without MuJoCo.
  target_sources(rlfd_pick_and_pour PRIVATE mujoco_trials.cpp)
  target_link_libraries(rlfd_pick_and_pour PRIVATE rlfd_pick_and_pour_mujoco)
  target_compile_definitions(rlfd_pick_and_pour PRIVATE RLFD_PICK_AND_POUR_MUJOCO=1)
endif()

# The MuJoCo backend's end-to-end test (tests/examples/): one short seeded grasp-and-pour trial. Without
# MuJoCo it prints RLFD_MUJOCO_SKIPPED and ctest lists it as skipped (RLFD_REQUIRE_MUJOCO=1 makes that a failure).
if(RLFD_BUILD_TESTS AND TARGET rlfd_testing)
  if(RLFD_BUILD_MUJOCO)
    find_package(Catch2 2 REQUIRED)
    include(Catch)
    add_executable(rlfd_test_examples_mujoco_pick_and_pour ${PROJECT_SOURCE_DIR}/tests/examples/mujoco_pick_and_pour.test.cpp)
    target_link_libraries(rlfd_test_examples_mujoco_pick_and_pour PRIVATE rlfd_testing rlfd_pick_and_pour_mujoco)
    target_include_directories(rlfd_test_examples_mujoco_pick_and_pour PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(rlfd_test_examples_mujoco_pick_and_pour PRIVATE
      RLFD_PICK_AND_POUR_ASSETS="${CMAKE_CURRENT_SOURCE_DIR}/assets")
    catch_discover_tests(rlfd_test_examples_mujoco_pick_and_pour TEST_PREFIX "examples/mujoco_pick_and_pour: "
                         PROPERTIES TIMEOUT 300)
  else()
    add_test(NAME examples/mujoco_pick_and_pour
             COMMAND ${CMAKE_COMMAND} -P ${PROJECT_SOURCE_DIR}/tests/examples/mujoco_missing.cmake)
    set_tests_properties(examples/mujoco_pick_and_pour PROPERTIES SKIP_REGULAR_EXPRESSION "RLFD_MUJOCO_SKIPPED")
  endif()
endif()
