// DTW: the Euclidean and pose costs (Eq. 1), the reference choice (Eq. 3), the alignment, the learned weights (Eq. 2).
#include "bindings.hpp"
#include "convert.hpp"

#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/dtw_weights.hpp"

#include <pybind11/stl.h>

#include <string>
#include <vector>

namespace rlfd_python {
namespace {

py::array_t<long long> path_out(const std::vector<rlfd::DtwPair>& path) {
  py::array_t<long long> a({static_cast<py::ssize_t>(path.size()), py::ssize_t{2}});
  long long* p = a.mutable_data();
  for (std::size_t k = 0; k < path.size(); ++k) {
    p[2 * k] = static_cast<long long>(path[k].i);
    p[2 * k + 1] = static_cast<long long>(path[k].j);
  }
  return a;
}

std::vector<rlfd::DtwPair> path_arg(const py::handle& obj, const char* fn, const char* name) {
  if (!py::isinstance<py::array>(obj) && !py::isinstance<py::sequence>(obj))
    bad_argument(fn, name, "must be an (L, 2) integer array");
  py::module_ np = py::module_::import("numpy");
  const py::array a = np.attr("asarray")(obj);
  if (a.ndim() != 2 || a.shape(1) != 2 || a.shape(0) < 1)
    bad_argument(fn, name, "must have shape (L, 2), got " + shape_text(a));
  if (a.dtype().kind() != 'i' && a.dtype().kind() != 'u')
    bad_argument(fn, name, "must hold integers, got dtype " + std::string(py::str(a.dtype())));
  const py::array_t<long long> ints = np.attr("ascontiguousarray")(a, py::arg("dtype") = "int64");
  std::vector<rlfd::DtwPair> out(static_cast<std::size_t>(ints.shape(0)));
  const long long* p = ints.data();
  for (std::size_t k = 0; k < out.size(); ++k)
    out[k] = rlfd::DtwPair{static_cast<Eigen::Index>(p[2 * k]), static_cast<Eigen::Index>(p[2 * k + 1])};
  return out;
}

rlfd::DtwOptions dtw_options(const py::object& band, bool widen, const char* fn) {
  rlfd::DtwOptions o;
  if (!band.is_none()) {
    const long long w = py::cast<long long>(band);
    if (w < 0) bad_argument(fn, "band", "must be >= 0 or None (no band), got " + std::to_string(w));
    o.band = static_cast<Eigen::Index>(w);
  }
  o.widen_band = widen;
  return o;
}

rlfd::DtwBatchOptions batch_options(const py::object& band, bool widen, int threads, const char* fn) {
  rlfd::DtwBatchOptions o;
  o.dtw = dtw_options(band, widen, fn);
  if (threads < 0) bad_argument(fn, "num_threads", "must be >= 0 (0: one per core), got " + std::to_string(threads));
  o.num_threads = threads;
  return o;
}

/// Per-sample weights: a number (the same at every sample) or a vector of n.
Eigen::VectorXd weights_arg(const py::handle& obj, Eigen::Index n, const char* fn, const char* name) {
  const py::array a = as_float_array(obj, fn, name);
  require_finite(a, fn, name);
  Eigen::VectorXd out;
  if (a.ndim() == 0) {
    out = Eigen::VectorXd::Constant(n, *static_cast<const double*>(a.data()));
  } else if (a.ndim() == 1 && a.shape(0) == n) {
    out = vector_arg(a, fn, name, n);
  } else {
    bad_argument(
        fn, name,
        "must be a number or " + std::to_string(n) + " weights (one per reference sample), got shape " + shape_text(a));
  }
  if ((out.array() < 0).any()) bad_argument(fn, name, "must be >= 0");
  return out;
}

/// Per-demonstration pose weights: None (1/2), a number, or one vector per demonstration.
std::vector<Eigen::VectorXd> demo_weights_arg(const py::object& obj, const std::vector<Eigen::MatrixXd>& demos,
                                              const char* fn, const char* name) {
  std::vector<Eigen::VectorXd> out;
  const bool per_demo = !obj.is_none() && py::isinstance<py::sequence>(obj) && !py::isinstance<py::array>(obj);
  if (per_demo && py::len(obj) != demos.size()) {
    bad_argument(fn, name, "must have one weight vector per demonstration (" + std::to_string(demos.size()) + ")");
  }
  for (std::size_t d = 0; d < demos.size(); ++d) {
    const std::string item = std::string(name) + "[" + std::to_string(d) + "]";
    if (obj.is_none()) {
      out.push_back(Eigen::VectorXd::Constant(demos[d].cols(), 0.5));
    } else if (per_demo) {
      out.push_back(weights_arg(py::reinterpret_borrow<py::sequence>(obj)[d], demos[d].cols(), fn, item.c_str()));
    } else {
      out.push_back(weights_arg(obj, demos[d].cols(), fn, name));
    }
  }
  return out;
}

Eigen::VectorXd euclidean_weights_arg(const py::object& obj, Eigen::Index dims, const char* fn) {
  if (obj.is_none()) return Eigen::VectorXd();
  const Eigen::VectorXd w = vector_arg(obj, fn, "weights", dims);
  if ((w.array() < 0).any()) bad_argument(fn, "weights", "must be >= 0");
  return w;
}

void check_same_dims(const std::vector<Eigen::MatrixXd>& demos, const char* fn) {
  for (std::size_t d = 1; d < demos.size(); ++d)
    if (demos[d].rows() != demos[0].rows()) {
      bad_argument(fn, ("demos[" + std::to_string(d) + "]").c_str(),
                   "has " + std::to_string(demos[d].rows()) + " columns, demos[0] " + std::to_string(demos[0].rows()));
    }
}

Eigen::Index reference_arg(long long r, std::size_t n, const char* fn) {
  if (r < 0 || static_cast<std::size_t>(r) >= n) {
    bad_argument(fn, "reference",
                 "must be an index of the " + std::to_string(n) + " demonstrations, got " + std::to_string(r));
  }
  return static_cast<Eigen::Index>(r);
}

py::list aligned_out(const std::vector<Eigen::MatrixXd>& aligned) {
  py::list l;
  for (const auto& a : aligned) l.append(samples_out(a));
  return l;
}

py::list paths_out(const std::vector<std::vector<rlfd::DtwPair>>& paths) {
  py::list l;
  for (const auto& p : paths) l.append(path_out(p));
  return l;
}

void check_weights_sum(const Eigen::VectorXd& alpha, const Eigen::VectorXd& beta, const char* fn) {
  if (((alpha + beta).array() <= 0).any()) bad_argument(fn, "alpha", "and beta must not both be 0 at a sample");
}

}  // namespace

void bind_dtw(py::module_& m) {
  py::class_<rlfd::DtwResult<double>>(m, "DtwResult", "Cost and optimal warping path of one DTW.")
      .def_readonly("cost", &rlfd::DtwResult<double>::cost, "The DTW cost D(N-1, M-1).")
      .def_property_readonly(
          "path", [](const rlfd::DtwResult<double>& r) { return path_out(r.path); },
          "The path as an (L, 2) array of (reference index i, query index j), from (0, 0) to (N-1, M-1).");

  m.def(
      "dtw",
      [](const py::handle& ref, const py::handle& query, const py::object& weights, const py::object& band,
         bool widen) {
        const char* fn = "dtw";
        const Eigen::MatrixXd a = samples_arg(ref, fn, "reference");
        const Eigen::MatrixXd b = samples_arg(query, fn, "query", a.rows());
        const Eigen::VectorXd w = euclidean_weights_arg(weights, a.rows(), fn);
        const rlfd::DtwOptions o = dtw_options(band, widen, fn);
        py::gil_scoped_release release;
        return rlfd::dtw_euclidean(a, b, o, w);
      },
      py::arg("reference"), py::arg("query"), py::kw_only(), py::arg("weights") = py::none(),
      py::arg("band") = py::none(), py::arg("widen_band") = true,
      "DTW of two sequences (rows are samples: reference (N, D), query (M, D)) with the local cost "
      "sqrt(sum_d w_d (a_d - b_d)^2) (weights (D,) >= 0, default 1). band: Sakoe-Chiba half-width |i - j| <= band "
      "(None: no band), widened to |N - M| unless widen_band is False (then a too narrow band raises ValueError). "
      "Ties prefer the diagonal step. The GIL is released. Returns a DtwResult.");

  m.def(
      "dtw_pose",
      [](const py::handle& ref, const py::handle& query, const py::handle& alpha, const py::handle& beta,
         const py::object& band, bool widen) {
        const char* fn = "dtw_pose";
        const Eigen::MatrixXd a = samples_arg(ref, fn, "reference", 8);
        const Eigen::MatrixXd b = samples_arg(query, fn, "query", 8);
        const Eigen::VectorXd al = weights_arg(alpha, a.cols(), fn, "alpha");
        const Eigen::VectorXd be = weights_arg(beta, a.cols(), fn, "beta");
        check_weights_sum(al, be, fn);
        const rlfd::DtwOptions o = dtw_options(band, widen, fn);
        py::gil_scoped_release release;
        return rlfd::dtw_pose(a, b, al, be, o);
      },
      py::arg("reference"), py::arg("query"), py::kw_only(), py::arg("alpha") = 0.5, py::arg("beta") = 0.5,
      py::arg("band") = py::none(), py::arg("widen_band") = true,
      "DTW of two pose sequences (n, 8) [t, x, y, z, qw, qx, qy, qz] with the paper's local cost, Eq. (1): "
      "alpha_i |p_i - p_j| + beta_i theta(q_i, q_j), theta the sign-invariant rotation angle; alpha, beta are numbers "
      "or one weight per reference sample. The time column is not part of the cost. Returns a DtwResult.");

  py::class_<rlfd::DtwReferenceChoice<double>>(m, "DtwReferenceChoice", "The reference choice of Eq. (3).")
      .def_property_readonly(
          "reference", [](const rlfd::DtwReferenceChoice<double>& r) { return static_cast<long long>(r.reference); },
          "argmin of similarity (lowest index on ties).")
      .def_property_readonly(
          "similarity", [](const rlfd::DtwReferenceChoice<double>& r) { return vector_out(r.similarity); },
          "similarity[i] = sum_j DTW(i, j).")
      .def_property_readonly(
          "pairwise", [](const rlfd::DtwReferenceChoice<double>& r) { return matrix_out(r.pairwise); },
          "pairwise[i, j] = DTW(i as reference, j).")
      .def_readonly("used_symmetry", &rlfd::DtwReferenceChoice<double>::used_symmetry,
                    "True when each unordered pair was computed once (symmetric cost).");

  m.def(
      "select_reference",
      [](const py::handle& demos_obj, const py::object& weights, const py::object& band, bool widen, int threads) {
        const char* fn = "select_reference";
        const auto demos = sample_list_arg(demos_obj, fn, "demos");
        check_same_dims(demos, fn);
        const Eigen::VectorXd w = euclidean_weights_arg(weights, demos[0].rows(), fn);
        const auto o = batch_options(band, widen, threads, fn);
        py::gil_scoped_release release;
        return rlfd::select_reference_euclidean(demos, w, o);
      },
      py::arg("demos"), py::kw_only(), py::arg("weights") = py::none(), py::arg("band") = py::none(),
      py::arg("widen_band") = true, py::arg("num_threads") = 0,
      "Reference choice, Eq. (3), with the weighted Euclidean cost: all pairwise DTW costs, similarity[i] = "
      "sum_j DTW(i, j), reference = argmin. demos: list of (n_d, D) arrays. Pairs run on num_threads threads "
      "(0: one per core) with the GIL released. Returns a DtwReferenceChoice.");

  m.def(
      "select_reference_pose",
      [](const py::handle& demos_obj, const py::object& alpha, const py::object& beta, const py::object& band,
         bool widen, int threads) {
        const char* fn = "select_reference_pose";
        const auto demos = sample_list_arg(demos_obj, fn, "demos", 8);
        const auto al = demo_weights_arg(alpha, demos, fn, "alpha");
        const auto be = demo_weights_arg(beta, demos, fn, "beta");
        for (std::size_t d = 0; d < demos.size(); ++d) check_weights_sum(al[d], be[d], fn);
        const auto o = batch_options(band, widen, threads, fn);
        py::gil_scoped_release release;
        return rlfd::select_reference_pose(demos, al, be, o);
      },
      py::arg("demos"), py::kw_only(), py::arg("alpha") = py::none(), py::arg("beta") = py::none(),
      py::arg("band") = py::none(), py::arg("widen_band") = true, py::arg("num_threads") = 0,
      "Reference choice, Eq. (3), with the pose cost of Eq. (1). alpha, beta: None (1/2), a number, or one vector "
      "per demonstration (the weights on its own samples, used when it is the reference of a pair). Returns a "
      "DtwReferenceChoice.");

  py::class_<rlfd::DtwAlignment<double>>(m, "DtwAlignment",
                                         "Every demonstration warped onto the reference's time base.")
      .def_property_readonly(
          "reference", [](const rlfd::DtwAlignment<double>& a) { return static_cast<long long>(a.reference); },
          "Index of the reference demonstration.")
      .def_property_readonly(
          "aligned", [](const rlfd::DtwAlignment<double>& a) { return aligned_out(a.aligned); },
          "Per demonstration, its samples on the reference's time base, (N_ref, D).")
      .def_property_readonly(
          "paths", [](const rlfd::DtwAlignment<double>& a) { return paths_out(a.paths); },
          "Per demonstration, its path (L, 2) of (i_ref, j_demo).")
      .def_property_readonly(
          "costs", [](const rlfd::DtwAlignment<double>& a) { return list_out(a.costs); },
          "Per demonstration, DTW(reference, demo).");

  m.def(
      "align",
      [](const py::handle& demos_obj, long long reference, const py::object& weights, int time_column,
         int quaternion_column, const py::object& band, bool widen, int threads) {
        const char* fn = "align";
        const auto demos = sample_list_arg(demos_obj, fn, "demos");
        check_same_dims(demos, fn);
        const Eigen::Index r = reference_arg(reference, demos.size(), fn);
        const Eigen::VectorXd w = euclidean_weights_arg(weights, demos[0].rows(), fn);
        if (time_column < -1 || time_column >= demos[0].rows())
          bad_argument(fn, "time_column", "is not a column (or -1)");
        if (quaternion_column < -1 || quaternion_column + 4 > demos[0].rows()) {
          bad_argument(fn, "quaternion_column", "is not the first of 4 columns (or -1)");
        }
        const auto o = batch_options(band, widen, threads, fn);
        py::gil_scoped_release release;
        return rlfd::align_euclidean(demos, r, w, o, rlfd::DtwSampleLayout{time_column, quaternion_column});
      },
      py::arg("demos"), py::arg("reference"), py::kw_only(), py::arg("weights") = py::none(),
      py::arg("time_column") = -1, py::arg("quaternion_column") = -1, py::arg("band") = py::none(),
      py::arg("widen_band") = true, py::arg("num_threads") = 0,
      "Aligns every demonstration onto demos[reference] with the weighted Euclidean cost: a DTW path each, then "
      "column i of the result is the mean of the samples matched with reference sample i (a quaternion block, "
      "quaternion_column, is averaged sign-consistently and re-normalised; time_column takes the reference's time). "
      "Returns a DtwAlignment.");

  m.def(
      "align_pose",
      [](const py::handle& demos_obj, long long reference, const py::handle& alpha, const py::handle& beta,
         const py::object& band, bool widen, int threads) {
        const char* fn = "align_pose";
        const auto demos = sample_list_arg(demos_obj, fn, "demos", 8);
        const Eigen::Index r = reference_arg(reference, demos.size(), fn);
        const Eigen::Index n = demos[static_cast<std::size_t>(r)].cols();
        const Eigen::VectorXd al = weights_arg(alpha, n, fn, "alpha");
        const Eigen::VectorXd be = weights_arg(beta, n, fn, "beta");
        check_weights_sum(al, be, fn);
        const auto o = batch_options(band, widen, threads, fn);
        py::gil_scoped_release release;
        return rlfd::align_pose(demos, r, al, be, o);
      },
      py::arg("demos"), py::arg("reference"), py::kw_only(), py::arg("alpha") = 0.5, py::arg("beta") = 0.5,
      py::arg("band") = py::none(), py::arg("widen_band") = true, py::arg("num_threads") = 0,
      "Aligns every pose demonstration (n_d, 8) onto demos[reference] with the cost of Eq. (1) and the reference's "
      "weights alpha, beta (numbers or one per reference sample). Returns a DtwAlignment.");

  m.def(
      "warp_to_reference",
      [](const py::handle& ref, const py::handle& demo, const py::handle& path, int time_column,
         int quaternion_column) {
        const char* fn = "warp_to_reference";
        const Eigen::MatrixXd a = samples_arg(ref, fn, "reference");
        const Eigen::MatrixXd b = samples_arg(demo, fn, "demo", a.rows());
        const auto p = path_arg(path, fn, "path");
        return samples_out(rlfd::warp_to_reference(a, b, p, rlfd::DtwSampleLayout{time_column, quaternion_column}));
      },
      py::arg("reference"), py::arg("demo"), py::arg("path"), py::kw_only(), py::arg("time_column") = -1,
      py::arg("quaternion_column") = -1,
      "Warps demo onto the reference's time base along path ((L, 2) pairs (i_ref, j_demo)); see align. Returns (N_ref, "
      "D).");

  py::class_<rlfd::DtwLearnedWeightsResult<double>>(m, "DtwLearnedWeights", "The result of learn_dtw_weights.")
      .def_property_readonly(
          "status",
          [](const rlfd::DtwLearnedWeightsResult<double>& r) {
            return std::string(r.status == rlfd::DtwLearnedWeightsStatus::kConverged ? "converged" : "max_iterations");
          },
          "'converged' (reference unchanged, weights settled) or 'max_iterations'.")
      .def_readonly("iterations", &rlfd::DtwLearnedWeightsResult<double>::iterations, "Rounds run.")
      .def_property_readonly(
          "reference",
          [](const rlfd::DtwLearnedWeightsResult<double>& r) { return static_cast<long long>(r.reference); },
          "The final reference demonstration.")
      .def_property_readonly(
          "similarity", [](const rlfd::DtwLearnedWeightsResult<double>& r) { return vector_out(r.similarity); },
          "Its Eq. (3) scores in the last round.")
      .def_property_readonly(
          "alpha", [](const rlfd::DtwLearnedWeightsResult<double>& r) { return vector_out(r.alpha); },
          "Learned position weight per reference sample (alpha + beta = 1).")
      .def_property_readonly(
          "beta", [](const rlfd::DtwLearnedWeightsResult<double>& r) { return vector_out(r.beta); },
          "Learned orientation weight per reference sample.")
      .def_property_readonly(
          "aligned", [](const rlfd::DtwLearnedWeightsResult<double>& r) { return aligned_out(r.aligned); },
          "The demonstrations aligned onto the reference, (N_ref, 8) each.")
      .def_property_readonly(
          "paths", [](const rlfd::DtwLearnedWeightsResult<double>& r) { return paths_out(r.paths); },
          "The last round's paths.")
      .def_property_readonly(
          "history",
          [](const rlfd::DtwLearnedWeightsResult<double>& r) {
            py::list l;
            for (const auto& h : r.history) {
              py::dict d;
              d["reference"] = static_cast<long long>(h.reference);
              d["similarity"] = vector_out(h.similarity);
              d["alpha"] = vector_out(h.alpha);
              d["beta"] = vector_out(h.beta);
              d["weight_change"] = h.weight_change;
              d["em_status"] = rlfd::to_string(h.em_status);
              d["em_iterations"] = h.em_iterations;
              d["gmr_fallbacks"] = h.gmr_fallbacks;
              l.append(d);
            }
            return l;
          },
          "One dict per round: reference, similarity, alpha, beta, weight_change, em_status, em_iterations, "
          "gmr_fallbacks.");

  m.def(
      "learn_dtw_weights",
      [](const py::handle& demos_obj, int k, int max_iterations, double tolerance, double reg, const py::object& band,
         bool widen, int threads) {
        const char* fn = "learn_dtw_weights";
        const auto demos = sample_list_arg(demos_obj, fn, "demos", 8);
        rlfd::DtwLearnedWeightsOptions<double> o;
        o.batch = batch_options(band, widen, threads, fn);
        if (k < 1) bad_argument(fn, "n_components", "must be >= 1");
        if (max_iterations < 1) bad_argument(fn, "max_iterations", "must be >= 1");
        if (!(tolerance >= 0)) bad_argument(fn, "weight_tolerance", "must be >= 0");
        if (!(reg >= 0) || !std::isfinite(reg)) bad_argument(fn, "regularization", "must be finite and >= 0");
        o.num_components = k;
        o.max_iterations = max_iterations;
        o.weight_tolerance = tolerance;
        o.em.regularization = reg;
        o.em.init_regularization = reg;
        py::gil_scoped_release release;
        return rlfd::learn_dtw_weights(demos, o);
      },
      py::arg("demos"), py::kw_only(), py::arg("n_components") = 5, py::arg("max_iterations") = 10,
      py::arg("weight_tolerance") = 1e-3, py::arg("regularization") = 1e-6, py::arg("band") = py::none(),
      py::arg("widen_band") = true, py::arg("num_threads") = 0,
      "The learned-weights loop (Eqs. 1-3 iterated) on pose demonstrations (n_d, 8) with increasing time: equal "
      "weights -> reference (Eq. 3) -> alignment -> a GMM of n_components on [phase, position, rotation vector] "
      "and GMR -> new weights from the GMR inverse covariance (Eq. 2); until the reference is unchanged and the "
      "weights change less than weight_tolerance, or max_iterations rounds. The GIL is released. Returns "
      "DtwLearnedWeights.");
}

}  // namespace rlfd_python
