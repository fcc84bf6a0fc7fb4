#pragma once
// NumPy <-> Eigen at the boundary of the Python module, and the checks every argument goes through.
// Python arrays hold one sample per row (N x D, C order); the library keeps one sample per column
// (D x N, column-major). A C-ordered N x D float64 array has exactly the bytes of a column-major
// D x N matrix, so each conversion is one copy. Every bad argument raises ValueError naming the
// function and the argument: wrong type or dtype, wrong shape, non-contiguous memory, NaN or inf.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

namespace rlfd_python {

namespace py = pybind11;

/// Raised as ValueError by pybind11 (std::invalid_argument is translated to ValueError).
[[noreturn]] inline void bad_argument(const char* fn, const char* name, const std::string& what) {
  throw std::invalid_argument(std::string(fn) + ": " + name + " " + what);
}

/// The shape of an array as "(a, b, c)".
inline std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) {
    if (i > 0) s += ", ";
    s += std::to_string(a.shape(i));
  }
  if (a.ndim() == 1) s += ",";
  return s + ")";
}

/// The float64 array behind `obj`: an ndarray must already be float64 and C-contiguous (nothing is
/// copied or cast silently); a list, tuple or Python number is converted with numpy.asarray(float64).
inline py::array as_float_array(const py::handle& obj, const char* fn, const char* name) {
  if (py::isinstance<py::array>(obj)) {
    py::array a = py::reinterpret_borrow<py::array>(obj);
    if (!py::isinstance<py::array_t<double>>(obj)) {
      bad_argument(fn, name, "must be a float64 array, got dtype " + std::string(py::str(a.dtype())));
    }
    if (!(a.flags() & py::array::c_style)) {
      bad_argument(fn, name,
                   "must be C-contiguous, got a strided view (numpy.ascontiguousarray makes a C-contiguous copy)");
    }
    return a;
  }
  if (obj.is_none()) bad_argument(fn, name, "must be an array of numbers, got None");
  if (py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj)) {
    bad_argument(fn, name, "must be an array of numbers, got a string");
  }
  try {
    py::module_ np = py::module_::import("numpy");
    return np.attr("asarray")(obj, py::arg("dtype") = "float64", py::arg("order") = "C");
  } catch (py::error_already_set& e) {
    const std::string what = e.what();
    bad_argument(fn, name, "is not an array of numbers (" + what.substr(0, what.find('\n')) + ")");
  }
}

/// Position of the first NaN or infinity among n values, or -1.
inline py::ssize_t first_non_finite(const double* p, py::ssize_t n) {
  for (py::ssize_t i = 0; i < n; ++i)
    if (!std::isfinite(p[i])) return i;
  return -1;
}

/// Refuses a NaN or an infinity, naming its index (row, column) in the array.
inline void require_finite(const py::array& a, const char* fn, const char* name) {
  const py::ssize_t bad = first_non_finite(static_cast<const double*>(a.data()), a.size());
  if (bad < 0) return;
  std::string at;
  py::ssize_t rest = bad;
  std::vector<py::ssize_t> idx(static_cast<std::size_t>(a.ndim()));
  for (py::ssize_t d = a.ndim() - 1; d >= 0; --d) {
    idx[static_cast<std::size_t>(d)] = rest % a.shape(d);
    rest /= a.shape(d);
  }
  for (std::size_t d = 0; d < idx.size(); ++d) at += (d ? ", " : "") + std::to_string(idx[d]);
  const double v = static_cast<const double*>(a.data())[bad];
  bad_argument(fn, name, "has " + std::string(std::isnan(v) ? "a NaN" : "an infinity") + " at [" + at + "]");
}

/// A (N, D) array of samples (one per row) as the library's D x N matrix. `cols` = required D (or -1);
/// at least `min_rows` samples.
inline Eigen::MatrixXd samples_arg(const py::handle& obj, const char* fn, const char* name, Eigen::Index cols = -1,
                                   Eigen::Index min_rows = 1, bool finite = true) {
  const py::array a = as_float_array(obj, fn, name);
  if (a.ndim() != 2) {
    bad_argument(fn, name, "must be 2-D (n_samples, n_dims), got shape " + shape_text(a));
  }
  if (cols >= 0 && a.shape(1) != cols) {
    bad_argument(fn, name, "must have " + std::to_string(cols) + " columns, got shape " + shape_text(a));
  }
  if (a.shape(1) < 1) bad_argument(fn, name, "has no columns (shape " + shape_text(a) + ")");
  if (a.shape(0) < min_rows) {
    bad_argument(fn, name, "needs at least " + std::to_string(min_rows) + " rows, got shape " + shape_text(a));
  }
  if (finite) require_finite(a, fn, name);
  Eigen::MatrixXd m(a.shape(1), a.shape(0));
  if (m.size() > 0) std::memcpy(m.data(), a.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
  return m;
}

/// A square or rectangular matrix given as a (rows, cols) array (row-major in Python, as written).
inline Eigen::MatrixXd matrix_arg(const py::handle& obj, const char* fn, const char* name, Eigen::Index rows = -1,
                                  Eigen::Index cols = -1) {
  const py::array a = as_float_array(obj, fn, name);
  if (a.ndim() != 2 || (rows >= 0 && a.shape(0) != rows) || (cols >= 0 && a.shape(1) != cols)) {
    const std::string want =
        rows >= 0 && cols >= 0 ? "(" + std::to_string(rows) + ", " + std::to_string(cols) + ")" : std::string("2-D");
    bad_argument(fn, name, "must have shape " + want + ", got shape " + shape_text(a));
  }
  require_finite(a, fn, name);
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(a.shape(0), a.shape(1));
  if (m.size() > 0) std::memcpy(m.data(), a.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
  return m;
}

/// A vector of `size` numbers (or any size when -1); a Python number counts as a vector of one.
inline Eigen::VectorXd vector_arg(const py::handle& obj, const char* fn, const char* name, Eigen::Index size = -1,
                                  bool finite = true) {
  const py::array a = as_float_array(obj, fn, name);
  if (a.ndim() > 1 || (size >= 0 && a.size() != size)) {
    bad_argument(fn, name,
                 "must be a vector of " + (size >= 0 ? std::to_string(size) : std::string("n")) +
                     " numbers, got shape " + shape_text(a));
  }
  if (finite) require_finite(a, fn, name);
  Eigen::VectorXd v(a.size());
  if (v.size() > 0) std::memcpy(v.data(), a.data(), static_cast<std::size_t>(v.size()) * sizeof(double));
  return v;
}

/// A finite number.
inline double number_arg(double v, const char* fn, const char* name) {
  if (!std::isfinite(v)) bad_argument(fn, name, "must be a finite number, got " + std::to_string(v));
  return v;
}

/// A list of (N, D) arrays (demonstrations, frame data) as D x N matrices.
inline std::vector<Eigen::MatrixXd> sample_list_arg(const py::handle& obj, const char* fn, const char* name,
                                                    Eigen::Index cols = -1, std::size_t min_count = 1) {
  if (py::isinstance<py::array>(obj) || py::isinstance<py::str>(obj) || !py::isinstance<py::sequence>(obj)) {
    bad_argument(fn, name, "must be a list of 2-D arrays (one per demonstration or frame)");
  }
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
  if (seq.size() < min_count) {
    bad_argument(fn, name,
                 "needs at least " + std::to_string(min_count) + " arrays, got " + std::to_string(seq.size()));
  }
  std::vector<Eigen::MatrixXd> out;
  out.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    out.push_back(samples_arg(seq[i], fn, item.c_str(), cols));
  }
  return out;
}

/// The D x N matrix as an (N, D) array (one copy).
inline py::array_t<double> samples_out(const Eigen::MatrixXd& m) {
  py::array_t<double> a({m.cols(), m.rows()});
  if (m.size() > 0) std::memcpy(a.mutable_data(), m.data(), static_cast<std::size_t>(m.size()) * sizeof(double));
  return a;
}

/// A matrix as a (rows, cols) array, row-major as written.
template <typename Derived>
py::array_t<double> matrix_out(const Eigen::MatrixBase<Derived>& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto r = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < r.shape(0); ++i)
    for (py::ssize_t j = 0; j < r.shape(1); ++j) r(i, j) = static_cast<double>(m(i, j));
  return a;
}

/// A vector as a 1-D array.
template <typename Derived>
py::array_t<double> vector_out(const Eigen::MatrixBase<Derived>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  double* p = a.mutable_data();
  for (Eigen::Index i = 0; i < v.size(); ++i) p[i] = static_cast<double>(v(i));
  return a;
}

/// A std::vector of numbers as a 1-D array.
template <typename T>
py::array_t<T> list_out(const std::vector<T>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  if (!v.empty()) std::memcpy(a.mutable_data(), v.data(), v.size() * sizeof(T));
  return a;
}

}  // namespace rlfd_python
