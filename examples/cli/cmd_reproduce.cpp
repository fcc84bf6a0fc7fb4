// rlfd reproduce: the saved TP-GMM mapped to new frames (product of Gaussians, Eq. 4), then GMR over time.
#include "args.hpp"
#include "cli_data.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/learn/tpgmm_product.hpp"

#include <string>
#include <vector>

namespace rlfd_cli {

int run_reproduce(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("reproduce", tokens, {"frames", "steps", "times", "out", "reg"}, {"full-cov", "json"});
  if (args.positionals().size() != 1) throw UsageError("expected one MODEL file");
  if (args.has("steps") == args.has("times")) throw UsageError("give exactly one of --steps N and --times T.csv");
  const std::string out_path = args.required("out");
  const std::string model_path = args.positionals()[0];
  const rlfd::ModelFile file = rlfd::load_model(model_path);
  const int D = file.dim;
  const std::vector<int>& inputs = file.settings.input_dims;
  if (inputs.size() != 1)
    throw std::runtime_error(model_path + ": reproduce needs a model with one input dimension (time)");
  std::vector<int> outputs;
  for (int d = 0; d < D; ++d) {
    if (d != inputs[0]) outputs.push_back(d);
  }
  if (outputs.empty()) throw std::runtime_error(model_path + ": the model has no output dimensions");

  // The inputs at which to reproduce.
  Eigen::VectorXd times;
  if (args.has("steps")) {
    const long steps = args.integer("steps", 0);
    if (steps < 1) throw UsageError("--steps must be >= 1");
    if (file.settings.input_min.empty()) {
      throw std::runtime_error(model_path + ": the model has no input_range; give --times T.csv");
    }
    times = Eigen::VectorXd::LinSpaced(steps, file.settings.input_min[0], file.settings.input_max[0]);
  } else {
    const rlfd::CsvTable t = rlfd::read_csv(args.value("times"));
    times = t.values.col(t.column("t"));
  }

  // The mixture to regress on: a GMM as it is, a TP-GMM as the product for the given frames.
  rlfd::GmrOptions<double> gmr_options;
  gmr_options.output_regularization = args.number("reg", 0.0);
  if (gmr_options.output_regularization < 0) throw UsageError("--reg must be >= 0");
  if (file.settings.frame_layout == rlfd::FrameLayout::kPose && D == 8 && inputs[0] == 0) {
    gmr_options.quaternion_output = 3;  // outputs x, y, z, qw, qx, qy, qz: re-normalise the quaternion
  }
  rlfd::GaussianMixture<double> mixture;
  if (file.type == "gmm") {
    if (args.has("frames")) throw UsageError("--frames is for a tpgmm model; " + model_path + " is a gmm");
    mixture = rlfd::gmm_from_model_file(file, model_path);
  } else {
    bool pose_layout = false;
    const auto frames = read_frames(args.required("frames"), 1, D, pose_layout);
    if (static_cast<int>(frames[0].size()) != file.frames) {
      throw std::runtime_error(args.value("frames") + ": " + std::to_string(frames[0].size()) +
                               " frames for a model with " + std::to_string(file.frames));
    }
    const rlfd::TaskParameterizedGmm<double> tpgmm = rlfd::tpgmm_from_model_file(file, model_path);
    mixture = rlfd::product_of_frames(tpgmm, frames[0]);
  }
  const rlfd::Gmr<double> gmr(mixture, inputs, outputs, gmr_options);
  auto ws = gmr.make_workspace();

  const bool full = args.flag("full-cov");
  const Eigen::Index O = static_cast<Eigen::Index>(outputs.size());
  std::vector<std::string> names;
  auto name_of = [&](int d) {
    return file.settings.columns.empty() ? "x" + std::to_string(d) : file.settings.columns[static_cast<std::size_t>(d)];
  };
  names.push_back(name_of(inputs[0]));
  for (int d : outputs) names.push_back(name_of(d));
  for (Eigen::Index r = 0; r < O; ++r) {
    for (Eigen::Index c = full ? 0 : r; c < (full ? O : r + 1); ++c) {
      names.push_back("S_" + name_of(outputs[static_cast<std::size_t>(r)]) + "_" +
                      name_of(outputs[static_cast<std::size_t>(c)]));
    }
  }
  Eigen::MatrixXd rows(times.size(), static_cast<Eigen::Index>(names.size()));
  Eigen::VectorXd x(1), mean(O);
  Eigen::MatrixXd cov(O, O);
  int failures = 0;
  for (Eigen::Index k = 0; k < times.size(); ++k) {
    x(0) = times(k);
    const rlfd::GmrStatus status = gmr.predict(x, mean, cov, ws);
    if (status != rlfd::GmrStatus::kOk) ++failures;
    rows(k, 0) = times(k);
    rows.row(k).segment(1, O) = mean.transpose();
    Eigen::Index col = 1 + O;
    for (Eigen::Index r = 0; r < O; ++r) {
      for (Eigen::Index c = full ? 0 : r; c < (full ? O : r + 1); ++c) rows(k, col++) = cov(r, c);
    }
  }
  if (failures > 0) {
    throw std::runtime_error(std::to_string(failures) + " of " + std::to_string(times.size()) +
                             " time steps had no active component (inputs far outside the model?); nothing written");
  }
  rlfd::write_csv(out_path, names, rows);
  Summary s;
  s.add("steps", static_cast<long>(times.size()));
  s.add("components", mixture.num_components());
  s.add("out", out_path);
  s.print(out, args.flag("json"));
  return 0;
}

}  // namespace rlfd_cli
