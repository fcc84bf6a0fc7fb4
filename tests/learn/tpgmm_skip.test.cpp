// TpGmr with skip_negligible_components: over whole trajectories with frames moving every cycle, the
// output (mean, covariance, ∂μ/∂t) equals the full product's up to rounding, while fewer products are
// formed; frames that mix time with other coordinates fall back to the full product.
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"

#include "support/no_alloc.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

namespace {

rlfd::TaskFrame<double, 8> moving_frame(int p, double s);

/// K components along t ∈ [0, 1], P frames, as EM would learn them from demonstrations recorded in the
/// frames moving_frame(p, 0): one world Gaussian per component (random correlated covariance, time–space
/// included), seen from each frame, with a per-frame spread (a frame matters more to some components).
rlfd::TaskParameterizedGmm<double> random_model(int K, int P, double time_sd, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> spread(1.0, 4.0);
  rlfd::TaskParameterizedGmm<double> m(K, P, 8);
  for (int i = 0; i < K; ++i) {
    m.priors(i) = 0.5 + std::abs(n(rng));
    Eigen::Matrix<double, 8, 1> mu;
    mu(0) = K > 1 ? double(i) / (K - 1) : 0.5;
    for (int r = 1; r < 4; ++r) mu(r) = 0.3 * n(rng);
    Eigen::Vector4d q(n(rng), n(rng), n(rng), n(rng));
    mu.tail<4>() = q / q.norm();
    for (int p = 0; p < P; ++p) {
      Eigen::Matrix<double, 8, 8> L = Eigen::Matrix<double, 8, 8>::Zero();
      for (int r = 0; r < 8; ++r)
        for (int c = 0; c <= r; ++c) L(r, c) = (r == c ? 1.0 + 0.3 * std::abs(n(rng)) : 0.3 * n(rng));
      Eigen::Matrix<double, 8, 1> scale;
      const double w = p == 0 ? 1.0 : spread(rng);
      scale << time_sd, 0.02 * w, 0.02 * w, 0.02 * w, 0.05 * w, 0.05 * w, 0.05 * w, 0.05 * w;
      const rlfd::TaskFrame<double, 8> f = moving_frame(p, 0.0);
      m.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = f.to_local(mu);
      const Eigen::Matrix<double, 8, 8> world = scale.asDiagonal() * (L * L.transpose()) * scale.asDiagonal();
      const Eigen::Matrix<double, 8, 8> ainv = f.A.inverse();
      m.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] = ainv * world * ainv.transpose();
    }
  }
  m.priors /= m.priors.sum();
  return m;
}

rlfd::TaskFrame<double, 8> moving_frame(int p, double s) {
  // Frames at their recorded poses for s = 0, moving by a few centimetres and degrees as s runs.
  const Eigen::Vector3d pos(0.1 * p + 0.05 * std::sin(3 * s), -0.1 * p + 0.04 * std::sin(2 * s),
                            0.02 * std::sin(5 * s));
  const Eigen::Vector3d turn(0.1 * std::sin(s) + 0.3 * p, 0.2 * p, -0.1 * std::sin(2 * s));
  return rlfd::TaskFrame<double, 8>::from_pose(pos, rlfd::quat_exp(turn));
}

struct Diff {
  double mean = 0, cov = 0, jac = 0;
};

Diff compare_run(const rlfd::TaskParameterizedGmm<double>& model, bool mix_time, double* formed_share) {
  rlfd::TpReproductionOptions<double> full_o, skip_o;
  full_o.gmr.quaternion_output = 3;
  skip_o = full_o;
  skip_o.skip_negligible_components = true;
  rlfd::TpGmr<double, 8, 1, 7> full(model, {0}, {1, 2, 3, 4, 5, 6, 7}, full_o);
  rlfd::TpGmr<double, 8, 1, 7> skip(model, {0}, {1, 2, 3, 4, 5, 6, 7}, skip_o);
  auto wf = full.make_workspace();
  auto ws = skip.make_workspace();
  Eigen::Matrix<double, 7, 1> mf, ms;
  Eigen::Matrix<double, 7, 7> cf, cs;
  Eigen::Matrix<double, 7, 1> jf, js;
  Diff d;
  long formed = 0, cycles = 0;
  for (int step = 0; step <= 1000; ++step) {
    const double t = -0.1 + 1.2 * step / 1000.0;
    for (int p = 0; p < model.num_frames(); ++p) {
      rlfd::TaskFrame<double, 8> f = moving_frame(p, t);
      if (mix_time && p == 1) f.A(1, 0) = 0.2;  // time leaks into x: not a scalar block
      REQUIRE(full.set_frame(p, f));
      REQUIRE(skip.set_frame(p, f));
    }
    Eigen::Matrix<double, 1, 1> x(t);
    REQUIRE(full.predict(x, mf, cf, jf, wf) == rlfd::GmrStatus::kOk);
    REQUIRE(skip.predict(x, ms, cs, js, ws) == rlfd::GmrStatus::kOk);
    d.mean = std::max(d.mean, (mf - ms).norm() / (1 + mf.norm()));
    d.cov = std::max(d.cov, (cf - cs).norm() / (1 + cf.norm()));
    d.jac = std::max(d.jac, (jf - js).norm() / (1 + jf.norm()));
    formed += skip.components_formed();
    ++cycles;
  }
  *formed_share = double(formed) / double(cycles * model.num_components());
  return d;
}

}  // namespace

TEST_CASE("TpGmr skipping negligible components equals the full product over whole trajectories",
          "[learn][tpgmm][skip]") {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 6; ++trial) {
    const int K = 4 + 3 * trial, P = 1 + trial % 3;
    const double time_sd = 0.3 / K;
    const auto model = random_model(K, P, time_sd, rng);
    double share = 1;
    const Diff d = compare_run(model, false, &share);
    INFO("K " << K << " P " << P << ": products formed " << share * 100 << " % of K per cycle");
    CHECK(d.mean < 1e-10);
    CHECK(d.cov < 1e-10);
    CHECK(d.jac < 1e-9);
    if (K >= 10) CHECK(share < 0.8);  // the point of it: most products are not formed
  }
}

TEST_CASE("TpGmr skipping: frames that mix time with space form every product", "[learn][tpgmm][skip]") {
  std::mt19937 rng(5);
  const auto model = random_model(8, 2, 0.03, rng);
  double share = 0;
  const Diff d = compare_run(model, true, &share);
  CHECK(share == 1.0);
  CHECK(d.mean < 1e-10);
}

TEST_CASE("TpGmr skipping: predict with moving frames is allocation-free", "[learn][tpgmm][skip][no_alloc]") {
  std::mt19937 rng(8);
  const auto model = random_model(10, 3, 0.03, rng);
  rlfd::TpReproductionOptions<double> o;
  o.gmr.quaternion_output = 3;
  o.skip_negligible_components = true;
  rlfd::TpGmr<double, 8, 1, 7> g(model, {0}, {1, 2, 3, 4, 5, 6, 7}, o);
  auto ws = g.make_workspace();
  Eigen::Matrix<double, 7, 1> m;
  Eigen::Matrix<double, 7, 7> c;
  std::vector<rlfd::TaskFrame<double, 8>> frames;
  for (int p = 0; p < 3; ++p) frames.push_back(moving_frame(p, 0.3));
  RLFD_REQUIRE_NO_ALLOC {
    for (int step = 0; step < 100; ++step) {
      for (int p = 0; p < 3; ++p) {
        frames[static_cast<std::size_t>(p)].b(1) = 0.001 * step;
        g.set_frame(p, frames[static_cast<std::size_t>(p)]);
      }
      Eigen::Matrix<double, 1, 1> x(step / 100.0);
      g.predict(x, m, c, ws);
    }
  }
}
