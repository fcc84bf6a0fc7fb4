// The library's model files (io/model_io.hpp): save and load GMMs and TP-GMMs, bit-identical round trips.
#include "bindings.hpp"
#include "convert.hpp"

#include "rlfd/io/model_io.hpp"

#include <pybind11/stl.h>

#include <fstream>
#include <string>
#include <vector>

namespace rlfd_python {
namespace {

using Gmm = rlfd::GaussianMixture<double>;
using TpGmm = rlfd::TaskParameterizedGmm<double>;

rlfd::ModelSettings settings_arg(const py::object& columns, const std::vector<int>& input_dims,
                                 const py::object& input_range, const std::string& layout, double regularization,
                                 int dim, const char* fn) {
  rlfd::ModelSettings s;
  if (!columns.is_none()) {
    s.columns = py::cast<std::vector<std::string>>(columns);
    if (static_cast<int>(s.columns.size()) != dim) {
      bad_argument(fn, "columns",
                   "must name the " + std::to_string(dim) + " dimensions, got " + std::to_string(s.columns.size()));
    }
    for (const auto& c : s.columns)
      if (c.empty() || c.find_first_of(" \t\r\n#") != std::string::npos) {
        bad_argument(fn, "columns", "'" + c + "' is not a name (no blanks or '#')");
      }
  }
  for (int d : input_dims)
    if (d < 0 || d >= dim)
      bad_argument(fn, "input_dims",
                   std::to_string(d) + " is not a dimension of the " + std::to_string(dim) + "-D model");
  s.input_dims = input_dims;
  if (!input_range.is_none()) {
    const Eigen::MatrixXd r =
        matrix_arg(input_range, fn, "input_range", static_cast<Eigen::Index>(input_dims.size()), 2);
    for (Eigen::Index i = 0; i < r.rows(); ++i) {
      if (!(r(i, 0) <= r(i, 1)))
        bad_argument(fn, "input_range", "row " + std::to_string(i) + " must be (min, max) with min <= max");
      s.input_min.push_back(r(i, 0));
      s.input_max.push_back(r(i, 1));
    }
  }
  if (layout == "none") {
    s.frame_layout = rlfd::FrameLayout::kNone;
  } else if (layout == "affine") {
    s.frame_layout = rlfd::FrameLayout::kAffine;
  } else if (layout == "pose") {
    s.frame_layout = rlfd::FrameLayout::kPose;
  } else {
    bad_argument(fn, "frame_layout", "must be 'none', 'affine' or 'pose', got '" + layout + "'");
  }
  if (!(regularization >= 0) || !std::isfinite(regularization))
    bad_argument(fn, "regularization", "must be finite and >= 0");
  s.regularization = regularization;
  return s;
}

py::dict settings_out(const rlfd::ModelSettings& s) {
  py::dict d;
  d["columns"] = s.columns;
  d["input_dims"] = s.input_dims;
  py::list range;
  for (std::size_t i = 0; i < s.input_min.size() && i < s.input_max.size(); ++i)
    range.append(py::make_tuple(s.input_min[i], s.input_max[i]));
  d["input_range"] = range;
  d["frame_layout"] = rlfd::detail::frame_layout_name(s.frame_layout);
  d["regularization"] = s.regularization;
  return d;
}

}  // namespace

void bind_io(py::module_& m) {
  m.def(
      "save_model",
      [](const std::string& path, const py::object& model, const py::object& columns,
         const std::vector<int>& input_dims, const py::object& input_range, const py::object& layout, double reg) {
        const char* fn = "save_model";
        rlfd::ModelFile file;
        if (py::isinstance<Gmm>(model)) {
          const Gmm g = py::cast<Gmm>(model);
          const std::string l = layout.is_none() ? "none" : py::cast<std::string>(layout);
          file = rlfd::to_model_file(g, settings_arg(columns, input_dims, input_range, l, reg, g.dim(), fn));
        } else if (py::isinstance<TpGmm>(model)) {
          const TpGmm g = py::cast<TpGmm>(model);
          const std::string l = layout.is_none() ? "affine" : py::cast<std::string>(layout);
          file = rlfd::to_model_file(g, settings_arg(columns, input_dims, input_range, l, reg, g.dim(), fn));
        } else {
          bad_argument(fn, "model", "must be a GaussianMixture or a TaskParameterizedGmm");
        }
        const std::string text = rlfd::format_model(file);
        py::gil_scoped_release release;
        rlfd::write_file_atomically(path, text);
      },
      py::arg("path"), py::arg("model"), py::kw_only(), py::arg("columns") = py::none(),
      py::arg("input_dims") = std::vector<int>{0}, py::arg("input_range") = py::none(),
      py::arg("frame_layout") = py::none(), py::arg("regularization") = 0.0,
      "Writes a GaussianMixture or TaskParameterizedGmm to the library's text model file (format version 1; numbers "
      "in shortest exact form, so a load gives the same bits), atomically. columns: names of the D dimensions; "
      "input_dims: the GMR inputs (default [0], time); input_range: (min, max) per input; frame_layout: 'none', "
      "'affine' or 'pose' (how a TP-GMM's frames are given; default 'none' for a GMM, 'affine' for a TP-GMM); "
      "regularization: the EM regularisation, for the record. Raises OSError (RuntimeError) when the file cannot be "
      "written.");

  m.def(
      "load_model",
      [](const std::string& path, bool return_settings) -> py::object {
        rlfd::ModelFile file;
        {
          std::ifstream probe(path);
          if (!probe) {
            PyErr_SetString(PyExc_FileNotFoundError, (path + ": cannot open the model file for reading").c_str());
            throw py::error_already_set();
          }
        }
        try {
          py::gil_scoped_release release;
          file = rlfd::load_model(path);
        } catch (const std::runtime_error& e) {
          throw std::invalid_argument(e.what());
        }
        py::object model;
        if (file.type == "gmm") {
          model = py::cast(rlfd::gmm_from_model_file(file, path));
        } else {
          model = py::cast(rlfd::tpgmm_from_model_file(file, path));
        }
        if (!return_settings) return model;
        return py::make_tuple(model, settings_out(file.settings));
      },
      py::arg("path"), py::kw_only(), py::arg("return_settings") = false,
      "Reads and validates a model file: a GaussianMixture (type gmm) or a TaskParameterizedGmm (type tpgmm); with "
      "return_settings also a dict of columns, input_dims, input_range, frame_layout, regularization. A malformed "
      "file raises ValueError naming the file and line; a missing one FileNotFoundError.");
}

}  // namespace rlfd_python
