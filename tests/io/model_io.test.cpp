#include "rlfd/io/model_io.hpp"

#include "support/temp_dir.hpp"

#include <catch2/catch.hpp>

#include <cstring>
#include <random>
#include <string>

namespace {

/// A random valid model: K components, P frames, dimension D; covariances B Bᵀ + 0.1 I.
rlfd::ModelFile random_model(int K, int P, int D, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  rlfd::ModelFile m;
  m.type = P == 1 ? "gmm" : "tpgmm";
  m.dim = D;
  m.frames = P;
  m.priors = Eigen::VectorXd::NullaryExpr(K, [&] { return std::abs(normal(rng)) + 0.1; });
  m.priors /= m.priors.sum();
  for (int i = 0; i < K; ++i) {
    m.means.emplace_back();
    m.covariances.emplace_back();
    for (int p = 0; p < P; ++p) {
      m.means.back().push_back(Eigen::VectorXd::NullaryExpr(D, [&] { return normal(rng) * 1e3; }));
      const Eigen::MatrixXd B = Eigen::MatrixXd::NullaryExpr(D, D, [&] { return normal(rng); });
      m.covariances.back().push_back(B * B.transpose() + 0.1 * Eigen::MatrixXd::Identity(D, D));
    }
  }
  m.settings.input_dims = {0};
  m.settings.regularization = 1e-4;
  m.settings.frame_layout = P == 1 ? rlfd::FrameLayout::kNone : rlfd::FrameLayout::kAffine;
  return m;
}

bool bit_identical(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

std::string load_error(const std::string& text) {
  try {
    (void)rlfd::parse_model(text, "m.model");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("model files round-trip bit for bit", "[io][model_io]") {
  const rlfd::test::TempDir dir;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const int K = 1 + static_cast<int>(seed % 5), P = 1 + static_cast<int>(seed % 3),
              D = 1 + static_cast<int>(seed % 8);
    rlfd::ModelFile m = random_model(K, P, D, seed);
    if (seed % 2 == 0) {
      for (int d = 0; d < D; ++d) m.settings.columns.push_back("c" + std::to_string(d));
      m.settings.input_min = {-0.25};
      m.settings.input_max = {1.0 / 3.0};
    }
    const std::string path = dir.file("m" + std::to_string(seed) + ".model");
    rlfd::save_model(path, m);
    const rlfd::ModelFile back = rlfd::load_model(path);
    CHECK(back.type == m.type);
    CHECK(back.dim == D);
    CHECK(back.frames == P);
    CHECK(back.settings.columns == m.settings.columns);
    CHECK(back.settings.input_dims == m.settings.input_dims);
    CHECK(back.settings.input_min == m.settings.input_min);
    CHECK(back.settings.input_max == m.settings.input_max);
    CHECK(back.settings.frame_layout == m.settings.frame_layout);
    CHECK(back.settings.regularization == m.settings.regularization);
    REQUIRE(back.num_components() == K);
    CHECK(bit_identical(back.priors, m.priors));
    for (std::size_t i = 0; i < static_cast<std::size_t>(K); ++i) {
      for (std::size_t p = 0; p < static_cast<std::size_t>(P); ++p) {
        CHECK(bit_identical(back.means[i][p], m.means[i][p]));
        CHECK(bit_identical(back.covariances[i][p], m.covariances[i][p]));
      }
    }
    CHECK(rlfd::format_model(back) == rlfd::format_model(m));
  }
}

TEST_CASE("a GMM converts to a model file and back", "[io][model_io]") {
  const rlfd::ModelFile m = random_model(3, 1, 4, 99);
  const rlfd::GaussianMixture<double> gmm = rlfd::gmm_from_model_file(m);
  const rlfd::ModelFile again = rlfd::to_model_file(gmm, m.settings);
  CHECK(rlfd::format_model(again) == rlfd::format_model(m));
  CHECK_THROWS_WITH(rlfd::gmm_from_model_file(random_model(2, 2, 3, 1), "x.model"),
                    Catch::Contains("x.model: expected a model of type gmm, got tpgmm"));
}

TEST_CASE("a TP-GMM converts to a model file and back", "[io][model_io]") {
  const rlfd::ModelFile m = random_model(3, 2, 3, 17);
  const rlfd::TaskParameterizedGmm<double> tpgmm = rlfd::tpgmm_from_model_file(m);
  CHECK(tpgmm.num_frames() == 2);
  CHECK(tpgmm.dim() == 3);
  const rlfd::ModelFile again = rlfd::to_model_file(tpgmm, m.settings);
  CHECK(rlfd::format_model(again) == rlfd::format_model(m));
  CHECK_THROWS_WITH(rlfd::tpgmm_from_model_file(random_model(2, 1, 3, 1), "y.model"),
                    Catch::Contains("y.model: expected a model of type tpgmm, got gmm"));
}

TEST_CASE("malformed model files give one clear error each", "[io][model_io]") {
  const std::string good = rlfd::format_model(random_model(2, 2, 2, 5));
  REQUIRE(load_error(good).empty());
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    REQUIRE(at != std::string::npos);
    return s.replace(at, from.size(), to);
  };
  CHECK_THAT(load_error(""), Catch::Contains("m.model:1: empty file"));
  CHECK_THAT(load_error("hello\n"), Catch::Contains("m.model:1: expected 'rlfd-model', got 'hello'"));
  CHECK_THAT(load_error(replaced("rlfd-model 1", "rlfd-model 2")),
             Catch::Contains("unsupported model format version 2; this rlfd reads version 1"));
  CHECK_THAT(load_error(replaced("type tpgmm", "type hmm")), Catch::Contains("unknown model type 'hmm'"));
  CHECK_THAT(load_error(replaced("dim 2", "dim 0")), Catch::Contains("dim must be a whole number in 1..4096, got 0"));
  CHECK_THAT(load_error(good.substr(0, good.size() / 2)), Catch::Contains("the file ends early"));
  CHECK_THAT(load_error(replaced("end", "end extra")), Catch::Contains("unexpected text after 'end'"));
  CHECK_THAT(load_error(replaced("frame_layout affine", "frame_layout polar")),
             Catch::Contains("unknown frame_layout 'polar'"));
  CHECK_THAT(load_error(replaced("mean ", "mean x")),
             Catch::Contains("expected a mean value (a finite number), got 'x"));
  CHECK_THAT(load_error(replaced("mean ", "mean nan ")), Catch::Contains("got 'nan'"));
  CHECK_THAT(load_error(replaced("component 2", "component 3")),
             Catch::Contains("the component number must be a whole number in 1..2"));
  CHECK_THAT(load_error(replaced("input_dims 0", "input_dims 0\ninput_range 1 0")),
             Catch::Contains("input_range: min must be <= max"));
  CHECK_THAT(load_error(replaced("input_dims 0", "input_dims 0\ninput_range 1")),
             Catch::Contains("expected an input range maximum (a finite number), got 'frame_layout'"));
  CHECK_THAT(load_error(replaced("input_dims 0", "input_dims 5")),
             Catch::Contains("an input dimension must be a whole number in 0..1"));

  // Semantic checks: priors, symmetry, positive definiteness.
  rlfd::ModelFile m = random_model(2, 1, 2, 8);
  rlfd::ModelFile bad = m;
  bad.priors(0) += 0.5;
  std::string text = rlfd::format_model(m);
  {
    const std::string prior_line = "prior " + rlfd::format_number(m.priors(0));
    std::string t = text;
    t.replace(t.find(prior_line), prior_line.size(), "prior " + rlfd::format_number(m.priors(0) + 0.5));
    CHECK_THAT(load_error(t), Catch::Contains("the priors sum to") && Catch::Contains("expected 1"));
    t = text;
    t.replace(t.find(prior_line), prior_line.size(), "prior -0.5");
    CHECK_THAT(load_error(t), Catch::Contains("component 1: prior must be finite and >= 0"));
  }
  {
    rlfd::ModelFile asym = m;
    asym.covariances[0][0](0, 1) += 1.0;
    CHECK_THROWS_WITH(rlfd::format_model(asym),
                      Catch::Contains("component 1, frame 1: the covariance is not symmetric"));
    rlfd::ModelFile indefinite = m;
    indefinite.covariances[1][0] = Eigen::Matrix2d(Eigen::Vector2d(1.0, -1.0).asDiagonal());
    CHECK_THROWS_WITH(rlfd::format_model(indefinite),
                      Catch::Contains("component 2, frame 1: the covariance is not positive definite"));
    // The same checks on load: write the numbers by hand into a valid file.
    const std::string cov_text = "covariance\n";
    std::string t = rlfd::format_model(m);
    const auto second = t.find(cov_text, t.find("component 2"));
    const auto end_of_block = t.find("end");
    t = t.substr(0, second) + "covariance\n 1 0\n 0 -1\nend\n";
    (void)end_of_block;
    CHECK_THAT(load_error(t), Catch::Contains("component 2, frame 1: the covariance is not positive definite"));
  }
  CHECK_THROWS_WITH(rlfd::load_model("/nonexistent/x.model"), Catch::Contains("/nonexistent/x.model: cannot open"));
}
