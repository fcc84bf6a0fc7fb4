# The Python bindings' pytest tests, one CTest test per file, run by Debian's python3 (PYTHON_EXECUTABLE) with
# the package from the build tree. Skipped (CTest matches RLFD_PYTHON_SKIPPED) where the bindings are not built
# or pytest is missing; failed instead where RLFD_REQUIRE_PYTHON=1 (CI).
file(GLOB rlfd_python_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
if(RLFD_BUILD_PYTHON)
  set(rlfd_python_env
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python"
    "RLFD_PEER_DATA_DIR=${rlfd_peer_data}"
    "RLFD_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/data"
    "RLFD_PYTHON_HELPER=$<TARGET_FILE:rlfd_python_test_helper>")
  if(TARGET rlfd_cli)
    list(APPEND rlfd_python_env "RLFD_CLI=$<TARGET_FILE:rlfd_cli>")
  endif()
  if(TARGET rlfd_pick_and_pour)
    list(APPEND rlfd_python_env "RLFD_PICK_AND_POUR=$<TARGET_FILE:rlfd_pick_and_pour>")
  endif()
  # A small C++ program that prints library results the `rlfd` tool does not (tests/python/helper.cpp).
  add_executable(rlfd_python_test_helper helper.cpp)
  target_link_libraries(rlfd_python_test_helper PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)
  foreach(test_file ${rlfd_python_tests})
    get_filename_component(name ${test_file} NAME_WE)
    add_test(NAME python/${name}
      COMMAND ${PYTHON_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_pytest.py ${test_file}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python/${name} PROPERTIES ENVIRONMENT "${rlfd_python_env}"
      SKIP_REGULAR_EXPRESSION "RLFD_PYTHON_SKIPPED" TIMEOUT 600)
  endforeach()
else()
  add_test(NAME python/bindings COMMAND ${CMAKE_COMMAND} -P ${CMAKE_CURRENT_SOURCE_DIR}/python_not_built.cmake)
  set_tests_properties(python/bindings PROPERTIES SKIP_REGULAR_EXPRESSION "RLFD_PYTHON_SKIPPED")
endif()
