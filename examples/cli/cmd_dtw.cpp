// rlfd dtw (one pair) and rlfd align (the paper's learned-weights loop over pose demonstrations).
#include "args.hpp"
#include "cli_data.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/io/csv.hpp"
#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/dtw_weights.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace rlfd_cli {
namespace {

const std::vector<std::string> kPoseColumns = {"t", "x", "y", "z", "qw", "qx", "qy", "qz"};

/// A pose demonstration (8 × N) from a CSV file with the columns t,x,y,z,qw,qx,qy,qz (any order, extra allowed).
Eigen::MatrixXd read_pose_demo(const std::string& path) {
  const rlfd::CsvTable table = rlfd::read_csv(path);
  const Eigen::MatrixXd demo = samples_of(table, kPoseColumns);
  for (Eigen::Index n = 0; n < demo.cols(); ++n) {
    const double norm = demo.col(n).segment<4>(4).norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      throw std::runtime_error(path + ":" + std::to_string(table.line_numbers[static_cast<std::size_t>(n)]) +
                               ": the quaternion (qw,qx,qy,qz) has norm " + rlfd::format_number(norm) + ", expected 1");
    }
    if (n > 0 && !(demo(0, n) > demo(0, n - 1))) {
      throw std::runtime_error(path + ":" + std::to_string(table.line_numbers[static_cast<std::size_t>(n)]) +
                               ": time t must increase from row to row");
    }
  }
  return demo;
}

rlfd::DtwOptions dtw_options(const Args& args) {
  rlfd::DtwOptions o;
  if (args.has("band")) {
    o.band = args.integer("band", -1);
    if (o.band < 0) throw UsageError("--band must be >= 0");
  }
  return o;
}

}  // namespace

int run_dtw(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("dtw", tokens, {"band", "weights", "path"}, {"pose", "json"});
  if (args.positionals().size() != 2) throw UsageError("expected two files A.csv B.csv");
  const rlfd::DtwOptions options = dtw_options(args);
  rlfd::DtwResult<double> result;
  if (args.flag("pose")) {
    if (args.has("weights"))
      throw UsageError("--weights is for the Euclidean cost; --pose uses equal alpha = beta = 0.5");
    const Eigen::MatrixXd a = read_pose_demo(args.positionals()[0]);
    const Eigen::MatrixXd b = read_pose_demo(args.positionals()[1]);
    const Eigen::VectorXd half = Eigen::VectorXd::Constant(a.cols(), 0.5);
    result = rlfd::dtw_pose<double>(a, b, half, half, options);
  } else {
    const rlfd::CsvTable ta = rlfd::read_csv(args.positionals()[0]);
    const rlfd::CsvTable tb = rlfd::read_csv(args.positionals()[1]);
    if (ta.columns.size() != tb.columns.size()) {
      throw std::runtime_error(tb.source + " has " + std::to_string(tb.columns.size()) + " columns, " + ta.source +
                               " has " + std::to_string(ta.columns.size()));
    }
    Eigen::VectorXd weights;
    if (args.has("weights")) {
      const auto list = split_list(args.value("weights"));
      if (list.size() != ta.columns.size()) {
        throw UsageError("--weights has " + std::to_string(list.size()) + " values for " +
                         std::to_string(ta.columns.size()) + " columns");
      }
      weights.resize(static_cast<Eigen::Index>(list.size()));
      for (std::size_t i = 0; i < list.size(); ++i) {
        weights(static_cast<Eigen::Index>(i)) = Args::parse_number(list[i], "--weights value " + std::to_string(i + 1));
        if (weights(static_cast<Eigen::Index>(i)) < 0) throw UsageError("--weights must be >= 0");
      }
    }
    result = rlfd::dtw_euclidean<double>(samples_of(ta), samples_of(tb), options, weights);
  }
  Summary s;
  s.add("cost", result.cost);
  s.add("path_length", static_cast<long>(result.path.size()));
  if (args.has("path")) {
    Eigen::MatrixXd rows(static_cast<Eigen::Index>(result.path.size()), 2);
    for (std::size_t k = 0; k < result.path.size(); ++k) {
      rows(static_cast<Eigen::Index>(k), 0) = static_cast<double>(result.path[k].i);
      rows(static_cast<Eigen::Index>(k), 1) = static_cast<double>(result.path[k].j);
    }
    rlfd::write_csv(args.value("path"), {"i", "j"}, rows);
    s.add("path", args.value("path"));
  }
  s.print(out, args.flag("json"));
  return 0;
}

int run_align(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("align", tokens, {"out", "band", "max-iterations", "components", "threads"}, {"json"});
  const std::string dir = args.required("out");
  if (args.positionals().size() < 2) throw UsageError("expected two or more DEMO.csv");
  std::vector<Eigen::MatrixXd> demos;
  for (const auto& path : args.positionals()) demos.push_back(read_pose_demo(path));
  rlfd::DtwLearnedWeightsOptions<double> options;
  options.batch.dtw = dtw_options(args);
  options.max_iterations = static_cast<int>(args.integer("max-iterations", options.max_iterations));
  options.num_components = static_cast<int>(args.integer("components", options.num_components));
  options.batch.num_threads = static_cast<int>(args.integer("threads", 0));
  if (options.max_iterations < 1) throw UsageError("--max-iterations must be >= 1");
  if (options.num_components < 1) throw UsageError("--components must be >= 1");
  const auto result = rlfd::learn_dtw_weights<double>(demos, options);

  // Everything is computed before anything is written; each file is written atomically.
  std::filesystem::create_directories(dir);
  for (std::size_t k = 0; k < result.aligned.size(); ++k) {
    rlfd::write_csv((std::filesystem::path(dir) / ("aligned_" + std::to_string(k + 1) + ".csv")).string(), kPoseColumns,
                    result.aligned[k].transpose());
  }
  const Eigen::MatrixXd& ref = demos[static_cast<std::size_t>(result.reference)];
  Eigen::MatrixXd weights(ref.cols(), 3);
  weights.col(0) = ref.row(0).transpose();
  weights.col(1) = result.alpha;
  weights.col(2) = result.beta;
  rlfd::write_csv((std::filesystem::path(dir) / "weights.csv").string(), {"t", "alpha", "beta"}, weights);

  Summary s;
  s.add("reference", static_cast<long>(result.reference + 1));
  for (Eigen::Index k = 0; k < result.similarity.size(); ++k) {
    s.add("similarity_" + std::to_string(k + 1), result.similarity(k));
  }
  s.add("iterations", result.iterations);
  s.add("status", result.status == rlfd::DtwLearnedWeightsStatus::kConverged ? "converged" : "max_iterations");
  s.add("out", dir);
  s.print(out, args.flag("json"));
  return 0;
}

}  // namespace rlfd_cli
