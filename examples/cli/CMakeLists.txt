# The `rlfd` command-line tool (target rlfd_cli, executable name `rlfd`).
file(GLOB rlfd_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(rlfd_cli ${rlfd_cli_sources})
set_target_properties(rlfd_cli PROPERTIES OUTPUT_NAME rlfd RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_link_libraries(rlfd_cli PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)
install(TARGETS rlfd_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
