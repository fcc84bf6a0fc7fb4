// The learning part of the module: mixtures, task frames, EM (GMM, TP-GMM), BIC, GMR and TP-GMR.
#include "bindings.hpp"
#include "convert.hpp"

#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <pybind11/stl.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace rlfd_python {
namespace {

using Gmm = rlfd::GaussianMixture<double>;
using TpGmm = rlfd::TaskParameterizedGmm<double>;
using Frame = rlfd::TaskFrame<double>;

/// A float64 array of exactly `ndim` dimensions, finite.
py::array tensor_arg(const py::handle& obj, const char* fn, const char* name, py::ssize_t ndim, const char* layout) {
  py::array a = as_float_array(obj, fn, name);
  if (a.ndim() != ndim)
    bad_argument(fn, name, std::string("must have shape ") + layout + ", got shape " + shape_text(a));
  require_finite(a, fn, name);
  return a;
}

Gmm make_gmm(const py::handle& priors, const py::handle& means, const py::handle& covariances) {
  const char* fn = "GaussianMixture";
  const Eigen::VectorXd pi = vector_arg(priors, fn, "priors");
  const py::array mu = tensor_arg(means, fn, "means", 2, "(n_components, n_dims)");
  const py::array sigma = tensor_arg(covariances, fn, "covariances", 3, "(n_components, n_dims, n_dims)");
  const py::ssize_t k = pi.size(), d = mu.shape(1);
  if (k < 1) bad_argument(fn, "priors", "is empty: a mixture needs at least one component");
  if (mu.shape(0) != k)
    bad_argument(fn, "means", "must have " + std::to_string(k) + " rows (one per prior), got shape " + shape_text(mu));
  if (sigma.shape(0) != k || sigma.shape(1) != d || sigma.shape(2) != d) {
    bad_argument(fn, "covariances",
                 "must have shape (" + std::to_string(k) + ", " + std::to_string(d) + ", " + std::to_string(d) +
                     "), got shape " + shape_text(sigma));
  }
  Gmm g(static_cast<int>(k), static_cast<int>(d));
  g.priors = pi;
  const double* m = static_cast<const double*>(mu.data());
  const double* s = static_cast<const double*>(sigma.data());
  for (py::ssize_t i = 0; i < k; ++i) {
    auto& mean = g.means[static_cast<std::size_t>(i)];
    auto& cov = g.covariances[static_cast<std::size_t>(i)];
    for (py::ssize_t r = 0; r < d; ++r) {
      mean(r) = m[i * d + r];
      for (py::ssize_t c = 0; c < d; ++c) cov(r, c) = s[(i * d + r) * d + c];
    }
  }
  g.validate("GaussianMixture");
  return g;
}

TpGmm make_tpgmm(const py::handle& priors, const py::handle& means, const py::handle& covariances) {
  const char* fn = "TaskParameterizedGmm";
  const Eigen::VectorXd pi = vector_arg(priors, fn, "priors");
  const py::array mu = tensor_arg(means, fn, "means", 3, "(n_components, n_frames, n_dims)");
  const py::array sigma = tensor_arg(covariances, fn, "covariances", 4, "(n_components, n_frames, n_dims, n_dims)");
  const py::ssize_t k = pi.size(), p = mu.shape(1), d = mu.shape(2);
  if (k < 1) bad_argument(fn, "priors", "is empty: a mixture needs at least one component");
  if (mu.shape(0) != k || p < 1 || d < 1) {
    bad_argument(
        fn, "means",
        "must have shape (" + std::to_string(k) + ", n_frames >= 1, n_dims >= 1), got shape " + shape_text(mu));
  }
  if (sigma.shape(0) != k || sigma.shape(1) != p || sigma.shape(2) != d || sigma.shape(3) != d) {
    bad_argument(fn, "covariances",
                 "must have shape (" + std::to_string(k) + ", " + std::to_string(p) + ", " + std::to_string(d) + ", " +
                     std::to_string(d) + "), got shape " + shape_text(sigma));
  }
  TpGmm g(static_cast<int>(k), static_cast<int>(p), static_cast<int>(d));
  g.priors = pi;
  const double* m = static_cast<const double*>(mu.data());
  const double* s = static_cast<const double*>(sigma.data());
  for (py::ssize_t i = 0; i < k; ++i)
    for (py::ssize_t f = 0; f < p; ++f) {
      auto& mean = g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)];
      auto& cov = g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)];
      for (py::ssize_t r = 0; r < d; ++r) {
        mean(r) = m[(i * p + f) * d + r];
        for (py::ssize_t c = 0; c < d; ++c) cov(r, c) = s[((i * p + f) * d + r) * d + c];
      }
    }
  g.validate("TaskParameterizedGmm");
  return g;
}

py::array_t<double> gmm_means(const Gmm& g) {
  const py::ssize_t k = g.num_components(), d = g.dim();
  py::array_t<double> a({k, d});
  double* out = a.mutable_data();
  for (py::ssize_t i = 0; i < k; ++i)
    for (py::ssize_t r = 0; r < d; ++r) out[i * d + r] = g.means[static_cast<std::size_t>(i)](r);
  return a;
}

py::array_t<double> gmm_covariances(const Gmm& g) {
  const py::ssize_t k = g.num_components(), d = g.dim();
  py::array_t<double> a({k, d, d});
  double* out = a.mutable_data();
  for (py::ssize_t i = 0; i < k; ++i)
    for (py::ssize_t r = 0; r < d; ++r)
      for (py::ssize_t c = 0; c < d; ++c) out[(i * d + r) * d + c] = g.covariances[static_cast<std::size_t>(i)](r, c);
  return a;
}

py::array_t<double> tpgmm_means(const TpGmm& g) {
  const py::ssize_t k = g.num_components(), p = g.num_frames(), d = g.dim();
  py::array_t<double> a({k, p, d});
  double* out = a.mutable_data();
  for (py::ssize_t i = 0; i < k; ++i)
    for (py::ssize_t f = 0; f < p; ++f)
      for (py::ssize_t r = 0; r < d; ++r)
        out[(i * p + f) * d + r] = g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)](r);
  return a;
}

py::array_t<double> tpgmm_covariances(const TpGmm& g) {
  const py::ssize_t k = g.num_components(), p = g.num_frames(), d = g.dim();
  py::array_t<double> a({k, p, d, d});
  double* out = a.mutable_data();
  for (py::ssize_t i = 0; i < k; ++i)
    for (py::ssize_t f = 0; f < p; ++f)
      for (py::ssize_t r = 0; r < d; ++r)
        for (py::ssize_t c = 0; c < d; ++c)
          out[((i * p + f) * d + r) * d + c] =
              g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)](r, c);
  return a;
}

/// EM settings from the keyword arguments shared by every fit.
struct EmKwargs {
  py::object init;
  py::int_ seed;
  double regularization, tolerance;
  int min_iterations, max_iterations, kmeans_restarts, time_column;
  double init_regularization;
};

#define RLFD_EM_ARGS                                                                                          \
  py::kw_only(), py::arg("init") = "kmeans", py::arg("seed") = 1, py::arg("regularization") = 1e-6,           \
                 py::arg("tolerance") = 1e-4, py::arg("min_iterations") = 5, py::arg("max_iterations") = 200, \
                 py::arg("kmeans_restarts") = 3, py::arg("time_column") = 0, py::arg("init_regularization") = 1e-6

rlfd::EmOptions<double> em_options(const EmKwargs& a, const char* fn, bool allow_given) {
  rlfd::EmOptions<double> o;
  if (py::isinstance<py::str>(a.init)) {
    const std::string s = py::cast<std::string>(a.init);
    if (s == "kmeans") {
      o.init = rlfd::EmInit::kKmeans;
    } else if (s == "time_bins") {
      o.init = rlfd::EmInit::kTimeBins;
    } else if (s == "time_bins_pbdlib") {
      o.init = rlfd::EmInit::kTimeBinsPbdlib;
    } else {
      bad_argument(fn, "init",
                   "must be 'kmeans', 'time_bins', 'time_bins_pbdlib'" +
                       std::string(allow_given ? " or an initial model" : "") + ", got '" + s + "'");
    }
  } else if (allow_given) {
    o.init = rlfd::EmInit::kGiven;
  } else {
    bad_argument(fn, "init",
                 "must be 'kmeans', 'time_bins' or 'time_bins_pbdlib' (a sweep over K cannot start from one model)");
  }
  const py::object neg = a.seed.attr("__lt__")(0);
  if (py::cast<bool>(neg) || py::cast<bool>(a.seed.attr("__ge__")(py::int_(1).attr("__lshift__")(64)))) {
    bad_argument(fn, "seed",
                 "must be in [0, 2**64), got " + py::cast<std::string>(py::handle(a.seed).attr("__repr__")()));
  }
  o.seed = py::cast<std::uint64_t>(a.seed);
  if (!(a.regularization >= 0) || !std::isfinite(a.regularization))
    bad_argument(fn, "regularization", "must be finite and >= 0");
  if (!(a.init_regularization >= 0) || !std::isfinite(a.init_regularization)) {
    bad_argument(fn, "init_regularization", "must be finite and >= 0");
  }
  if (!(a.tolerance >= 0) || !std::isfinite(a.tolerance)) bad_argument(fn, "tolerance", "must be finite and >= 0");
  if (a.max_iterations < 1) bad_argument(fn, "max_iterations", "must be >= 1, got " + std::to_string(a.max_iterations));
  if (a.min_iterations < 0 || a.min_iterations > a.max_iterations) {
    bad_argument(fn, "min_iterations", "must be in [0, max_iterations], got " + std::to_string(a.min_iterations));
  }
  if (a.kmeans_restarts < 1)
    bad_argument(fn, "kmeans_restarts", "must be >= 1, got " + std::to_string(a.kmeans_restarts));
  if (a.time_column < 0) bad_argument(fn, "time_column", "must be >= 0, got " + std::to_string(a.time_column));
  o.regularization = a.regularization;
  o.init_regularization = a.init_regularization;
  o.tolerance = a.tolerance;
  o.min_iterations = a.min_iterations;
  o.max_iterations = a.max_iterations;
  o.kmeans_restarts = a.kmeans_restarts;
  o.time_row = a.time_column;
  return o;
}

void check_components(int k, Eigen::Index n, const char* fn, const char* name) {
  if (k < 1) bad_argument(fn, name, "must be >= 1, got " + std::to_string(k));
  if (k > n) {
    bad_argument(fn, name, "(" + std::to_string(k) + ") exceeds the number of samples (" + std::to_string(n) + ")");
  }
}

void check_time_column(const rlfd::EmOptions<double>& o, Eigen::Index dims, const char* fn) {
  if ((o.init == rlfd::EmInit::kTimeBins || o.init == rlfd::EmInit::kTimeBinsPbdlib) && o.time_row >= dims) {
    bad_argument(
        fn, "time_column",
        "(" + std::to_string(o.time_row) + ") is not a column of the data (" + std::to_string(dims) + " columns)");
  }
}

rlfd::GmmFit<double> fit_gmm_py(const py::handle& x_obj, const py::object& k_obj, const EmKwargs& kw) {
  const char* fn = "fit_gmm";
  const Eigen::MatrixXd x = samples_arg(x_obj, fn, "X");
  rlfd::EmOptions<double> o = em_options(kw, fn, true);
  check_time_column(o, x.rows(), fn);
  int k = 0;
  if (o.init == rlfd::EmInit::kGiven) {
    if (!py::isinstance<Gmm>(kw.init)) bad_argument(fn, "init", "must be a string or a GaussianMixture");
    o.initial_model = py::cast<Gmm>(kw.init);
    k = o.initial_model.num_components();
    if (o.initial_model.dim() != x.rows()) {
      bad_argument(fn, "init",
                   "has dimension " + std::to_string(o.initial_model.dim()) + ", X has " + std::to_string(x.rows()) +
                       " columns");
    }
    if (!k_obj.is_none() && py::cast<int>(k_obj) != k) {
      bad_argument(fn, "n_components",
                   "(" + std::string(py::str(k_obj)) + ") differs from the initial model's " + std::to_string(k));
    }
  } else {
    if (k_obj.is_none()) bad_argument(fn, "n_components", "is needed unless init is a GaussianMixture");
    k = py::cast<int>(k_obj);
  }
  check_components(k, x.cols(), fn, "n_components");
  py::gil_scoped_release release;
  return rlfd::fit_gmm(x, k, o);
}

rlfd::TpgmmFit<double> fit_tpgmm_py(const py::handle& data_obj, const py::object& k_obj, const EmKwargs& kw) {
  const char* fn = "fit_tpgmm";
  const std::vector<Eigen::MatrixXd> data = sample_list_arg(data_obj, fn, "frame_data");
  for (std::size_t p = 1; p < data.size(); ++p)
    if (data[p].rows() != data[0].rows() || data[p].cols() != data[0].cols()) {
      bad_argument(fn, ("frame_data[" + std::to_string(p) + "]").c_str(),
                   "has shape (" + std::to_string(data[p].cols()) + ", " + std::to_string(data[p].rows()) +
                       "), frame_data[0] (" + std::to_string(data[0].cols()) + ", " + std::to_string(data[0].rows()) +
                       ")");
    }
  const rlfd::EmOptions<double> o = em_options(kw, fn, true);
  check_time_column(o, data[0].rows(), fn);
  if (o.init == rlfd::EmInit::kGiven) {
    if (!py::isinstance<TpGmm>(kw.init)) bad_argument(fn, "init", "must be a string or a TaskParameterizedGmm");
    const TpGmm initial = py::cast<TpGmm>(kw.init);
    if (initial.num_frames() != static_cast<int>(data.size()) || initial.dim() != data[0].rows()) {
      bad_argument(fn, "init",
                   "has " + std::to_string(initial.num_frames()) + " frames of dimension " +
                       std::to_string(initial.dim()) + ", frame_data " + std::to_string(data.size()) + " of " +
                       std::to_string(data[0].rows()));
    }
    if (!k_obj.is_none() && py::cast<int>(k_obj) != initial.num_components()) {
      bad_argument(fn, "n_components", "differs from the initial model's " + std::to_string(initial.num_components()));
    }
    check_components(initial.num_components(), data[0].cols(), fn, "n_components");
    py::gil_scoped_release release;
    return rlfd::fit_tpgmm(data, initial, o);
  }
  if (k_obj.is_none()) bad_argument(fn, "n_components", "is needed unless init is a TaskParameterizedGmm");
  const int k = py::cast<int>(k_obj);
  check_components(k, data[0].cols(), fn, "n_components");
  py::gil_scoped_release release;
  return rlfd::fit_tpgmm(data, k, o);
}

void check_range(int k_min, int k_max, Eigen::Index n, const char* fn) {
  if (k_min < 1) bad_argument(fn, "k_min", "must be >= 1, got " + std::to_string(k_min));
  if (k_max < k_min)
    bad_argument(fn, "k_max", "must be >= k_min (" + std::to_string(k_min) + "), got " + std::to_string(k_max));
  if (k_max > n) {
    bad_argument(fn, "k_max",
                 "(" + std::to_string(k_max) + ") exceeds the number of samples (" + std::to_string(n) + ")");
  }
}

py::list status_list(const std::vector<rlfd::EmStatus>& s) {
  py::list out;
  for (const auto v : s) out.append(rlfd::to_string(v));
  return out;
}

template <typename Selection>
void bind_curve(py::class_<Selection>& c) {
  c.def_property_readonly(
       "best_n_components", [](const Selection& s) { return s.curve.best_num_components; },
       "K of the lowest BIC among the fits that are not degenerate.")
      .def_property_readonly(
          "best_index", [](const Selection& s) { return s.curve.best_index; }, "Index of that K in the curve's arrays.")
      .def_property_readonly(
          "n_components", [](const Selection& s) { return list_out(s.curve.num_components); },
          "The K values swept, in order.")
      .def_property_readonly(
          "log_likelihood", [](const Selection& s) { return list_out(s.curve.log_likelihood); },
          "Total log-likelihood of each fit.")
      .def_property_readonly(
          "n_parameters", [](const Selection& s) { return list_out(s.curve.num_parameters); },
          "Free parameters of each fit, (K-1) + K*P*(D + D(D+1)/2).")
      .def_property_readonly(
          "bic", [](const Selection& s) { return list_out(s.curve.bic); },
          "BIC = -2 LL + n_parameters ln N of each fit.")
      .def_property_readonly(
          "status", [](const Selection& s) { return status_list(s.curve.status); }, "EM status of each fit.")
      .def_property_readonly(
          "iterations", [](const Selection& s) { return list_out(s.curve.iterations); }, "EM iterations of each fit.");
}

template <typename Fit>
void bind_fit(py::class_<Fit>& c) {
  c.def_property_readonly(
       "status", [](const Fit& f) { return std::string(rlfd::to_string(f.result.status)); },
       "'converged', 'max_iterations' or 'degenerate' (the last valid model is kept).")
      .def_property_readonly(
          "iterations", [](const Fit& f) { return f.result.iterations; }, "M-steps performed.")
      .def_property_readonly(
          "log_likelihood", [](const Fit& f) { return f.result.log_likelihood; },
          "Total log-likelihood of the returned model, sum over samples of ln p(x).")
      .def_property_readonly(
          "avg_log_likelihood", [](const Fit& f) { return f.result.average_log_likelihood; },
          "log_likelihood divided by the number of samples.")
      .def_property_readonly(
          "log_likelihood_history", [](const Fit& f) { return list_out(f.result.log_likelihood_history); },
          "Average log-likelihood of the parameters before each M-step.")
      .def_property_readonly(
          "message", [](const Fit& f) { return f.result.message; },
          "What went wrong when status is 'degenerate' (else empty).");
}

/// A list of frames: TaskFrame objects or (A, b) pairs.
std::vector<Frame> frame_list_arg(const py::handle& obj, const char* fn, const char* name) {
  if (!py::isinstance<py::sequence>(obj) || py::isinstance<py::str>(obj) || py::isinstance<py::array>(obj)) {
    bad_argument(fn, name, "must be a list of TaskFrame (or (A, b) pairs)");
  }
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
  std::vector<Frame> out;
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = std::string(name) + "[" + std::to_string(i) + "]";
    const py::object f = seq[i];
    if (py::isinstance<Frame>(f)) {
      out.push_back(py::cast<Frame>(f));
    } else if (py::isinstance<py::sequence>(f) && py::len(f) == 2) {
      const py::sequence ab = py::reinterpret_borrow<py::sequence>(f);
      const Eigen::MatrixXd a = matrix_arg(ab[0], fn, (item + " A").c_str());
      const Eigen::VectorXd b = vector_arg(ab[1], fn, (item + " b").c_str());
      try {
        out.emplace_back(a, b);
      } catch (const std::invalid_argument& e) {
        bad_argument(fn, item.c_str(), std::string("is not a valid frame: ") + e.what());
      }
    } else {
      bad_argument(fn, item.c_str(), "must be a TaskFrame or an (A, b) pair");
    }
  }
  return out;
}

/// The frames for a TP-GMM: one per model frame, each of the model's dimension.
std::vector<Frame> model_frames_arg(const py::handle& obj, int frames, int dim, const char* fn, const char* name) {
  std::vector<Frame> f = frame_list_arg(obj, fn, name);
  if (static_cast<int>(f.size()) != frames) {
    bad_argument(fn, name, "has " + std::to_string(f.size()) + " frames, the model " + std::to_string(frames));
  }
  for (std::size_t p = 0; p < f.size(); ++p)
    if (f[p].dim() != dim) {
      bad_argument(fn, (std::string(name) + "[" + std::to_string(p) + "]").c_str(),
                   "has dimension " + std::to_string(f[p].dim()) + ", the model " + std::to_string(dim));
    }
  return f;
}

std::vector<int> dims_arg(const std::vector<int>& v, int dim, const char* fn, const char* name) {
  if (v.empty()) bad_argument(fn, name, "is empty");
  for (int d : v)
    if (d < 0 || d >= dim)
      bad_argument(fn, name,
                   "has " + std::to_string(d) + ", not a dimension of the " + std::to_string(dim) + "-D model");
  return v;
}

/// Inputs for predict: a single point (a number, or a vector of n_in) or many (an (n, n_in) array, or a
/// vector of n numbers when n_in is 1). Returns the inputs as n_in x n and whether it was a single point.
std::pair<Eigen::MatrixXd, bool> predict_inputs(const py::handle& obj, int n_in, const char* fn) {
  const py::array a = as_float_array(obj, fn, "x");
  Eigen::MatrixXd x;
  bool single = false;
  if (a.ndim() == 0 || (a.ndim() == 1 && n_in > 1)) {
    if (a.size() != n_in)
      bad_argument(fn, "x", "must have " + std::to_string(n_in) + " input values, got shape " + shape_text(a));
    single = true;
    x.resize(n_in, 1);
  } else if (a.ndim() == 1) {
    x.resize(1, a.shape(0));
  } else if (a.ndim() == 2 && a.shape(1) == n_in) {
    x.resize(n_in, a.shape(0));
  } else {
    bad_argument(fn, "x",
                 "must be one input (" + std::to_string(n_in) + " numbers) or an (n, " + std::to_string(n_in) +
                     ") array, got shape " + shape_text(a));
  }
  if (x.size() > 0) std::memcpy(x.data(), a.data(), static_cast<std::size_t>(x.size()) * sizeof(double));
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (!std::isfinite(x.data()[i])) bad_argument(fn, "x", "has a NaN or an infinity at position " + std::to_string(i));
  return {x, single};
}

/// GMR at every column of x with `predict(xi, mean, cov, jac, ws)`; returns (mean, cov[, dmean_dx][, status]).
template <typename PredictFn>
py::object predict_all(const Eigen::MatrixXd& x, bool single, int n_out, bool derivative, bool return_status,
                       PredictFn&& predict) {
  const Eigen::Index n = x.cols(), n_in = x.rows();
  py::array_t<double> mean(single ? std::vector<py::ssize_t>{n_out} : std::vector<py::ssize_t>{n, n_out});
  py::array_t<double> cov(single ? std::vector<py::ssize_t>{n_out, n_out} : std::vector<py::ssize_t>{n, n_out, n_out});
  py::array_t<double> jac(single ? std::vector<py::ssize_t>{n_out, n_in} : std::vector<py::ssize_t>{n, n_out, n_in});
  std::vector<std::string> status(static_cast<std::size_t>(n));
  {
    double* pm = mean.mutable_data();
    double* pc = cov.mutable_data();
    double* pj = jac.mutable_data();
    py::gil_scoped_release release;
    Eigen::VectorXd xi(n_in), m(n_out);
    Eigen::MatrixXd c(n_out, n_out), j(n_out, n_in);
    for (Eigen::Index k = 0; k < n; ++k) {
      xi = x.col(k);
      status[static_cast<std::size_t>(k)] = rlfd::to_string(predict(xi, m, c, j, derivative));
      for (Eigen::Index r = 0; r < n_out; ++r) {
        pm[k * n_out + r] = m(r);
        for (Eigen::Index q = 0; q < n_out; ++q) pc[(k * n_out + r) * n_out + q] = c(r, q);
        for (Eigen::Index q = 0; q < n_in; ++q) pj[(k * n_out + r) * n_in + q] = j(r, q);
      }
    }
  }
  py::list out;
  out.append(mean);
  out.append(cov);
  if (derivative) out.append(jac);
  if (return_status) {
    if (single) {
      out.append(status[0]);
    } else {
      out.append(py::cast(status));
    }
  }
  return py::tuple(out);
}

/// TP-GMR over Python frames: the C++ TpGmr and its workspace.
struct PyTpGmr {
  rlfd::TpGmr<double> gmr;
  rlfd::TpGmr<double>::Workspace ws;
  int frames, dim, n_in, n_out;
  PyTpGmr(const TpGmm& model, const std::vector<int>& in, const std::vector<int>& out,
          const rlfd::TpReproductionOptions<double>& o)
      : gmr(model, in, out, o),
        frames(model.num_frames()),
        dim(model.dim()),
        n_in(static_cast<int>(in.size())),
        n_out(static_cast<int>(out.size())) {
    ws = gmr.make_workspace();
  }
};

struct PyGmr {
  rlfd::Gmr<double> gmr;
  rlfd::Gmr<double>::Workspace ws;
  PyGmr(const Gmm& model, const std::vector<int>& in, const std::vector<int>& out, const rlfd::GmrOptions<double>& o)
      : gmr(model, in, out, o) {
    ws = gmr.make_workspace();
  }
};

rlfd::GmrOptions<double> gmr_options(double reg, int quat, int n_out, const char* fn) {
  if (!(reg >= 0) || !std::isfinite(reg)) bad_argument(fn, "output_regularization", "must be finite and >= 0");
  if (quat < -1 || (quat >= 0 && quat + 4 > n_out)) {
    bad_argument(fn, "quaternion_output",
                 "must be -1 or the position of 4 output dimensions, got " + std::to_string(quat));
  }
  rlfd::GmrOptions<double> o;
  o.output_regularization = reg;
  o.quaternion_output = quat;
  return o;
}

const char* product_status_name(rlfd::ProductStatus s) {
  switch (s) {
    case rlfd::ProductStatus::kOk: return "ok";
    case rlfd::ProductStatus::kInvalidFrame: return "invalid_frame";
    case rlfd::ProductStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

}  // namespace

std::vector<rlfd::TaskFrame<double>> frames_from_python(const py::handle& obj, const char* fn, const char* name) {
  return frame_list_arg(obj, fn, name);
}

void bind_learn(py::module_& m) {
  // ------------------------------------------------------------------ mixtures
  py::class_<Gmm>(m, "GaussianMixture",
                  "A mixture of K Gaussians in D dimensions with full covariances: priors (K,), means (K, D), "
                  "covariances (K, D, D).")
      .def(
          py::init(&make_gmm), py::arg("priors"), py::arg("means"), py::arg("covariances"),
          "A mixture from its parameters; raises ValueError unless the shapes agree, every value is finite, the priors "
          "are >= 0 and sum to one and every covariance is symmetric positive definite.")
      .def_property_readonly(
          "priors", [](const Gmm& g) { return vector_out(g.priors); }, "Priors pi_i, shape (K,).")
      .def_property_readonly("means", &gmm_means, "Means mu_i, shape (K, D).")
      .def_property_readonly("covariances", &gmm_covariances, "Covariances Sigma_i, shape (K, D, D).")
      .def_property_readonly("n_components", &Gmm::num_components, "K.")
      .def_property_readonly("dim", &Gmm::dim, "D.")
      .def(
          "log_likelihood",
          [](const Gmm& g, const py::handle& x) {
            const Eigen::MatrixXd data = samples_arg(x, "GaussianMixture.log_likelihood", "X", g.dim());
            py::gil_scoped_release release;
            return rlfd::log_likelihood(g, data);
          },
          py::arg("X"), "Total log-likelihood sum_n ln sum_i pi_i N(x_n | mu_i, Sigma_i) of the rows of X (n, D).")
      .def("__repr__", [](const Gmm& g) {
        return "GaussianMixture(n_components=" + std::to_string(g.num_components()) +
               ", dim=" + std::to_string(g.dim()) + ")";
      });

  py::class_<TpGmm>(m, "TaskParameterizedGmm",
                    "A task-parameterised GMM: K components, each a prior and one Gaussian per task frame "
                    "(frame-local): priors (K,), means (K, P, D), covariances (K, P, D, D).")
      .def(py::init(&make_tpgmm), py::arg("priors"), py::arg("means"), py::arg("covariances"),
           "A TP-GMM from its parameters; raises ValueError on inconsistent shapes or invalid values.")
      .def_property_readonly(
          "priors", [](const TpGmm& g) { return vector_out(g.priors); }, "Priors, shape (K,).")
      .def_property_readonly("means", &tpgmm_means, "Frame-local means, shape (K, P, D).")
      .def_property_readonly("covariances", &tpgmm_covariances, "Frame-local covariances, shape (K, P, D, D).")
      .def_property_readonly("n_components", &TpGmm::num_components, "K.")
      .def_property_readonly("n_frames", &TpGmm::num_frames, "P.")
      .def_property_readonly("dim", &TpGmm::dim, "D.")
      .def(
          "frame_mixture",
          [](const TpGmm& g, int p) {
            if (p < 0 || p >= g.num_frames())
              bad_argument("TaskParameterizedGmm.frame_mixture", "p", "is not a frame index");
            return Gmm(g.frame_mixture(p));
          },
          py::arg("p"), "Frame p's marginal as a GaussianMixture (shared priors, frame-p Gaussians).")
      .def(
          "product",
          [](const TpGmm& g, const py::handle& frames) {
            const auto f = model_frames_arg(frames, g.num_frames(), g.dim(), "TaskParameterizedGmm.product", "frames");
            return Gmm(rlfd::product_of_frames(g, f));
          },
          py::arg("frames"),
          "The product of the frame Gaussians mapped into the world for these frames (Eq. 4): a GaussianMixture. "
          "Raises RuntimeError when a product covariance is not positive definite.")
      .def(
          "log_likelihood",
          [](const TpGmm& g, const py::handle& data) {
            const auto d = sample_list_arg(data, "TaskParameterizedGmm.log_likelihood", "frame_data", g.dim());
            py::gil_scoped_release release;
            return rlfd::log_likelihood(g, d);
          },
          py::arg("frame_data"), "Total log-likelihood of frame data (one (n, D) array per frame).")
      .def("__repr__", [](const TpGmm& g) {
        return "TaskParameterizedGmm(n_components=" + std::to_string(g.num_components()) +
               ", n_frames=" + std::to_string(g.num_frames()) + ", dim=" + std::to_string(g.dim()) + ")";
      });

  // ------------------------------------------------------------------ task frames
  py::class_<Frame>(m, "TaskFrame", "A task frame {A, b}: x_world = A x_local + b.")
      .def(py::init([](const py::handle& a, const py::handle& b) {
             const Eigen::MatrixXd am = matrix_arg(a, "TaskFrame", "A");
             const Eigen::VectorXd bv = vector_arg(b, "TaskFrame", "b", am.rows());
             return Frame(am, bv);
           }),
           py::arg("A"), py::arg("b"), "The frame {A, b}; raises ValueError unless A is square, invertible and finite.")
      .def_static(
          "from_pose",
          [](const py::handle& p, const py::handle& q) {
            const Eigen::Vector3d pv = vector_arg(p, "TaskFrame.from_pose", "position", 3);
            const Eigen::Vector4d qv = vector_arg(q, "TaskFrame.from_pose", "quaternion", 4);
            return Frame::from_pose(pv, qv);
          },
          py::arg("position"), py::arg("quaternion"),
          "The frame of a pose for the 8-D layout [t, x, y, z, qw, qx, qy, qz]: A = blockdiag(1, R(q), L(q)), "
          "b = [0, p, 0]. The quaternion (w, x, y, z) is normalised.")
      .def_property_readonly(
          "A", [](const Frame& f) { return matrix_out(f.A); }, "Linear part, (D, D).")
      .def_property_readonly(
          "b", [](const Frame& f) { return vector_out(f.b); }, "Offset, (D,).")
      .def_property_readonly(
          "dim", [](const Frame& f) { return f.dim(); }, "D.")
      .def(
          "to_local",
          [](const Frame& f, const py::handle& x) {
            return samples_out(f.to_local(samples_arg(x, "TaskFrame.to_local", "X", f.dim())));
          },
          py::arg("X"), "Frame-local coordinates A^-1 (x - b) of the rows of X (n, D).")
      .def(
          "to_world",
          [](const Frame& f, const py::handle& x) {
            return samples_out(f.to_world(samples_arg(x, "TaskFrame.to_world", "X", f.dim())));
          },
          py::arg("X"), "World coordinates A x + b of the rows of X (n, D).")
      .def("inverse", &Frame::inverse, "The inverse frame {A^-1, -A^-1 b}.")
      .def("__repr__", [](const Frame& f) { return "TaskFrame(dim=" + std::to_string(f.dim()) + ")"; });

  m.def(
      "frame_data",
      [](const py::handle& demos_obj, const py::handle& frames_obj) {
        const char* fn = "frame_data";
        const auto demos = sample_list_arg(demos_obj, fn, "demos");
        if (!py::isinstance<py::sequence>(frames_obj) || py::len(frames_obj) != demos.size()) {
          bad_argument(
              fn, "frames",
              "must be a list with one list of frames per demonstration (" + std::to_string(demos.size()) + ")");
        }
        const py::sequence fs = py::reinterpret_borrow<py::sequence>(frames_obj);
        std::vector<std::vector<Frame>> frames;
        for (std::size_t m_i = 0; m_i < demos.size(); ++m_i) {
          const std::string name = "frames[" + std::to_string(m_i) + "]";
          frames.push_back(frame_list_arg(fs[m_i], fn, name.c_str()));
          if (demos[m_i].rows() != demos[0].rows()) {
            bad_argument(fn, ("demos[" + std::to_string(m_i) + "]").c_str(),
                         "has another number of columns than demos[0]");
          }
          if (frames.back().empty() || frames.back().size() != frames[0].size()) {
            bad_argument(fn, name.c_str(), "must have as many frames as frames[0] (at least one)");
          }
          for (std::size_t p = 0; p < frames.back().size(); ++p)
            if (frames.back()[p].dim() != demos[0].rows()) {
              bad_argument(fn, (name + "[" + std::to_string(p) + "]").c_str(),
                           "does not have the demonstrations' dimension");
            }
        }
        const std::size_t p_count = frames[0].size();
        Eigen::Index total = 0;
        for (const auto& d : demos) total += d.cols();
        py::list out;
        for (std::size_t p = 0; p < p_count; ++p) {
          Eigen::MatrixXd x(demos[0].rows(), total);
          Eigen::Index col = 0;
          for (std::size_t m_i = 0; m_i < demos.size(); ++m_i) {
            x.middleCols(col, demos[m_i].cols()) = frames[m_i][p].to_local(demos[m_i]);
            col += demos[m_i].cols();
          }
          out.append(samples_out(x));
        }
        return out;
      },
      py::arg("demos"), py::arg("frames"),
      "The TP-GMM training data: for each frame p, every demonstration's rows seen from its frame p, A_p^-1 (x - b_p), "
      "demonstrations concatenated in order. demos: list of (n_m, D) arrays; frames: per demonstration a list of P "
      "TaskFrame. Returns a list of P arrays (sum n_m, D).");

  // ------------------------------------------------------------------ EM
  py::class_<rlfd::GmmFit<double>> gmm_fit(m, "GmmFit", "A GMM learned by EM and the numerical outcome of EM.");
  gmm_fit.def_property_readonly(
      "model", [](const rlfd::GmmFit<double>& f) { return f.model; }, "The GaussianMixture.");
  bind_fit(gmm_fit);
  py::class_<rlfd::TpgmmFit<double>> tpgmm_fit(m, "TpgmmFit",
                                               "A TP-GMM learned by EM and the numerical outcome of EM.");
  tpgmm_fit.def_property_readonly(
      "model", [](const rlfd::TpgmmFit<double>& f) { return f.model; }, "The TaskParameterizedGmm.");
  bind_fit(tpgmm_fit);

  m.def(
      "fit_gmm",
      [](const py::handle& x, const py::object& k, const py::object& init, const py::int_& seed, double reg, double tol,
         int min_it, int max_it, int restarts, int time_column, double init_reg) {
        return fit_gmm_py(x, k, EmKwargs{init, seed, reg, tol, min_it, max_it, restarts, time_column, init_reg});
      },
      py::arg("X"), py::arg("n_components") = py::none(), RLFD_EM_ARGS,
      "Fits a K-component Gaussian mixture with full covariances to the rows of X (n_samples, n_dims) by EM "
      "(E-step in log space, diagonal regularisation after each M-step). init: 'kmeans' (k-means++ with "
      "kmeans_restarts restarts, seeded by seed), 'time_bins' (K equal bins over column time_column), "
      "'time_bins_pbdlib' (pbdlib's binning) or a GaussianMixture to start from. EM stops when the average "
      "log-likelihood gains less than tolerance (after min_iterations) or after max_iterations M-steps. "
      "The GIL is released while EM runs. Returns a GmmFit.");
  m.def(
      "fit_tpgmm",
      [](const py::handle& x, const py::object& k, const py::object& init, const py::int_& seed, double reg, double tol,
         int min_it, int max_it, int restarts, int time_column, double init_reg) {
        return fit_tpgmm_py(x, k, EmKwargs{init, seed, reg, tol, min_it, max_it, restarts, time_column, init_reg});
      },
      py::arg("frame_data"), py::arg("n_components") = py::none(), RLFD_EM_ARGS,
      "Fits a K-component TP-GMM by EM to frame data (a list of P arrays (n, D): the same samples seen from each "
      "frame, see frame_data). Settings as for fit_gmm; init may be a TaskParameterizedGmm. The GIL is released "
      "while EM runs. Returns a TpgmmFit.");

  py::class_<rlfd::GmmSelection<double>> gmm_sel(m, "GmmSelection", "A BIC sweep over K of GMMs and its best fit.");
  gmm_sel.def_property_readonly(
      "best", [](const rlfd::GmmSelection<double>& s) { return s.best; }, "The GmmFit of lowest BIC.");
  bind_curve(gmm_sel);
  py::class_<rlfd::TpgmmSelection<double>> tp_sel(m, "TpgmmSelection",
                                                  "A BIC sweep over K of TP-GMMs and its best fit.");
  tp_sel.def_property_readonly(
      "best", [](const rlfd::TpgmmSelection<double>& s) { return s.best; }, "The TpgmmFit of lowest BIC.");
  bind_curve(tp_sel);

  m.def(
      "select_gmm_components",
      [](const py::handle& x_obj, int k_min, int k_max, const py::object& init, const py::int_& seed, double reg,
         double tol, int min_it, int max_it, int restarts, int time_column, double init_reg) {
        const char* fn = "select_gmm_components";
        const Eigen::MatrixXd x = samples_arg(x_obj, fn, "X");
        const auto o =
            em_options(EmKwargs{init, seed, reg, tol, min_it, max_it, restarts, time_column, init_reg}, fn, false);
        check_time_column(o, x.rows(), fn);
        check_range(k_min, k_max, x.cols(), fn);
        py::gil_scoped_release release;
        return rlfd::select_gmm_components(x, k_min, k_max, o);
      },
      py::arg("X"), py::arg("k_min"), py::arg("k_max"), RLFD_EM_ARGS,
      "Fits a GMM for every K in [k_min, k_max] (settings as for fit_gmm) and keeps the K of lowest "
      "BIC = -2 LL + n_params ln N, n_params = (K-1) + K (D + D(D+1)/2). The GIL is released during the fits. "
      "Returns a GmmSelection; RuntimeError if every fit was degenerate.");
  m.def(
      "select_tpgmm_components",
      [](const py::handle& d_obj, int k_min, int k_max, const py::object& init, const py::int_& seed, double reg,
         double tol, int min_it, int max_it, int restarts, int time_column, double init_reg) {
        const char* fn = "select_tpgmm_components";
        const auto data = sample_list_arg(d_obj, fn, "frame_data");
        for (std::size_t p = 1; p < data.size(); ++p)
          if (data[p].rows() != data[0].rows() || data[p].cols() != data[0].cols()) {
            bad_argument(fn, ("frame_data[" + std::to_string(p) + "]").c_str(), "has another shape than frame_data[0]");
          }
        const auto o =
            em_options(EmKwargs{init, seed, reg, tol, min_it, max_it, restarts, time_column, init_reg}, fn, false);
        check_time_column(o, data[0].rows(), fn);
        check_range(k_min, k_max, data[0].cols(), fn);
        py::gil_scoped_release release;
        return rlfd::select_tpgmm_components(data, k_min, k_max, o);
      },
      py::arg("frame_data"), py::arg("k_min"), py::arg("k_max"), RLFD_EM_ARGS,
      "As select_gmm_components for a TP-GMM on frame data; n_params counts every frame's Gaussians, "
      "(K-1) + K P (D + D(D+1)/2). Returns a TpgmmSelection.");

  m.def("mixture_num_parameters", &rlfd::mixture_num_parameters, py::arg("n_components"), py::arg("dim"),
        py::arg("n_frames") = 1,
        "Free parameters of a K-component (TP-)GMM with full covariances: (K-1) + K P (D + D(D+1)/2).");
  m.def(
      "bic",
      [](double ll, long long n_params, long long n) { return rlfd::bic(ll, n_params, static_cast<Eigen::Index>(n)); },
      py::arg("log_likelihood"), py::arg("n_parameters"), py::arg("n_samples"),
      "BIC = -2 LL + n_parameters ln(n_samples).");

  // ------------------------------------------------------------------ GMR
  py::class_<PyGmr>(m, "Gmr",
                    "Gaussian mixture regression from a mixture's input dimensions to its output dimensions: the "
                    "conditional mean and covariance, and the derivative of the mean.")
      .def(
          py::init([](const Gmm& model, const std::vector<int>& in, const std::vector<int>& out, double reg, int quat) {
            const char* fn = "Gmr";
            dims_arg(in, model.dim(), fn, "input_dims");
            dims_arg(out, model.dim(), fn, "output_dims");
            return std::make_unique<PyGmr>(model, in, out, gmr_options(reg, quat, static_cast<int>(out.size()), fn));
          }),
          py::arg("model"), py::arg("input_dims"), py::arg("output_dims"), py::kw_only(),
          py::arg("output_regularization") = 0.0, py::arg("quaternion_output") = -1,
          "GMR for a GaussianMixture. input_dims, output_dims: disjoint dimension indices. output_regularization is "
          "added to the output covariance's diagonal; quaternion_output: the position, within the outputs, of a "
          "(w, x, y, z) block whose mean is re-normalised (-1: none).")
      .def_property_readonly(
          "n_components", [](const PyGmr& g) { return g.gmr.num_components(); }, "K.")
      .def_property_readonly(
          "input_dim", [](const PyGmr& g) { return g.gmr.input_dim(); }, "Number of inputs.")
      .def_property_readonly(
          "output_dim", [](const PyGmr& g) { return g.gmr.output_dim(); }, "Number of outputs.")
      .def(
          "predict",
          [](PyGmr& g, const py::handle& x, bool derivative, bool return_status) {
            const auto [xs, single] = predict_inputs(x, g.gmr.input_dim(), "Gmr.predict");
            return predict_all(
                xs, single, g.gmr.output_dim(), derivative, return_status,
                [&](const Eigen::VectorXd& xi, Eigen::VectorXd& mu, Eigen::MatrixXd& c, Eigen::MatrixXd& j, bool d) {
                  if (!d) return g.gmr.predict(xi, mu, c, g.ws);
                  return g.gmr.predict(xi, mu, c, j, g.ws);
                });
          },
          py::arg("x"), py::kw_only(), py::arg("derivative") = false, py::arg("return_status") = false,
          "GMR at x: (mean, covariance[, dmean_dx][, status]). x is one input (a number, or input_dim numbers) or "
          "many: an (n, input_dim) array, or for one input dimension a vector of n numbers; then every output gains "
          "a leading axis n. status: 'ok', or why the mixture's marginal was returned instead.");

  py::class_<PyTpGmr>(m, "TpGmr",
                      "TP-GMR, the paper's reproduction: the product of the frame Gaussians for the current frames "
                      "(Eq. 4), then GMR from the input dimensions (time) to the outputs.")
      .def(py::init([](const TpGmm& model, const std::vector<int>& in, const std::vector<int>& out,
                       const py::object& frames, double reg, int quat, bool orthogonal, bool skip) {
             const char* fn = "TpGmr";
             dims_arg(in, model.dim(), fn, "input_dims");
             dims_arg(out, model.dim(), fn, "output_dims");
             rlfd::TpReproductionOptions<double> o;
             o.gmr = gmr_options(reg, quat, static_cast<int>(out.size()), fn);
             o.orthogonal_frames = orthogonal;
             o.skip_negligible_components = skip;
             auto g = std::make_unique<PyTpGmr>(model, in, out, o);
             if (!frames.is_none()) {
               const auto f = model_frames_arg(frames, g->frames, g->dim, fn, "frames");
               for (std::size_t p = 0; p < f.size(); ++p) g->gmr.set_frame(static_cast<int>(p), f[p]);
             }
             return g;
           }),
           py::arg("model"), py::arg("input_dims"), py::arg("output_dims"), py::arg("frames") = py::none(),
           py::kw_only(), py::arg("output_regularization") = 0.0, py::arg("quaternion_output") = -1,
           py::arg("orthogonal_frames") = false, py::arg("skip_negligible_components") = false,
           "TP-GMR for a TaskParameterizedGmm; frames (one TaskFrame per model frame) default to identities. "
           "orthogonal_frames: every A is orthogonal (rigid frames), so no inversion. skip_negligible_components: "
           "form a component's product only when its time activation can matter (one input dimension only).")
      .def(
          "set_frames",
          [](PyTpGmr& g, const py::handle& frames) {
            const auto f = model_frames_arg(frames, g.frames, g.dim, "TpGmr.set_frames", "frames");
            for (std::size_t p = 0; p < f.size(); ++p)
              if (!g.gmr.set_frame(static_cast<int>(p), f[p]))
                bad_argument("TpGmr.set_frames", "frames", "were refused");
            return std::string(product_status_name(g.gmr.update()));
          },
          py::arg("frames"),
          "New task frames (one per model frame); recomputes the product. Returns the product's status.")
      .def_property_readonly(
          "n_frames", [](const PyTpGmr& g) { return g.frames; }, "P.")
      .def_property_readonly(
          "input_dim", [](const PyTpGmr& g) { return g.n_in; }, "Number of inputs.")
      .def_property_readonly(
          "output_dim", [](const PyTpGmr& g) { return g.n_out; }, "Number of outputs.")
      .def_property_readonly(
          "product",
          [](PyTpGmr& g) {
            g.gmr.update();
            return Gmm(g.gmr.product().product());
          },
          "The world-frame product mixture for the current frames (a GaussianMixture).")
      .def(
          "predict",
          [](PyTpGmr& g, const py::handle& x, bool derivative, bool return_status) {
            const auto [xs, single] = predict_inputs(x, g.n_in, "TpGmr.predict");
            return predict_all(
                xs, single, g.n_out, derivative, return_status,
                [&](const Eigen::VectorXd& xi, Eigen::VectorXd& mu, Eigen::MatrixXd& c, Eigen::MatrixXd& j, bool d) {
                  if (!d) return g.gmr.predict(xi, mu, c, g.ws);
                  return g.gmr.predict(xi, mu, c, j, g.ws);
                });
          },
          py::arg("x"), py::kw_only(), py::arg("derivative") = false, py::arg("return_status") = false,
          "TP-GMR at x for the current frames: (mean, covariance[, dmean_dx][, status]), single or vectorised as "
          "Gmr.predict.");
}

}  // namespace rlfd_python
