# The Python package `rlfd`: the compiled module rlfd._rlfd (pybind11) and the pure-Python package files.
# In the build tree the package is laid out in ${CMAKE_CURRENT_BINARY_DIR}/rlfd, importable with
# PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR} (the tests do that); `cmake --install` puts it into the interpreter's
# site-packages (RLFD_PYTHON_INSTALL_DIR, relative to the install prefix).
set(rlfd_python_package_dir ${CMAKE_CURRENT_BINARY_DIR}/rlfd)

pybind11_add_module(rlfd_python MODULE NO_EXTRAS
  src/module.cpp src/bind_learn.cpp src/bind_dtw.cpp src/bind_robot.cpp src/bind_control.cpp src/bind_io.cpp)
# NO_EXTRAS: no LTO, so the module's arithmetic is that of the `rlfd` tool built with the same flags (the
# tests compare the two bit for bit). The library and pybind11 are included as SYSTEM (imported targets).
target_link_libraries(rlfd_python PRIVATE rlfd::rlfd rlfd_speed rlfd_warnings)
set_target_properties(rlfd_python PROPERTIES OUTPUT_NAME _rlfd LIBRARY_OUTPUT_DIRECTORY ${rlfd_python_package_dir})

set(rlfd_python_sources rlfd/__init__.py rlfd/__init__.pyi rlfd/py.typed)
foreach(file ${rlfd_python_sources})
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/${file} ${CMAKE_CURRENT_BINARY_DIR}/${file} COPYONLY)
endforeach()

# Where `cmake --install` puts the package: the interpreter's platform site-packages relative to its prefix
# (Debian's python3: lib/python3.11/dist-packages under /usr/local).
if(NOT DEFINED RLFD_PYTHON_INSTALL_DIR)
  execute_process(
    COMMAND ${PYTHON_EXECUTABLE} -c
            "import os, sys, sysconfig; p = sysconfig.get_path('platlib'); b = '/usr/local' if p.startswith('/usr/local/') else sys.prefix; print(os.path.relpath(p, b))"
    OUTPUT_VARIABLE rlfd_python_site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rlfd_python_site_result)
  if(NOT rlfd_python_site_result EQUAL 0 OR rlfd_python_site STREQUAL "")
    set(rlfd_python_site lib/python3/dist-packages)
  endif()
  set(RLFD_PYTHON_INSTALL_DIR "${rlfd_python_site}" CACHE PATH "Install folder of the Python package rlfd, relative to the prefix")
endif()
# OPTIONAL: an install without a build (the header-only library alone, as tests/consumer does) skips the module.
install(TARGETS rlfd_python LIBRARY DESTINATION ${RLFD_PYTHON_INSTALL_DIR}/rlfd OPTIONAL)
install(FILES ${rlfd_python_sources} DESTINATION ${RLFD_PYTHON_INSTALL_DIR}/rlfd)
