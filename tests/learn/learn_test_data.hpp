#pragma once
// Test helpers of the learning module: a minimal CSV reader for the pbdlib oracle files and
// conversions of their rows into rlfd models. The oracle files are read from RLFD_PEER_DATA_DIR at run
// time (they are GPL-derived outputs and are never copied into the repository).

#include "rlfd/learn/gmm.hpp"
#include "support/approx.hpp"
#include "support/peer_data.hpp"

#include <Eigen/Core>
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace rlfd {
namespace test {

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    FAIL("no column " << name);
    return -1;
  }
};

inline Csv read_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in) FAIL("cannot open " << path);
  Csv csv;
  std::string line;
  std::getline(in, line);
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) csv.header.push_back(cell);
  }
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> row;
    while (std::getline(ss, cell, ',')) row.push_back(std::stod(cell));
    csv.rows.push_back(row);
  }
  return csv;
}

/// The pbdlib oracle folder, or "" when the peer data is not available (reported by peer_data_missing:
/// a failure under RLFD_REQUIRE_PEER_DATA, a skip line otherwise).
inline std::string pbdlib_oracle_dir() {
  const std::string root = RLFD_PEER_DATA_DIR;
  const std::string dir = root + "/pbdlib-oracle";
  std::ifstream probe(dir + "/FORMATS.md");
  if (root.empty() || !probe) {
    rlfd::test::peer_data_missing("pbdlib-oracle/FORMATS.md");
    return "";
  }
  return dir;
}

/// Rows of a model file (state,prior,mu1..muD,S11..SDD[, with a leading frame column when frame >= 1])
/// as a mixture; `frame` selects rows whose first column equals it (1-based), 0 = no frame column.
inline GaussianMixture<double> mixture_from_csv(const Csv& csv, int dim, int frame = 0) {
  std::vector<const std::vector<double>*> rows;
  for (const auto& r : csv.rows)
    if (frame == 0 || static_cast<int>(r[0]) == frame) rows.push_back(&r);
  const int off = frame == 0 ? 0 : 1;
  GaussianMixture<double> g(static_cast<int>(rows.size()), dim);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = *rows[i];
    g.priors(static_cast<Eigen::Index>(i)) = r[static_cast<std::size_t>(off + 1)];
    for (int d = 0; d < dim; ++d) g.means[i](d) = r[static_cast<std::size_t>(off + 2 + d)];
    for (int a = 0; a < dim; ++a)
      for (int b = 0; b < dim; ++b) g.covariances[i](a, b) = r[static_cast<std::size_t>(off + 2 + dim + a * dim + b)];
  }
  return g;
}

/// Columns [first, first+count) of the rows selected by `keep` as a count × N matrix.
template <typename Keep>
Eigen::MatrixXd columns_as_matrix(const Csv& csv, int first, int count, Keep keep) {
  std::vector<const std::vector<double>*> rows;
  for (const auto& r : csv.rows)
    if (keep(r)) rows.push_back(&r);
  Eigen::MatrixXd m(count, static_cast<Eigen::Index>(rows.size()));
  for (std::size_t j = 0; j < rows.size(); ++j)
    for (int d = 0; d < count; ++d)
      m(d, static_cast<Eigen::Index>(j)) = (*rows[j])[static_cast<std::size_t>(first + d)];
  return m;
}

/// Element-wise relative comparison of two mixtures with an absolute floor scaled to each block.
inline void check_mixtures_close(const GaussianMixture<double>& a, const GaussianMixture<double>& b, double rel) {
  REQUIRE(a.num_components() == b.num_components());
  REQUIRE(a.dim() == b.dim());
  RLFD_CHECK_APPROX(a.priors, b.priors, rel * 1e-3, rel);
  for (int i = 0; i < a.num_components(); ++i) {
    const auto& ma = a.means[static_cast<std::size_t>(i)];
    const auto& sa = a.covariances[static_cast<std::size_t>(i)];
    INFO("component " << i);
    RLFD_CHECK_APPROX(ma, b.means[static_cast<std::size_t>(i)], rel * 1e-3 * (1.0 + ma.cwiseAbs().maxCoeff()), rel);
    RLFD_CHECK_APPROX(sa, b.covariances[static_cast<std::size_t>(i)], rel * 1e-3 * sa.cwiseAbs().maxCoeff(), rel);
  }
}

}  // namespace test
}  // namespace rlfd
