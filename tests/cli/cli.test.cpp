// The `rlfd` command-line tool, tested through the executable (path in RLFD_CLI_PATH) against independent
// oracles: KDL's YuMi poses and Jacobians, pbdlib's EM and TP-GMR results, a naive DTW recursion.
#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"

#include "cli_run.hpp"
#include "support/peer_data.hpp"

#include <cmath>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

namespace {

using Run = rlfd::test::CliRun;
using rlfd::test::rlfd_cli;
using rlfd::test::write_text;

std::string peer_dir() { return RLFD_PEER_DATA_DIR; }

bool have_peer(const std::string& sub) {
  if (peer_dir().empty() || !std::filesystem::exists(peer_dir() + "/" + sub)) {
    rlfd::test::peer_data_missing(sub);
    return false;
  }
  return true;
}

/// The plain O(NM) DTW recursion with Euclidean local cost, written independently of the library.
double naive_dtw(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::Index n = a.rows(), m = b.rows();
  Eigen::MatrixXd D = Eigen::MatrixXd::Constant(n + 1, m + 1, std::numeric_limits<double>::infinity());
  D(0, 0) = 0;
  for (Eigen::Index i = 1; i <= n; ++i)
    for (Eigen::Index j = 1; j <= m; ++j)
      D(i, j) = (a.row(i - 1) - b.row(j - 1)).norm() + std::min({D(i - 1, j - 1), D(i - 1, j), D(i, j - 1)});
  return D(n, m);
}

}  // namespace

TEST_CASE("rlfd --help and every subcommand's --help", "[cli]") {
  const Run top = rlfd_cli("--help");
  CHECK(top.exit_code == 0);
  for (const char* sub : {"fk", "dtw", "align", "gmm-fit", "tpgmm-fit", "reproduce", "esf", "simulate"}) {
    CHECK_THAT(top.out, Catch::Contains(sub));
    const Run help = rlfd_cli(std::string(sub) + " --help");
    CHECK(help.exit_code == 0);
    CHECK_THAT(help.out, Catch::Contains(std::string("usage: rlfd ") + sub));
  }
  const Run unknown = rlfd_cli("frobnicate");
  CHECK(unknown.exit_code == 2);
  CHECK_THAT(unknown.err, Catch::Contains("unknown subcommand 'frobnicate'"));
  const Run bad_option = rlfd_cli("fk --arm yumi-left --colour red 0 0 0 0 0 0 0");
  CHECK(bad_option.exit_code == 2);
  CHECK_THAT(bad_option.err, Catch::Contains("unknown option '--colour'"));
}

TEST_CASE("rlfd fk agrees with the KDL reference rows", "[cli][fk]") {
  for (const std::string variant : {"urdf_left", "abb_right"}) {
    const auto table = rlfd::read_csv(std::string(RLFD_TEST_DATA_DIR) + "/yumi/reference_configs_" + variant + ".csv");
    const std::string arm = variant.find("left") != std::string::npos ? "yumi-left" : "yumi-right";
    const std::string geometry = variant.substr(0, variant.find('_'));
    for (Eigen::Index r = 0; r < 5; ++r) {
      std::string q;
      for (int j = 0; j < 7; ++j) q += ' ' + rlfd::format_number(table.values(r, 1 + j));
      for (const std::string frame : {"tcp", "tool0"}) {
        const Run run =
            rlfd_cli("fk --arm " + arm + " --geometry " + geometry + " --frame " + frame + " --jacobian" + q);
        REQUIRE(run.exit_code == 0);
        const Eigen::Index base = table.column(frame + "_x");
        for (int k = 0; k < 3; ++k)
          CHECK(run.number("position", static_cast<std::size_t>(k)) == Approx(table.values(r, base + k)).margin(1e-10));
        for (int k = 0; k < 4; ++k)
          CHECK(run.number("quaternion", static_cast<std::size_t>(k)) ==
                Approx(table.values(r, base + 3 + k)).margin(1e-10));
        if (frame == "tcp") {
          for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 7; ++j)
              CHECK(run.number("jacobian_row_" + std::to_string(i + 1), static_cast<std::size_t>(j)) ==
                    Approx(table.values(r, table.column("J_" + std::to_string(i) + "_" + std::to_string(j))))
                        .margin(1e-9));
        }
      }
    }
  }
  const Run json = rlfd_cli("fk --arm yumi-left --json 0 0 0 0 0 0 0");
  CHECK(json.exit_code == 0);
  CHECK_THAT(json.out, Catch::StartsWith("{\"arm\":\"yumi-left\"") && Catch::Contains("\"position\":["));
  CHECK_THAT(rlfd_cli("fk --arm yumi-left 0 0 0").err, Catch::Contains("expected 7 joint angles"));
  CHECK_THAT(rlfd_cli("fk --arm yumi-left 0 0 0 0 0 0 x").err,
             Catch::Contains("joint angle Q7: expected a finite number"));
  CHECK_THAT(rlfd_cli("fk --arm abb 0 0 0 0 0 0 0").err, Catch::Contains("--arm must be yumi-left or yumi-right"));
}

TEST_CASE("rlfd dtw agrees with the naive recursion and writes the path", "[cli][dtw]") {
  const rlfd::test::TempDir dir;
  std::mt19937 rng(3);
  std::normal_distribution<double> normal;
  const Eigen::MatrixXd a = Eigen::MatrixXd::NullaryExpr(37, 3, [&] { return normal(rng); });
  const Eigen::MatrixXd b = Eigen::MatrixXd::NullaryExpr(29, 3, [&] { return normal(rng); });
  rlfd::write_csv(dir.file("a.csv"), {"x", "y", "z"}, a);
  rlfd::write_csv(dir.file("b.csv"), {"x", "y", "z"}, b);
  const Run run = rlfd_cli("dtw " + dir.file("a.csv") + " " + dir.file("b.csv") + " --path " + dir.file("path.csv"));
  REQUIRE(run.exit_code == 0);
  CHECK(run.number("cost") == Approx(naive_dtw(a, b)).epsilon(1e-12));
  const auto path = rlfd::read_csv(dir.file("path.csv"));
  CHECK(static_cast<double>(path.values.rows()) == run.number("path_length"));
  CHECK(path.values(0, 0) == 0);
  CHECK(path.values(path.values.rows() - 1, 0) == 36);
  CHECK(path.values(path.values.rows() - 1, 1) == 28);
  // Weights w scale the squared differences: the same as DTW on sqrt(w)-scaled inputs.
  const Eigen::Vector3d w(4.0, 0.25, 1.0);
  const Run weighted = rlfd_cli("dtw " + dir.file("a.csv") + " " + dir.file("b.csv") + " --weights 4,0.25,1");
  REQUIRE(weighted.exit_code == 0);
  const Eigen::RowVector3d s = w.cwiseSqrt().transpose();
  CHECK(weighted.number("cost") ==
        Approx(naive_dtw(a.array().rowwise() * s.array(), b.array().rowwise() * s.array())).epsilon(1e-12));
  CHECK_THAT(rlfd_cli("dtw " + dir.file("a.csv")).err, Catch::Contains("expected two files"));
  CHECK_THAT(rlfd_cli("dtw " + dir.file("a.csv") + " " + dir.file("b.csv") + " --weights 1,2").err,
             Catch::Contains("--weights has 2 values for 3 columns"));
}

TEST_CASE("rlfd align writes aligned pose demonstrations and weights", "[cli][align]") {
  const rlfd::test::TempDir dir;
  std::string files;
  for (int d = 0; d < 4; ++d) {
    const int n = 60 + 7 * d;
    Eigen::MatrixXd demo(n, 8);
    for (int k = 0; k < n; ++k) {
      const double s = static_cast<double>(k) / (n - 1), warped = std::pow(s, 1.0 + 0.2 * d);
      const double angle = 1.2 * warped;
      demo.row(k) << s * 2.0, 0.3 + 0.2 * warped, 0.1 * std::sin(3 * warped), 0.2, std::cos(angle / 2), 0,
          std::sin(angle / 2), 0;
    }
    const std::string path = dir.file("demo" + std::to_string(d) + ".csv");
    rlfd::write_csv(path, {"t", "x", "y", "z", "qw", "qx", "qy", "qz"}, demo);
    files += ' ' + path;
  }
  const Run run = rlfd_cli("align --out " + dir.file("aligned") + " --components 3" + files);
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  const double reference = run.number("reference");
  CHECK(reference >= 1);
  CHECK(reference <= 4);
  // The reference minimises the summed DTW cost (Eq. 3).
  double best = 1e300;
  for (int k = 1; k <= 4; ++k) best = std::min(best, run.number("similarity_" + std::to_string(k)));
  CHECK(run.number("similarity_" + rlfd::format_number(reference)) == best);
  const int ref_len = 60 + 7 * (static_cast<int>(reference) - 1);
  for (int k = 1; k <= 4; ++k) {
    const auto aligned = rlfd::read_csv(dir.file("aligned/aligned_" + std::to_string(k) + ".csv"));
    CHECK(aligned.values.rows() == ref_len);
  }
  const auto weights = rlfd::read_csv(dir.file("aligned/weights.csv"));
  REQUIRE(weights.values.rows() == ref_len);
  for (Eigen::Index n = 0; n < weights.values.rows(); ++n) {
    CHECK(weights.values(n, 1) + weights.values(n, 2) == Approx(1.0));
  }
  // A non-unit quaternion is refused with its line, and nothing is written.
  write_text(dir.file("bad.csv"), "t,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0\n1,0,0,0,2,0,0,0\n");
  const Run bad = rlfd_cli("align --out " + dir.file("never") + files + " " + dir.file("bad.csv"));
  CHECK(bad.exit_code == 1);
  CHECK_THAT(bad.err, Catch::Contains("bad.csv:3: the quaternion (qw,qx,qy,qz) has norm 2"));
  CHECK_FALSE(std::filesystem::exists(dir.file("never")));
}

TEST_CASE("rlfd gmm-fit with pbdlib's time init reproduces pbdlib's EM (gmr01)", "[cli][gmm-fit][pbdlib]") {
  if (!have_peer("pbdlib-oracle/gmr01")) return;
  const std::string data = peer_dir() + "/pbdlib-oracle/gmr01";
  const rlfd::test::TempDir dir;
  const Run run = rlfd_cli("gmm-fit " + data +
                           "/demos.csv --columns t,x1,x2 --components 4 --init time-pbdlib --reg 1e-4 "
                           "--tol 1e-4 --min-iterations 6 --max-iterations 99 --out " +
                           dir.file("g.model"));
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.number("iterations") == 33);
  CHECK(run.values.at("status").at(0) == "converged");
  const auto expected = rlfd::read_csv(data + "/model_em.csv");
  const rlfd::ModelFile model = rlfd::load_model(dir.file("g.model"));
  REQUIRE(model.num_components() == 4);
  CHECK(model.settings.columns == std::vector<std::string>{"t", "x1", "x2"});
  for (int i = 0; i < 4; ++i) {
    CHECK(model.priors(i) == Approx(expected.values(i, 1)).epsilon(1e-8));
    const auto ui = static_cast<std::size_t>(i);
    for (int d = 0; d < 3; ++d) CHECK(model.means[ui][0](d) == Approx(expected.values(i, 2 + d)).epsilon(1e-8));
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        CHECK(model.covariances[ui][0](r, c) == Approx(expected.values(i, 5 + 3 * r + c)).epsilon(1e-8).margin(1e-12));
  }
  // BIC by hand from the printed log-likelihood: n_params = (K-1) + K (D + D(D+1)/2) = 3 + 4*9.
  CHECK(run.number("bic") == Approx(-2 * run.number("log_likelihood") + 39 * std::log(1000.0)).epsilon(1e-12));
  const Run sweep =
      rlfd_cli("gmm-fit " + data + "/demos.csv --columns t,x1,x2 --components auto:1-4 --init time-pbdlib --reg 1e-4");
  REQUIRE(sweep.exit_code == 0);
  double best = 1e300;
  for (int k = 1; k <= 4; ++k) best = std::min(best, sweep.number("bic_" + std::to_string(k)));
  CHECK(sweep.number("bic") == best);
}

TEST_CASE("rlfd tpgmm-fit and reproduce match pbdlib's TP-GMR (tpgmr01)", "[cli][tpgmm-fit][reproduce][pbdlib]") {
  if (!have_peer("pbdlib-oracle/tpgmr01")) return;
  const std::string data = peer_dir() + "/pbdlib-oracle/tpgmr01";
  const rlfd::test::TempDir dir;
  const auto demos = rlfd::read_csv(data + "/demos.csv");
  std::string files;
  for (int d = 1; d <= 4; ++d) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index r = 0; r < demos.values.rows(); ++r)
      if (demos.values(r, 0) == d) rows.push_back(r);
    Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()), 3);
    for (std::size_t k = 0; k < rows.size(); ++k)
      m.row(static_cast<Eigen::Index>(k)) = demos.values.block(rows[k], 2, 1, 3);
    const std::string path = dir.file("demo" + std::to_string(d) + ".csv");
    rlfd::write_csv(path, {"t", "x1", "x2"}, m);
    files += ' ' + path;
  }
  const Run fit = rlfd_cli("tpgmm-fit --frames " + data +
                           "/frames.csv --components 3 --init time-pbdlib --reg 1e-4 "
                           "--tol 1e-5 --min-iterations 6 --max-iterations 99 --out " +
                           dir.file("tp.model") + files);
  INFO(fit.err);
  REQUIRE(fit.exit_code == 0);
  CHECK(fit.number("frames") == 2);
  CHECK(fit.number("avg_log_likelihood") == Approx(1.9794047849336778).epsilon(1e-9));
  // Reproduce for the 8 frame sets (4 training, 4 new): product of Gaussians, then GMR (pbdlib: reg 1e-8).
  const auto frames = rlfd::read_csv(data + "/repro_frames.csv");
  const auto expected = rlfd::read_csv(data + "/repro_product_then_gmr.csv");
  for (int r = 1; r <= 8; ++r) {
    std::vector<Eigen::Index> rows;
    for (Eigen::Index k = 0; k < frames.values.rows(); ++k)
      if (frames.values(k, 0) == r) rows.push_back(k);
    Eigen::MatrixXd f(static_cast<Eigen::Index>(rows.size()), frames.values.cols());
    for (std::size_t k = 0; k < rows.size(); ++k) f.row(static_cast<Eigen::Index>(k)) = frames.values.row(rows[k]);
    f.col(0).setOnes();
    std::vector<std::string> names = frames.columns;
    names[0] = "demo";
    rlfd::write_csv(dir.file("frames.csv"), names, f);
    // The times of this reproduction, from pbdlib's output.
    std::vector<double> times;
    std::vector<Eigen::Index> exp_rows;
    for (Eigen::Index k = 0; k < expected.values.rows(); ++k)
      if (expected.values(k, 0) == r) {
        times.push_back(expected.values(k, 2));
        exp_rows.push_back(k);
      }
    rlfd::write_csv(dir.file("t.csv"), {"t"},
                    Eigen::Map<const Eigen::VectorXd>(times.data(), static_cast<Eigen::Index>(times.size())));
    const Run rep = rlfd_cli("reproduce " + dir.file("tp.model") + " --frames " + dir.file("frames.csv") + " --times " +
                             dir.file("t.csv") + " --reg 1e-8 --full-cov --out " + dir.file("traj.csv"));
    INFO("reproduction " << r << ": " << rep.err);
    REQUIRE(rep.exit_code == 0);
    const auto traj = rlfd::read_csv(dir.file("traj.csv"));
    REQUIRE(traj.values.rows() == static_cast<Eigen::Index>(times.size()));
    double worst = 0;
    for (std::size_t k = 0; k < exp_rows.size(); ++k) {
      const Eigen::Index e = exp_rows[k], t = static_cast<Eigen::Index>(k);
      for (int c = 0; c < 6; ++c) {  // mu1 mu2 S11 S12 S21 S22
        const double want = expected.values(e, 3 + c), got = traj.values(t, 1 + c);
        worst = std::max(worst, std::abs(got - want) / (1e-12 + std::abs(want)));
      }
    }
    CHECK(worst < 1e-9);
  }
}

TEST_CASE("malformed inputs give one clear message, a non-zero exit and no output", "[cli][errors]") {
  const rlfd::test::TempDir dir;
  const std::string out = dir.file("model.out");
  auto fit = [&](const std::string& csv_text, const std::string& extra = "--components 2") {
    write_text(dir.file("in.csv"), csv_text);
    return rlfd_cli("gmm-fit " + dir.file("in.csv") + " " + extra + " --out " + out);
  };
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases = {
      {"", "empty file"},
      {"t,x\n", "expected at least 1 data row"},
      {"t,x\n0,1\n1\n", "in.csv:3:1: expected 2 columns as in the header, got 1"},
      {"t,x\n0,1\n1,abc\n", "in.csv:3:3: expected a number in column 'x', got 'abc'"},
      {"t,x\n0,1\n1,nan\n", "NaN and infinities are not accepted"},
      {"t,x\n0,1\n", "1 samples are too few for 2 components"},
  };
  for (const auto& c : cases) {
    const Run run = fit(c.text);
    INFO(c.text);
    CHECK(run.exit_code == 1);
    CHECK_THAT(run.err, Catch::Contains(c.expected));
    CHECK(run.out.empty());
    CHECK_FALSE(std::filesystem::exists(out));
  }
  const Run missing = rlfd_cli("gmm-fit " + dir.file("nope.csv") + " --components 2");
  CHECK(missing.exit_code == 1);
  CHECK_THAT(missing.err, Catch::Contains("nope.csv: cannot open the file for reading"));
  CHECK_THAT(fit("t,x\n0,1\n", "--components two").err, Catch::Contains("--components: expected a whole number"));

  // Models: truncated, wrong version.
  write_text(dir.file("m.model"), "rlfd-model 1\ntype gmm\ndim 2\nframes 1\ncomponents 1\ninput_dims 0\n");
  const Run truncated = rlfd_cli("reproduce " + dir.file("m.model") + " --steps 5 --out " + dir.file("traj.csv"));
  CHECK(truncated.exit_code == 1);
  CHECK_THAT(truncated.err, Catch::Contains("m.model:6: the file ends early"));
  write_text(dir.file("v.model"), "rlfd-model 7\n");
  const Run version = rlfd_cli("reproduce " + dir.file("v.model") + " --steps 5 --out " + dir.file("traj.csv"));
  CHECK(version.exit_code == 1);
  CHECK_THAT(version.err, Catch::Contains("unsupported model format version 7"));
  CHECK_FALSE(std::filesystem::exists(dir.file("traj.csv")));
}
