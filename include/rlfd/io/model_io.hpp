#pragma once
/// \file
/// Saving and loading learned models (GMM and TP-GMM) in a versioned, human-readable text format.
/// This is how a model learned offline reaches the real-time process. docs/file-formats.md documents it.
///
///     rlfd-model 1                    <- magic word and format version
///     type gmm                        <- gmm | tpgmm
///     dim 3                           <- D, the dimension of a sample
///     frames 1                        <- P (1 for a gmm)
///     components 4                    <- K
///     columns t x1 x2                 <- optional: names of the D dimensions
///     input_dims 0                    <- the GMR input dimensions (0-based), e.g. time
///     input_range 0 2                 <- optional: min and max of each input dimension in the training data
///     frame_layout affine             <- how frames are given: none | affine | pose (8-D [t,x,y,z,qw,qx,qy,qz])
///     regularization 0.0001           <- the diagonal regularisation EM used
///     component 1                     <- then, per component (1..K):
///     prior 0.25
///     frame 1                         <-   per frame (1..P):
///     mean 0.1 0.2 0.3
///     covariance 1 0 0  0 1 0  0 0 1  <-   D*D numbers, row-major, on one or more lines
///     end
///
/// Numbers are written with std::to_chars (shortest exact text) and read with std::from_chars, so a save ->
/// load round trip gives bit-identical parameters. `#` starts a comment to the end of the line. Loading checks
/// the magic word, the version, every count and size, finiteness, priors (non-negative, summing to one),
/// symmetry and positive definiteness of every covariance, and names the file, line and problem.
/// Models are stored in double precision.

#include "rlfd/core/detail/numeric.hpp"
#include "rlfd/io/csv.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rlfd {

/// The version of the model format this library writes and reads.
inline constexpr int kModelFormatVersion = 1;

/// How a TP-GMM's task frames are given when it is used (informative for tools; a GMM says none).
enum class FrameLayout { kNone, kAffine, kPose };

/// Settings saved beside a model: what is needed to use it as it was learned.
struct ModelSettings {
  std::vector<std::string> columns;  ///< names of the D dimensions (empty = unnamed)
  std::vector<int> input_dims{0};    ///< GMR input dimensions (0-based)
  std::vector<double> input_min;     ///< per input dimension, the training data's minimum (optional)
  std::vector<double> input_max;     ///< per input dimension, the training data's maximum (optional)
  FrameLayout frame_layout = FrameLayout::kNone;
  double regularization = 0.0;  ///< the diagonal regularisation used by EM
};

/// The content of a model file: K components, each with a prior and P frame Gaussians of dimension D.
struct ModelFile {
  std::string type;                                       ///< "gmm" or "tpgmm"
  int dim = 0;                                            ///< D
  int frames = 1;                                         ///< P
  Eigen::VectorXd priors;                                 ///< K
  std::vector<std::vector<Eigen::VectorXd>> means;        ///< [component][frame], D
  std::vector<std::vector<Eigen::MatrixXd>> covariances;  ///< [component][frame], D×D
  ModelSettings settings;

  int num_components() const noexcept { return static_cast<int>(priors.size()); }
};

/// The model file as text. Throws std::invalid_argument when the content is inconsistent.
inline std::string format_model(const ModelFile& model);
/// Parses model text; `source` names it in errors (std::runtime_error with `source:line:`).
inline ModelFile parse_model(std::string_view text, const std::string& source);
/// Writes a model file atomically (nothing is left behind on failure).
inline void save_model(const std::string& path, const ModelFile& model) {
  write_file_atomically(path, format_model(model));
}
/// Reads and validates a model file.
inline ModelFile load_model(const std::string& path);

/// A GMM as a model file (type gmm, one frame).
template <typename Scalar, int Dim>
ModelFile to_model_file(const GaussianMixture<Scalar, Dim>& gmm, const ModelSettings& settings = {});
/// The GMM in a model file; throws std::invalid_argument naming the file if it is not of type gmm.
inline GaussianMixture<double> gmm_from_model_file(const ModelFile& file, const std::string& source = "model");
/// A TP-GMM as a model file (type tpgmm, P frames of frame-local Gaussians).
template <typename Scalar, int Dim>
ModelFile to_model_file(const TaskParameterizedGmm<Scalar, Dim>& tpgmm, const ModelSettings& settings = {});
/// The TP-GMM in a model file; throws std::invalid_argument naming the file if it is not of type tpgmm.
inline TaskParameterizedGmm<double> tpgmm_from_model_file(const ModelFile& file, const std::string& source = "model");

// ------------------------------------------------------------------------------------------ details

namespace detail {

inline const char* frame_layout_name(FrameLayout layout) {
  switch (layout) {
    case FrameLayout::kNone: return "none";
    case FrameLayout::kAffine: return "affine";
    case FrameLayout::kPose: return "pose";
  }
  return "none";
}

/// Checks sizes, finiteness, priors, symmetry and positive definiteness. `where(line)` prefixes messages.
template <typename Fail>
void validate_model(const ModelFile& m, Fail&& fail) {
  const int K = m.num_components();
  if (m.type != "gmm" && m.type != "tpgmm") fail("unknown model type '" + m.type + "' (expected gmm or tpgmm)");
  if (m.dim < 1) fail("dim must be at least 1, got " + std::to_string(m.dim));
  if (m.frames < 1) fail("frames must be at least 1, got " + std::to_string(m.frames));
  if (m.type == "gmm" && m.frames != 1) fail("a gmm has exactly one frame, got frames " + std::to_string(m.frames));
  if (K < 1) fail("the model has no components");
  if (static_cast<int>(m.means.size()) != K || static_cast<int>(m.covariances.size()) != K) {
    fail("expected " + std::to_string(K) + " components of means and covariances");
  }
  if (!m.settings.columns.empty() && static_cast<int>(m.settings.columns.size()) != m.dim) {
    fail("columns names " + std::to_string(m.settings.columns.size()) + " dimensions, dim is " + std::to_string(m.dim));
  }
  for (int d : m.settings.input_dims) {
    if (d < 0 || d >= m.dim)
      fail("input_dims holds " + std::to_string(d) + ", outside 0.." + std::to_string(m.dim - 1));
  }
  if (m.settings.input_min.size() != m.settings.input_max.size() ||
      (!m.settings.input_min.empty() && m.settings.input_min.size() != m.settings.input_dims.size())) {
    fail("input_range needs a min and a max for each of the " + std::to_string(m.settings.input_dims.size()) +
         " input dimensions");
  }
  for (std::size_t i = 0; i < m.settings.input_min.size(); ++i) {
    if (!(m.settings.input_min[i] <= m.settings.input_max[i]) || !detail::is_finite_value(m.settings.input_min[i]) ||
        !detail::is_finite_value(m.settings.input_max[i])) {
      fail("input_range: min must be <= max and both finite");
    }
  }
  if (!(m.settings.regularization >= 0.0) || !detail::is_finite_value(m.settings.regularization)) {
    fail("regularization must be finite and >= 0");
  }
  double sum = 0.0;
  for (int i = 0; i < K; ++i) {
    const std::string c = "component " + std::to_string(i + 1);
    const double prior = m.priors(i);
    if (!detail::is_finite_value(prior) || prior < 0.0)
      fail(c + ": prior must be finite and >= 0, got " + format_number(prior));
    sum += prior;
    if (static_cast<int>(m.means[static_cast<std::size_t>(i)].size()) != m.frames ||
        static_cast<int>(m.covariances[static_cast<std::size_t>(i)].size()) != m.frames) {
      fail(c + ": expected " + std::to_string(m.frames) + " frames");
    }
    for (int p = 0; p < m.frames; ++p) {
      const std::string cf = c + ", frame " + std::to_string(p + 1);
      const Eigen::VectorXd& mu = m.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
      const Eigen::MatrixXd& S = m.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
      if (mu.size() != m.dim)
        fail(cf + ": the mean has " + std::to_string(mu.size()) + " values, expected " + std::to_string(m.dim));
      if (S.rows() != m.dim || S.cols() != m.dim)
        fail(cf + ": the covariance is not " + std::to_string(m.dim) + "x" + std::to_string(m.dim));
      if (!mu.allFinite() || !S.allFinite()) fail(cf + ": non-finite values");
      const double scale = S.cwiseAbs().maxCoeff();
      if ((S - S.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) fail(cf + ": the covariance is not symmetric");
      Eigen::LLT<Eigen::MatrixXd> llt(S);
      if (llt.info() != Eigen::Success) fail(cf + ": the covariance is not positive definite");
    }
  }
  if (std::abs(sum - 1.0) > 1e-9) fail("the priors sum to " + format_number(sum) + ", expected 1");
}

/// Reads whitespace-separated tokens line by line, remembering the line of each.
class ModelTokens {
 public:
  ModelTokens(std::string_view text, std::string source) : source_(std::move(source)) {
    int line = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
      std::size_t eol = text.find('\n', pos);
      if (eol == std::string_view::npos) eol = text.size();
      std::string_view l = text.substr(pos, eol - pos);
      ++line;
      const std::size_t hash = l.find('#');
      if (hash != std::string_view::npos) l = l.substr(0, hash);
      std::size_t i = 0;
      while (i < l.size()) {
        while (i < l.size() && std::isspace(static_cast<unsigned char>(l[i]))) ++i;
        std::size_t j = i;
        while (j < l.size() && !std::isspace(static_cast<unsigned char>(l[j]))) ++j;
        if (j > i) tokens_.push_back({l.substr(i, j - i), line});
        i = j;
      }
      if (eol == text.size()) break;
      pos = eol + 1;
    }
    if (text.find('\0') != std::string_view::npos) fail_at(1, "a NUL byte: this is not a model file");
  }

  [[noreturn]] void fail_at(int line, const std::string& what) const {
    throw std::runtime_error(source_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail(const std::string& what) const {
    fail_at(next_ < tokens_.size() ? tokens_[next_].line : last_line(), what);
  }
  int last_line() const { return tokens_.empty() ? 1 : tokens_.back().line; }
  bool done() const { return next_ >= tokens_.size(); }

  std::string_view word(const char* expected_what) {
    if (done()) fail_at(last_line(), std::string("the file ends early: expected ") + expected_what);
    return tokens_[next_++].text;
  }
  void keyword(const char* key) {
    if (done()) fail_at(last_line(), std::string("the file ends early: expected '") + key + "'");
    const auto& t = tokens_[next_];
    if (t.text != key)
      fail_at(t.line, std::string("expected '") + key + "', got '" + std::string(t.text.substr(0, 40)) + "'");
    ++next_;
  }
  bool peek_is(const char* key) const { return !done() && tokens_[next_].text == key; }
  bool peek_is_number() const {
    if (done()) return false;
    double v;
    const auto t = tokens_[next_].text;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
  }
  double number(const char* what) {
    if (done()) fail_at(last_line(), std::string("the file ends early: expected ") + what);
    const auto& t = tokens_[next_];
    double v = 0.0;
    const auto r = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
    if (r.ec != std::errc() || r.ptr != t.text.data() + t.text.size() || !detail::is_finite_value(v)) {
      fail_at(t.line,
              std::string("expected ") + what + " (a finite number), got '" + std::string(t.text.substr(0, 40)) + "'");
    }
    ++next_;
    return v;
  }
  int integer(const char* what, int lo, int hi) {
    const int line = done() ? last_line() : tokens_[next_].line;
    const double v = number(what);
    if (v != std::floor(v) || v < lo || v > hi) {
      fail_at(line, std::string(what) + " must be a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
                        ", got " + format_number(v));
    }
    return static_cast<int>(v);
  }

 private:
  struct Token {
    std::string_view text;
    int line;
  };
  std::string source_;
  std::vector<Token> tokens_;
  std::size_t next_ = 0;
};

}  // namespace detail

inline std::string format_model(const ModelFile& m) {
  detail::validate_model(m, [](const std::string& what) { throw std::invalid_argument("format_model: " + what); });
  std::string out;
  auto line = [&out](const std::string& s) { out += s + '\n'; };
  auto numbers = [](const auto& v) {
    std::string s;
    for (Eigen::Index i = 0; i < v.size(); ++i) s += ' ' + format_number(v(i));
    return s;
  };
  line("rlfd-model " + std::to_string(kModelFormatVersion));
  line("type " + m.type);
  line("dim " + std::to_string(m.dim));
  line("frames " + std::to_string(m.frames));
  line("components " + std::to_string(m.num_components()));
  if (!m.settings.columns.empty()) {
    std::string s = "columns";
    for (const auto& c : m.settings.columns) {
      if (c.empty() || c.find_first_of(" \t\r\n#") != std::string::npos)
        throw std::invalid_argument("format_model: column name '" + c + "' is empty or holds a blank or #");
      s += ' ' + c;
    }
    line(s);
  }
  std::string inputs = "input_dims";
  for (int d : m.settings.input_dims) inputs += ' ' + std::to_string(d);
  line(inputs);
  if (!m.settings.input_min.empty()) {
    std::string range = "input_range";
    for (std::size_t i = 0; i < m.settings.input_min.size(); ++i) {
      range += ' ' + format_number(m.settings.input_min[i]) + ' ' + format_number(m.settings.input_max[i]);
    }
    line(range);
  }
  line(std::string("frame_layout ") + detail::frame_layout_name(m.settings.frame_layout));
  line("regularization " + format_number(m.settings.regularization));
  for (int i = 0; i < m.num_components(); ++i) {
    line("component " + std::to_string(i + 1));
    line("prior " + format_number(m.priors(i)));
    for (int p = 0; p < m.frames; ++p) {
      const auto& S = m.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)];
      line("frame " + std::to_string(p + 1));
      line("mean" + numbers(m.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)]));
      line("covariance");
      for (Eigen::Index r = 0; r < S.rows(); ++r) line(" " + numbers(S.row(r)));
    }
  }
  line("end");
  return out;
}

inline ModelFile parse_model(std::string_view text, const std::string& source) {
  detail::ModelTokens t(text, source);
  if (t.done()) t.fail_at(1, "empty file: expected 'rlfd-model <version>'");
  t.keyword("rlfd-model");
  {
    const double version = t.number("the format version");
    if (version != kModelFormatVersion) {
      t.fail_at(1, "unsupported model format version " + format_number(version) + "; this rlfd reads version " +
                       std::to_string(kModelFormatVersion));
    }
  }
  ModelFile m;
  t.keyword("type");
  m.type = std::string(t.word("the model type"));
  if (m.type != "gmm" && m.type != "tpgmm") t.fail("unknown model type '" + m.type + "' (expected gmm or tpgmm)");
  t.keyword("dim");
  m.dim = t.integer("dim", 1, 4096);
  t.keyword("frames");
  m.frames = t.integer("frames", 1, 1024);
  t.keyword("components");
  const int K = t.integer("components", 1, 100000);
  if (t.peek_is("columns")) {
    t.keyword("columns");
    for (int d = 0; d < m.dim; ++d) m.settings.columns.emplace_back(t.word("a column name"));
  }
  t.keyword("input_dims");
  m.settings.input_dims.clear();
  while (t.peek_is_number()) m.settings.input_dims.push_back(t.integer("an input dimension", 0, m.dim - 1));
  if (t.peek_is("input_range")) {
    t.keyword("input_range");
    for (std::size_t i = 0; i < m.settings.input_dims.size(); ++i) {
      m.settings.input_min.push_back(t.number("an input range minimum"));
      m.settings.input_max.push_back(t.number("an input range maximum"));
    }
  }
  t.keyword("frame_layout");
  {
    const std::string layout(t.word("the frame layout"));
    if (layout == "none")
      m.settings.frame_layout = FrameLayout::kNone;
    else if (layout == "affine")
      m.settings.frame_layout = FrameLayout::kAffine;
    else if (layout == "pose")
      m.settings.frame_layout = FrameLayout::kPose;
    else
      t.fail("unknown frame_layout '" + layout + "' (expected none, affine or pose)");
  }
  t.keyword("regularization");
  m.settings.regularization = t.number("the regularization");
  m.priors.resize(K);
  m.means.assign(static_cast<std::size_t>(K), {});
  m.covariances.assign(static_cast<std::size_t>(K), {});
  for (int i = 0; i < K; ++i) {
    t.keyword("component");
    if (t.integer("the component number", 1, K) != i + 1)
      t.fail("components must be numbered 1.." + std::to_string(K) + " in order");
    t.keyword("prior");
    m.priors(i) = t.number("the prior");
    for (int p = 0; p < m.frames; ++p) {
      t.keyword("frame");
      if (t.integer("the frame number", 1, m.frames) != p + 1)
        t.fail("frames must be numbered 1.." + std::to_string(m.frames) + " in order");
      t.keyword("mean");
      Eigen::VectorXd mu(m.dim);
      for (int d = 0; d < m.dim; ++d) mu(d) = t.number("a mean value");
      t.keyword("covariance");
      Eigen::MatrixXd S(m.dim, m.dim);
      for (int r = 0; r < m.dim; ++r)
        for (int c = 0; c < m.dim; ++c) S(r, c) = t.number("a covariance value");
      m.means[static_cast<std::size_t>(i)].push_back(std::move(mu));
      m.covariances[static_cast<std::size_t>(i)].push_back(std::move(S));
    }
  }
  t.keyword("end");
  if (!t.done()) t.fail("unexpected text after 'end'");
  detail::validate_model(m, [&](const std::string& what) { t.fail_at(t.last_line(), what); });
  return m;
}

inline ModelFile load_model(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open the model file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse_model(buffer.str(), path);
}

template <typename Scalar, int Dim>
ModelFile to_model_file(const GaussianMixture<Scalar, Dim>& gmm, const ModelSettings& settings) {
  gmm.validate("to_model_file");
  ModelFile m;
  m.type = "gmm";
  m.dim = gmm.dim();
  m.frames = 1;
  m.priors = gmm.priors.template cast<double>();
  for (int i = 0; i < gmm.num_components(); ++i) {
    m.means.push_back({gmm.means[static_cast<std::size_t>(i)].template cast<double>()});
    m.covariances.push_back({gmm.covariances[static_cast<std::size_t>(i)].template cast<double>()});
  }
  m.settings = settings;
  return m;
}

inline GaussianMixture<double> gmm_from_model_file(const ModelFile& file, const std::string& source) {
  if (file.type != "gmm") throw std::invalid_argument(source + ": expected a model of type gmm, got " + file.type);
  GaussianMixture<double> gmm;
  gmm.priors = file.priors;
  for (int i = 0; i < file.num_components(); ++i) {
    gmm.means.push_back(file.means[static_cast<std::size_t>(i)][0]);
    gmm.covariances.push_back(file.covariances[static_cast<std::size_t>(i)][0]);
  }
  return gmm;
}

template <typename Scalar, int Dim>
ModelFile to_model_file(const TaskParameterizedGmm<Scalar, Dim>& tpgmm, const ModelSettings& settings) {
  tpgmm.validate("to_model_file");
  ModelFile m;
  m.type = "tpgmm";
  m.dim = tpgmm.dim();
  m.frames = tpgmm.num_frames();
  m.priors = tpgmm.priors.template cast<double>();
  for (int i = 0; i < tpgmm.num_components(); ++i) {
    m.means.emplace_back();
    m.covariances.emplace_back();
    for (int p = 0; p < m.frames; ++p) {
      m.means.back().push_back(
          tpgmm.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)].template cast<double>());
      m.covariances.back().push_back(
          tpgmm.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)].template cast<double>());
    }
  }
  m.settings = settings;
  return m;
}

inline TaskParameterizedGmm<double> tpgmm_from_model_file(const ModelFile& file, const std::string& source) {
  if (file.type != "tpgmm") throw std::invalid_argument(source + ": expected a model of type tpgmm, got " + file.type);
  TaskParameterizedGmm<double> tpgmm;
  tpgmm.priors = file.priors;
  tpgmm.means = file.means;
  tpgmm.covariances = file.covariances;
  return tpgmm;
}

}  // namespace rlfd
