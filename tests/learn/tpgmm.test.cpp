// TP-GMM: frame data from demonstrations (constant and moving frames), EM, the product of Gaussians
// (Eq. 4) against a dense-inverse oracle, rigid-transform consistency of the reproduction, the cached
// online path without allocation, and bad input.

#include "rlfd/learn/tpgmm.hpp"
#include "learn_test_mixtures.hpp"
#include "rlfd/core/demonstration.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

namespace {

using Mat8 = Eigen::Matrix<double, 8, 8>;
using Vec8 = Eigen::Matrix<double, 8, 1>;

// A rigid 8-D frame of the paper's layout: A = blockdiag(1, R, L(q)), b = [0, p, 0].
rlfd::TaskFrame<double> pose_frame(const Eigen::Quaterniond& q, const Eigen::Vector3d& p) {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(8, 8);
  a(0, 0) = 1.0;
  a.block<3, 3>(1, 1) = q.toRotationMatrix();
  Eigen::Matrix4d l;
  l << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), -q.z(), q.y(), q.y(), q.z(), q.w(), -q.x(), q.z(), -q.y(), q.x(),
      q.w();
  a.block<4, 4>(4, 4) = l;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(8);
  b.segment<3>(1) = p;
  return rlfd::TaskFrame<double>(a, b);
}

Eigen::Quaterniond random_rotation(rlfd::detail::Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  return q;
}

// Demonstrations: a local trajectory (time, position, orientation) in frame 0, mapped into the world
// by a random frame 0 per demonstration; frame 1 is another random frame (a second object).
std::vector<rlfd::Demonstration<double>> make_demos(std::uint64_t seed,
                                                    const rlfd::TaskFrame<double>* global = nullptr) {
  rlfd::detail::Rng rng(seed);
  std::vector<rlfd::Demonstration<double>> demos;
  for (int m = 0; m < 5; ++m) {
    auto f0 = pose_frame(random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()));
    auto f1 = pose_frame(random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()));
    Eigen::MatrixXd local(8, 60);
    for (int k = 0; k < 60; ++k) {
      const double t = k / 59.0;
      local(0, k) = t;
      local(1, k) = std::sin(2 * t) + 0.01 * rng.normal();
      local(2, k) = t * t + 0.01 * rng.normal();
      local(3, k) = 0.3 * t + 0.01 * rng.normal();
      const Eigen::Quaterniond q(Eigen::AngleAxisd(t, Eigen::Vector3d(0.2, 1.0, 0.1 * m).normalized()));
      local.block<4, 1>(4, k) << q.w(), q.x(), q.y(), q.z();
    }
    Eigen::MatrixXd world = f0.A * local;
    world.colwise() += f0.b;
    if (global) {
      world = (global->A * world).colwise() + global->b;
      f0 = rlfd::TaskFrame<double>(global->A * f0.A, global->A * f0.b + global->b);
      f1 = rlfd::TaskFrame<double>(global->A * f1.A, global->A * f1.b + global->b);
    }
    rlfd::SampleLayout layout = rlfd::SampleLayout::pose8();
    layout.make_continuous = false;
    demos.emplace_back(world, std::vector<rlfd::TaskFrame<double>>{f0, f1}, layout, "demo " + std::to_string(m));
  }
  return demos;
}

// Independent oracle of Eq. (4): dense inverses of the world-frame covariances.
void naive_product(const rlfd::TaskParameterizedGmm<double>& model, const std::vector<rlfd::TaskFrame<double>>& frames,
                   int i, Eigen::VectorXd& mu, Eigen::MatrixXd& sigma) {
  const int d = model.dim();
  Eigen::MatrixXd lam = Eigen::MatrixXd::Zero(d, d);
  Eigen::VectorXd eta = Eigen::VectorXd::Zero(d);
  for (int p = 0; p < model.num_frames(); ++p) {
    const auto& f = frames[static_cast<std::size_t>(p)];
    const Eigen::MatrixXd s =
        f.A * model.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] * f.A.transpose();
    const Eigen::VectorXd m = f.A * model.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(p)] + f.b;
    lam += s.inverse();
    eta += s.inverse() * m;
  }
  sigma = lam.inverse();
  mu = sigma * eta;
}

rlfd::EmOptions<double> time_options() {
  rlfd::EmOptions<double> o;
  o.init = rlfd::EmInit::kTimeBins;
  o.regularization = 1e-6;
  return o;
}

}  // namespace

TEST_CASE("frame_data sees every sample from every frame, constant and moving frames", "[learn][tpgmm]") {
  const auto demos = make_demos(1);
  const auto fd = rlfd::frame_data(demos);
  REQUIRE(fd.size() == 2);
  REQUIRE(fd[0].cols() == 5 * 60);
  for (std::size_t m = 0; m < demos.size(); ++m)
    for (int p = 0; p < 2; ++p) {
      const auto& f = demos[m].frame(static_cast<std::size_t>(p));
      const Eigen::MatrixXd expected = f.A.inverse() * (demos[m].samples().colwise() - f.b);
      RLFD_CHECK_APPROX(fd[static_cast<std::size_t>(p)].middleCols(static_cast<Eigen::Index>(m) * 60, 60), expected,
                        1e-12, 1e-12);
    }
  // moving frames: one pose per time step
  rlfd::detail::Rng rng(4);
  std::vector<std::vector<rlfd::TaskFrame<double>>> moving(1);
  Eigen::MatrixXd x = demos[0].samples();
  for (int k = 0; k < 60; ++k) moving[0].push_back(pose_frame(random_rotation(rng), Eigen::Vector3d(0.1 * k, 0, 1)));
  rlfd::SampleLayout layout = rlfd::SampleLayout::pose8();
  layout.make_continuous = false;
  std::vector<rlfd::Demonstration<double>> md;
  md.emplace_back(x, moving, layout, "moving");
  const auto mfd = rlfd::frame_data(md);
  for (int k = 0; k < 60; ++k) {
    const Eigen::VectorXd e =
        moving[0][static_cast<std::size_t>(k)].A.inverse() * (x.col(k) - moving[0][static_cast<std::size_t>(k)].b);
    RLFD_CHECK_APPROX(mfd[0].col(k), e, 1e-12, 1e-12);
  }
}

TEST_CASE("the product of Gaussians (Eq. 4) matches a dense-inverse oracle; orthogonal shortcut agrees",
          "[learn][tpgmm]") {
  const auto fit = rlfd::fit_tpgmm(rlfd::frame_data(make_demos(2)), 4, time_options());
  REQUIRE(fit.result.status != rlfd::EmStatus::kDegenerate);
  rlfd::detail::Rng rng(6);
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<rlfd::TaskFrame<double>> frames;
    for (int p = 0; p < 2; ++p)
      frames.push_back(pose_frame(random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), 0.5)));
    // a general (scaled, sheared) frame too
    std::vector<rlfd::TaskFrame<double>> general = frames;
    Eigen::MatrixXd shear = Eigen::MatrixXd::Identity(8, 8);
    shear(1, 2) = 0.3;
    shear(3, 3) = 2.0;
    general[1] = rlfd::TaskFrame<double>(frames[1].A * shear, frames[1].b);
    const auto prod = rlfd::product_of_frames(fit.model, frames);
    const auto prod_general = rlfd::product_of_frames(fit.model, general);
    rlfd::TpgmmProduct<double, 8> ortho(fit.model, true);
    for (int p = 0; p < 2; ++p) REQUIRE(ortho.set_frame(p, frames[static_cast<std::size_t>(p)]));
    REQUIRE(ortho.update() == rlfd::ProductStatus::kOk);
    for (int i = 0; i < 4; ++i) {
      Eigen::VectorXd mu;
      Eigen::MatrixXd sigma;
      naive_product(fit.model, frames, i, mu, sigma);
      const double s = sigma.cwiseAbs().maxCoeff();
      RLFD_CHECK_APPROX(prod.means[static_cast<std::size_t>(i)], mu, 1e-9, 1e-9);
      RLFD_CHECK_APPROX(prod.covariances[static_cast<std::size_t>(i)], sigma, 1e-9 * s, 1e-8);
      RLFD_CHECK_APPROX(ortho.product().means[static_cast<std::size_t>(i)], mu, 1e-9, 1e-9);
      RLFD_CHECK_APPROX(ortho.product().covariances[static_cast<std::size_t>(i)], sigma, 1e-9 * s, 1e-8);
      naive_product(fit.model, general, i, mu, sigma);
      RLFD_CHECK_APPROX(prod_general.means[static_cast<std::size_t>(i)], mu, 1e-9, 1e-9);
      RLFD_CHECK_APPROX(prod_general.covariances[static_cast<std::size_t>(i)], sigma,
                        1e-9 * sigma.cwiseAbs().maxCoeff(), 1e-8);
    }
  }
}

TEST_CASE("a rigid transform of data and frames leaves the model and the reproduction consistent", "[learn][tpgmm]") {
  rlfd::detail::Rng rng(12);
  const auto global = pose_frame(random_rotation(rng), Eigen::Vector3d(3.0, -1.0, 2.0));
  const auto fd = rlfd::frame_data(make_demos(3));
  const auto fdg = rlfd::frame_data(make_demos(3, &global));
  for (std::size_t p = 0; p < 2; ++p) RLFD_CHECK_APPROX(fd[p], fdg[p], 1e-10, 1e-10);
  const auto a = rlfd::fit_tpgmm(fd, 3, time_options());
  const auto b = rlfd::fit_tpgmm(fdg, 3, time_options());
  CHECK(a.result.log_likelihood == Approx(b.result.log_likelihood).epsilon(1e-8));
  // reproduction for new frames F and for G∘F: the second is the first mapped by G
  std::vector<rlfd::TaskFrame<double>> frames, moved;
  for (int p = 0; p < 2; ++p) {
    frames.push_back(pose_frame(random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())));
    moved.emplace_back(global.A * frames.back().A, global.A * frames.back().b + global.b);
  }
  rlfd::TpReproductionOptions<double> ro;
  ro.gmr.quaternion_output = 3;
  rlfd::TpGmr<double, 8, 1, 7> r1(a.model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro), r2(a.model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  rlfd::TpGmrPerFrame<double, 1, 7> q1(a.model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro),
      q2(a.model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  for (int p = 0; p < 2; ++p) {
    REQUIRE(r1.set_frame(p, frames[static_cast<std::size_t>(p)]));
    REQUIRE(r2.set_frame(p, moved[static_cast<std::size_t>(p)]));
    REQUIRE(q1.set_frame(p, frames[static_cast<std::size_t>(p)]));
    REQUIRE(q2.set_frame(p, moved[static_cast<std::size_t>(p)]));
  }
  auto w1 = r1.make_workspace();
  auto w2 = r2.make_workspace();
  auto v1 = q1.make_workspace();
  auto v2 = q2.make_workspace();
  const Eigen::Matrix<double, 7, 7> g_out = global.A.bottomRightCorner(7, 7);
  const Eigen::Matrix<double, 7, 1> b_out = global.b.tail(7);
  for (double t = 0.0; t <= 1.0; t += 0.1) {
    Eigen::Matrix<double, 1, 1> x(t);
    Eigen::Matrix<double, 7, 1> m1, m2, n1, n2;
    Eigen::Matrix<double, 7, 7> c1, c2, d1, d2;
    REQUIRE(r1.predict(x, m1, c1, w1) == rlfd::GmrStatus::kOk);
    REQUIRE(r2.predict(x, m2, c2, w2) == rlfd::GmrStatus::kOk);
    REQUIRE(q1.predict(x, n1, d1, v1) == rlfd::GmrStatus::kOk);
    REQUIRE(q2.predict(x, n2, d2, v2) == rlfd::GmrStatus::kOk);
    INFO("t = " << t);
    RLFD_CHECK_APPROX(m2, (g_out * m1 + b_out).eval(), 1e-9, 1e-9);
    RLFD_CHECK_APPROX(c2, (g_out * c1 * g_out.transpose()).eval(), 1e-12, 1e-8);
    RLFD_CHECK_APPROX(n2, (g_out * n1 + b_out).eval(), 1e-9, 1e-9);
    RLFD_CHECK_APPROX(d2, (g_out * d1 * g_out.transpose()).eval(), 1e-12, 1e-8);
    CHECK(m1.tail<4>().norm() == Approx(1.0));
    CHECK(n1.tail<4>().norm() == Approx(1.0));
  }
}

TEST_CASE("online TP-GMR: cached product, agreement with the offline path, no allocation", "[learn][tpgmm][no_alloc]") {
  const auto fit = rlfd::fit_tpgmm(rlfd::frame_data(make_demos(5)), 4, time_options());
  rlfd::detail::Rng rng(8);
  std::vector<rlfd::TaskFrame<double>> frames;
  for (int p = 0; p < 2; ++p)
    frames.push_back(pose_frame(random_rotation(rng), Eigen::Vector3d(rng.normal(), 1.0, 0.0)));
  rlfd::TpReproductionOptions<double> ro;
  ro.orthogonal_frames = true;
  rlfd::TpGmr<double, 8, 1, 7> online(fit.model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = online.make_workspace();
  const Mat8 a0 = frames[0].A, a1 = frames[1].A;
  const Vec8 b0 = frames[0].b, b1 = frames[1].b;
  Vec8 b1_moved = b1;
  b1_moved(2) += 0.25;
  Eigen::Matrix<double, 1, 1> x(0.4);
  Eigen::Matrix<double, 7, 1> mean;
  Eigen::Matrix<double, 7, 7> cov;
  Eigen::Matrix<double, 7, 1> jac;
  bool set_ok = true;
  rlfd::ProductStatus ps{};
  rlfd::GmrStatus gs{};
  unsigned long v_before = 0, v_after_same = 0, v_after_move = 0;
  RLFD_REQUIRE_NO_ALLOC {
    set_ok = online.set_frame(0, a0, b0) && online.set_frame(1, a1, b1);
    ps = online.update();
    v_before = online.product().version();
    set_ok = set_ok && online.set_frame(1, a1, b1);  // unchanged: product stays cached
    gs = online.predict(x, mean, cov, jac, ws);
    v_after_same = online.product().version();
    set_ok = set_ok && online.set_frame(1, a1, b1_moved);
    online.predict(x, mean, cov, ws);
    v_after_move = online.product().version();
  }
  CHECK(set_ok);
  CHECK(ps == rlfd::ProductStatus::kOk);
  CHECK(gs == rlfd::GmrStatus::kOk);
  CHECK(v_after_same == v_before);
  CHECK(v_after_move == v_before + 1);
  // offline oracle: product_of_frames then a freshly built Gmr
  std::vector<rlfd::TaskFrame<double>> moved = frames;
  moved[1] = rlfd::TaskFrame<double>(frames[1].A, b1_moved);
  const rlfd::Gmr<double, 1, 7> offline(rlfd::product_of_frames(fit.model, moved), {0}, {1, 2, 3, 4, 5, 6, 7});
  const auto expected = offline.predict(x);
  RLFD_CHECK_APPROX(mean, expected.mean, 1e-10, 1e-10);
  RLFD_CHECK_APPROX(cov, expected.covariance, 1e-12, 1e-9);
  // per-frame method and the dynamic-size product: no allocation either
  rlfd::TpGmrPerFrame<double, 1, 7> per_frame(fit.model, {0}, {1, 2, 3, 4, 5, 6, 7});
  auto pws = per_frame.make_workspace();
  rlfd::TpgmmProduct<double> dynamic_product(fit.model);
  const Eigen::MatrixXd ad = frames[0].A;
  const Eigen::VectorXd bd = frames[0].b;
  rlfd::GmrStatus pgs{};
  rlfd::ProductStatus dps{};
  RLFD_REQUIRE_NO_ALLOC {
    per_frame.set_frame(0, a0, b0);
    per_frame.set_frame(1, a1, b1);
    pgs = per_frame.predict(x, mean, cov, pws);
    dynamic_product.set_frame(0, ad, bd);
    dps = dynamic_product.update();
  }
  CHECK(pgs == rlfd::GmrStatus::kOk);
  CHECK(dps == rlfd::ProductStatus::kOk);
}

TEST_CASE("TP-GMM bad input: mismatched frames, NaN, K > N, bad frames online", "[learn][tpgmm]") {
  auto fd = rlfd::frame_data(make_demos(7));
  SECTION("frame data of different sizes") {
    auto bad = fd;
    bad[1] = bad[1].leftCols(10).eval();
    CHECK_THROWS_WITH(rlfd::fit_tpgmm(bad, 3), Catch::Contains("frame 1"));
  }
  SECTION("no frames") { CHECK_THROWS_AS(rlfd::fit_tpgmm(std::vector<Eigen::MatrixXd>{}, 3), std::invalid_argument); }
  SECTION("NaN names the frame and the sample") {
    fd[1](3, 42) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH(rlfd::fit_tpgmm(fd, 3), Catch::Contains("frame 1") && Catch::Contains("sample 42"));
  }
  SECTION("K > N") { CHECK_THROWS_WITH(rlfd::fit_tpgmm(fd, 1000), Catch::Contains("exceeds")); }
  SECTION("demonstrations with different frame counts") {
    auto demos = make_demos(7);
    rlfd::SampleLayout layout = rlfd::SampleLayout::pose8();
    layout.make_continuous = false;
    demos.emplace_back(demos[0].samples(), std::vector<rlfd::TaskFrame<double>>{demos[0].frame(0)}, layout,
                       "one frame");
    CHECK_THROWS_WITH(rlfd::frame_data(demos), Catch::Contains("demonstration 5"));
  }
  SECTION("an initial model with the wrong frame count") {
    rlfd::TaskParameterizedGmm<double> init(3, 3, 8);
    CHECK_THROWS_WITH(rlfd::fit_tpgmm(fd, init), Catch::Contains("frames"));
  }
  SECTION("online: non-finite or singular frames are rejected, the product stays valid") {
    const auto fit = rlfd::fit_tpgmm(fd, 3, time_options());
    rlfd::TpgmmProduct<double, 8> prod(fit.model);
    prod.update();
    const auto before = prod.product().means[0];
    Mat8 a = Mat8::Identity();
    Vec8 b = Vec8::Zero();
    a(2, 2) = std::numeric_limits<double>::quiet_NaN();
    CHECK_FALSE(prod.set_frame(0, a, b));
    a(2, 2) = 0.0;  // singular
    CHECK_FALSE(prod.set_frame(0, a, b));
    CHECK_FALSE(prod.set_frame(5, Mat8::Identity(), b));
    CHECK(prod.update() == rlfd::ProductStatus::kOk);
    RLFD_CHECK_APPROX(prod.product().means[0], before, 0.0, 0.0);
    std::vector<rlfd::TaskFrame<double>> one{pose_frame(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero())};
    CHECK_THROWS_WITH(rlfd::product_of_frames(fit.model, one), Catch::Contains("1 frames given"));
  }
}

TEST_CASE("TP-GMM EM recovers a known two-frame mixture", "[learn][tpgmm]") {
  // Two frames: frame-0 view and frame-1 view of the same samples drawn from K = 3 components whose
  // frame Gaussians are known; with independent views per component, the fit recovers the means.
  const auto f0 = rlfd::test::random_mixture(3, 3, 10.0, 41);
  const auto f1 = rlfd::test::random_mixture(3, 3, 10.0, 42);
  rlfd::detail::Rng rng(3);
  const int n = 3000;
  std::vector<Eigen::MatrixXd> fd(2, Eigen::MatrixXd(3, n));
  for (int j = 0; j < n; ++j) {
    const int i = static_cast<int>(rng.uniform_int(3));
    for (int p = 0; p < 2; ++p) {
      const auto& g = p == 0 ? f0 : f1;
      const Eigen::MatrixXd l = Eigen::LLT<Eigen::MatrixXd>(g.covariances[static_cast<std::size_t>(i)]).matrixL();
      Eigen::Vector3d z(rng.normal(), rng.normal(), rng.normal());
      fd[static_cast<std::size_t>(p)].col(j) = g.means[static_cast<std::size_t>(i)] + l * z;
    }
  }
  const auto fit = rlfd::fit_tpgmm(fd, 3);
  REQUIRE(fit.result.status == rlfd::EmStatus::kConverged);
  for (int i = 0; i < 3; ++i) {
    int best = 0;
    for (int j = 1; j < 3; ++j)
      if ((fit.model.means[static_cast<std::size_t>(j)][0] - f0.means[static_cast<std::size_t>(i)]).norm() <
          (fit.model.means[static_cast<std::size_t>(best)][0] - f0.means[static_cast<std::size_t>(i)]).norm())
        best = j;
    const double tol = 6.0 / std::sqrt(n / 3.0);
    CHECK((fit.model.means[static_cast<std::size_t>(best)][0] - f0.means[static_cast<std::size_t>(i)]).norm() < tol);
    CHECK((fit.model.means[static_cast<std::size_t>(best)][1] - f1.means[static_cast<std::size_t>(i)]).norm() < tol);
  }
}

TEST_CASE("TP-GMM in float agrees with double at float precision", "[learn][tpgmm]") {
  const auto fd = rlfd::frame_data(make_demos(9));
  std::vector<Eigen::MatrixXf> fdf;
  for (const auto& m : fd) fdf.push_back(m.cast<float>());
  auto od = time_options();
  rlfd::EmOptions<float> of;
  of.init = rlfd::EmInit::kTimeBins;
  of.regularization = 1e-5f;
  od.regularization = 1e-5;
  of.max_iterations = od.max_iterations = 15;
  of.tolerance = 0.0f;
  od.tolerance = 0.0;
  const auto a = rlfd::fit_tpgmm(fd, 3, od);
  const auto b = rlfd::fit_tpgmm(fdf, 3, of);
  REQUIRE(b.result.status != rlfd::EmStatus::kDegenerate);
  CHECK(static_cast<double>(b.result.average_log_likelihood) == Approx(a.result.average_log_likelihood).epsilon(1e-3));
  rlfd::TpGmr<float, 8, 1, 7> online(b.model, {0}, {1, 2, 3, 4, 5, 6, 7});
  rlfd::TpGmr<double, 8, 1, 7> reference(a.model, {0}, {1, 2, 3, 4, 5, 6, 7});
  rlfd::detail::Rng rng(1);
  const auto f0 = pose_frame(random_rotation(rng), Eigen::Vector3d(0.5, 0.2, 0.1));
  const auto f1 = pose_frame(random_rotation(rng), Eigen::Vector3d(-0.5, 0.3, 0.4));
  REQUIRE(online.set_frame(0, f0.A.cast<float>(), f0.b.cast<float>()));
  REQUIRE(online.set_frame(1, f1.A.cast<float>(), f1.b.cast<float>()));
  REQUIRE(reference.set_frame(0, f0));
  REQUIRE(reference.set_frame(1, f1));
  auto wf = online.make_workspace();
  auto wd = reference.make_workspace();
  Eigen::Matrix<float, 7, 1> mf;
  Eigen::Matrix<float, 7, 7> cf;
  Eigen::Matrix<double, 7, 1> md;
  Eigen::Matrix<double, 7, 7> cd;
  for (double t = 0.05; t < 1.0; t += 0.15) {
    REQUIRE(online.predict(Eigen::Matrix<float, 1, 1>(static_cast<float>(t)), mf, cf, wf) == rlfd::GmrStatus::kOk);
    REQUIRE(reference.predict(Eigen::Matrix<double, 1, 1>(t), md, cd, wd) == rlfd::GmrStatus::kOk);
    RLFD_CHECK_APPROX(mf.cast<double>().eval(), md, 2e-2, 2e-2);
  }
}
