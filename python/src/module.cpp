// The compiled part of the Python package `rlfd` (python/rlfd/__init__.py re-exports it).
#include "bindings.hpp"

#include "rlfd/version.hpp"

#include <string>

PYBIND11_MODULE(_rlfd, m) {
  m.doc() =
      "rlfd: reactive learning from demonstration. NumPy arrays in and out with one sample per row; bad input "
      "raises ValueError naming the argument; fits, DTW and simulations release the GIL.";
  m.attr("__version__") = std::to_string(RLFD_VERSION_MAJOR) + "." + std::to_string(RLFD_VERSION_MINOR) + "." +
                          std::to_string(RLFD_VERSION_PATCH);
  rlfd_python::bind_learn(m);
  rlfd_python::bind_dtw(m);
  rlfd_python::bind_robot(m);
  rlfd_python::bind_control(m);
  rlfd_python::bind_io(m);
}
