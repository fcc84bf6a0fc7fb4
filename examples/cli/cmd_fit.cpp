// rlfd gmm-fit and rlfd tpgmm-fit: EM with a given K, or K chosen by BIC; the model saved for `reproduce`.
#include "args.hpp"
#include "cli_data.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

namespace rlfd_cli {
namespace {

struct ComponentChoice {
  bool automatic = false;
  int k_min = 1;
  int k_max = 10;
};

ComponentChoice parse_components(const std::string& text) {
  ComponentChoice c;
  if (text.rfind("auto", 0) == 0) {
    c.automatic = true;
    if (text.size() > 4) {
      const auto dash = text.find('-', 5);
      if (text[4] != ':' || dash == std::string::npos) {
        throw UsageError("--components: expected K, auto or auto:KMIN-KMAX, got '" + text + "'");
      }
      c.k_min = static_cast<int>(Args::parse_integer(text.substr(5, dash - 5), "--components KMIN"));
      c.k_max = static_cast<int>(Args::parse_integer(text.substr(dash + 1), "--components KMAX"));
      if (c.k_min < 1 || c.k_max < c.k_min)
        throw UsageError("--components: need 1 <= KMIN <= KMAX, got '" + text + "'");
    }
    return c;
  }
  c.k_min = c.k_max = static_cast<int>(Args::parse_integer(text, "--components"));
  if (c.k_min < 1) throw UsageError("--components must be at least 1, got '" + text + "'");
  return c;
}

rlfd::EmOptions<double> em_options(const Args& args) {
  rlfd::EmOptions<double> o;
  const std::string init = args.value("init", "kmeans");
  if (init == "kmeans") {
    o.init = rlfd::EmInit::kKmeans;
  } else if (init == "time") {
    o.init = rlfd::EmInit::kTimeBins;
  } else if (init == "time-pbdlib") {
    o.init = rlfd::EmInit::kTimeBinsPbdlib;
  } else {
    throw UsageError("--init must be kmeans, time or time-pbdlib, got '" + init + "'");
  }
  const long seed = args.integer("seed", 1);
  if (seed < 0) throw UsageError("--seed must be >= 0");
  o.seed = static_cast<std::uint64_t>(seed);
  o.regularization = args.number("reg", o.regularization);
  o.init_regularization = args.number("init-reg", o.regularization);
  o.tolerance = args.number("tol", o.tolerance);
  o.max_iterations = static_cast<int>(args.integer("max-iterations", o.max_iterations));
  o.min_iterations = static_cast<int>(args.integer("min-iterations", o.min_iterations));
  if (o.regularization < 0 || o.init_regularization < 0) throw UsageError("--reg and --init-reg must be >= 0");
  if (o.tolerance < 0) throw UsageError("--tol must be >= 0");
  if (o.max_iterations < 1 || o.min_iterations < 0 || o.min_iterations > o.max_iterations) {
    throw UsageError("need 0 <= --min-iterations <= --max-iterations and --max-iterations >= 1");
  }
  return o;
}

const char* status_name(rlfd::EmStatus s) {
  switch (s) {
    case rlfd::EmStatus::kConverged: return "converged";
    case rlfd::EmStatus::kMaxIterations: return "max_iterations";
    case rlfd::EmStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

void add_fit_summary(Summary& s, int K, const rlfd::EmResult<double>& r, double bic) {
  s.add("components", K);
  s.add("log_likelihood", r.log_likelihood);
  s.add("avg_log_likelihood", r.average_log_likelihood);
  s.add("bic", bic);
  s.add("iterations", r.iterations);
  s.add("status", status_name(r.status));
}

void add_curve(Summary& s, const rlfd::BicCurve<double>& curve) {
  for (std::size_t i = 0; i < curve.num_components.size(); ++i) {
    s.add("bic_" + std::to_string(curve.num_components[i]), curve.bic[i]);
  }
}

/// Fits with the given K, or sweeps K and keeps the lowest BIC; returns the BIC of the kept fit.
/// `fit_k(K)` fits one K, `select(kmin, kmax)` sweeps, `n_params(K)` counts free parameters, n samples.
template <typename Fit, typename FitK, typename Select, typename Params>
double fit_or_select(const ComponentChoice& choice, FitK&& fit_k, Select&& select, Params&& n_params, Eigen::Index n,
                     Fit& fit, rlfd::BicCurve<double>& curve) {
  if (choice.automatic) {
    auto selection = select(choice.k_min, choice.k_max);
    fit = std::move(selection.best);
    curve = std::move(selection.curve);
    return curve.bic[curve.best_index];
  }
  fit = fit_k(choice.k_min);
  return rlfd::bic(fit.result.log_likelihood, n_params(choice.k_min), n);
}

const std::set<std::string> kFitOptions = {"components",     "init",           "seed", "reg",     "init-reg", "tol",
                                           "max-iterations", "min-iterations", "out",  "columns", "frames"};

}  // namespace

int run_gmm_fit(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("gmm-fit", tokens, kFitOptions, {"json"});
  if (args.has("frames")) throw UsageError("--frames belongs to tpgmm-fit");
  if (args.positionals().size() != 1) throw UsageError("expected one DATA.csv");
  const ComponentChoice choice = parse_components(args.required("components"));
  const rlfd::EmOptions<double> options = em_options(args);
  const rlfd::CsvTable table = rlfd::read_csv(args.positionals()[0]);
  const std::vector<std::string> columns =
      args.has("columns") ? split_list(args.value("columns")) : std::vector<std::string>{};
  const Eigen::MatrixXd data = samples_of(table, columns);
  if (data.cols() < choice.k_max) {
    throw std::runtime_error(table.source + ": " + std::to_string(data.cols()) + " samples are too few for " +
                             std::to_string(choice.k_max) + " components");
  }
  Summary s;
  rlfd::GmmFit<double> fit;
  rlfd::BicCurve<double> curve;
  const double bic = fit_or_select(
      choice, [&](int k) { return rlfd::fit_gmm(data, k, options); },
      [&](int kmin, int kmax) { return rlfd::select_gmm_components(data, kmin, kmax, options); },
      [&](int k) { return rlfd::mixture_num_parameters(k, static_cast<int>(data.rows())); }, data.cols(), fit, curve);
  add_fit_summary(s, fit.model.num_components(), fit.result, bic);
  if (choice.automatic) add_curve(s, curve);
  if (args.has("out")) {
    rlfd::ModelSettings settings;
    settings.columns = names_of(table, columns);
    settings.regularization = options.regularization;
    settings.input_min = {data.row(0).minCoeff()};
    settings.input_max = {data.row(0).maxCoeff()};
    rlfd::save_model(args.value("out"), rlfd::to_model_file(fit.model, settings));
    s.add("model", args.value("out"));
  }
  s.print(out, args.flag("json"));
  return fit.result.status == rlfd::EmStatus::kDegenerate ? 1 : 0;
}

int run_tpgmm_fit(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("tpgmm-fit", tokens, kFitOptions, {"json"});
  if (args.positionals().empty()) throw UsageError("expected one or more DEMO.csv");
  const ComponentChoice choice = parse_components(args.value("components", "auto"));
  const std::string model_path = args.required("out");
  const rlfd::EmOptions<double> options = em_options(args);
  const std::vector<std::string> columns =
      args.has("columns") ? split_list(args.value("columns")) : std::vector<std::string>{};

  std::vector<Eigen::MatrixXd> demos;
  std::vector<std::string> names;
  for (const auto& path : args.positionals()) {
    const rlfd::CsvTable table = rlfd::read_csv(path);
    demos.push_back(samples_of(table, columns));
    if (names.empty()) {
      names = names_of(table, columns);
    } else if (names_of(table, columns) != names) {
      throw std::runtime_error(path + ": its columns differ from those of " + args.positionals()[0]);
    }
  }
  const int dim = static_cast<int>(demos[0].rows());
  bool pose_layout = false;
  const auto frames = read_frames(args.required("frames"), static_cast<int>(demos.size()), dim, pose_layout);
  const std::size_t P = frames[0].size();
  // The data seen from each frame, A_p⁻¹(x − b_p), all demonstrations side by side.
  std::vector<Eigen::MatrixXd> frame_data(P);
  Eigen::Index total = 0;
  for (const auto& d : demos) total += d.cols();
  for (std::size_t p = 0; p < P; ++p) {
    frame_data[p].resize(dim, total);
    Eigen::Index col = 0;
    for (std::size_t m = 0; m < demos.size(); ++m) {
      frame_data[p].middleCols(col, demos[m].cols()) = frames[m][p].to_local(demos[m]);
      col += demos[m].cols();
    }
  }
  if (total < choice.k_max) {
    throw std::runtime_error(std::to_string(total) + " samples are too few for " + std::to_string(choice.k_max) +
                             " components");
  }
  rlfd::TpgmmFit<double> fit;
  rlfd::BicCurve<double> curve;
  const double bic = fit_or_select(
      choice, [&](int k) { return rlfd::fit_tpgmm(frame_data, k, options); },
      [&](int kmin, int kmax) { return rlfd::select_tpgmm_components(frame_data, kmin, kmax, options); },
      [&](int k) { return rlfd::mixture_num_parameters(k, dim, static_cast<int>(P)); }, total, fit, curve);
  Summary s;
  add_fit_summary(s, fit.model.num_components(), fit.result, bic);
  s.add("frames", static_cast<int>(P));
  if (choice.automatic) add_curve(s, curve);
  rlfd::ModelSettings settings;
  settings.columns = names;
  settings.regularization = options.regularization;
  settings.input_min = {demos[0].row(0).minCoeff()};
  settings.input_max = {demos[0].row(0).maxCoeff()};
  for (const auto& d : demos) {
    settings.input_min[0] = std::min(settings.input_min[0], d.row(0).minCoeff());
    settings.input_max[0] = std::max(settings.input_max[0], d.row(0).maxCoeff());
  }
  settings.frame_layout = pose_layout ? rlfd::FrameLayout::kPose : rlfd::FrameLayout::kAffine;
  rlfd::save_model(model_path, rlfd::to_model_file(fit.model, settings));
  s.add("model", model_path);
  s.print(out, args.flag("json"));
  return fit.result.status == rlfd::EmStatus::kDegenerate ? 1 : 0;
}

}  // namespace rlfd_cli
