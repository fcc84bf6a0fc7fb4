#pragma once
// The parts of the module `rlfd._rlfd`, one translation unit each (they compile in parallel).
#include <pybind11/pybind11.h>

#include "rlfd/core/task_frame.hpp"

#include <vector>

namespace rlfd_python {

void bind_learn(pybind11::module_& m);
void bind_dtw(pybind11::module_& m);
void bind_robot(pybind11::module_& m);
void bind_control(pybind11::module_& m);
void bind_io(pybind11::module_& m);

/// A Python list of TaskFrame objects or (A, b) pairs as task frames (ValueError naming `name`).
std::vector<rlfd::TaskFrame<double>> frames_from_python(const pybind11::handle& obj, const char* fn, const char* name);

}  // namespace rlfd_python
