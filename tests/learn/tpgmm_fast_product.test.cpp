// The fast product of frames (Eq. 4): block-diagonal detection of the frames, the fixed-size Dim = 8
// instantiation and the dynamic one against a dense-inverse oracle (Σ̂ = (Σ_p (A Σ Aᵀ)⁻¹)⁻¹), for the
// paper's rigid frames blockdiag(1, R, L(q)), for partly block-structured and for dense frames, float and
// double; the block partition against its definition; the rewritten SPD kernels against Eigen's LLT;
// and the online path without allocation.

#include "rlfd/learn/detail/linalg.hpp"
#include "rlfd/learn/detail/random.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

namespace {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;

MatX random_spd(rlfd::detail::Rng& rng, int d) {
  MatX m(d, d);
  for (Eigen::Index k = 0; k < m.size(); ++k) m(k) = rng.normal();
  return m * m.transpose() + 0.3 * MatX::Identity(d, d);
}

rlfd::TaskParameterizedGmm<double> random_model(rlfd::detail::Rng& rng, int k, int p, int d) {
  rlfd::TaskParameterizedGmm<double> g(k, p, d);
  for (int i = 0; i < k; ++i) {
    g.priors(i) = 0.5 + rng.uniform();
    for (int f = 0; f < p; ++f) {
      g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)] =
          VecX::NullaryExpr(d, [&] { return rng.normal(); });
      g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)] = random_spd(rng, d);
    }
  }
  g.priors /= g.priors.sum();
  return g;
}

// The paper's rigid frame: blockdiag(1, R, L(q)).
MatX rigid_a(rlfd::detail::Rng& rng) {
  Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
  q.normalize();
  MatX a = MatX::Zero(8, 8);
  a(0, 0) = 1.0;
  a.block<3, 3>(1, 1) = q.toRotationMatrix();
  Eigen::Matrix4d l;
  l << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), -q.z(), q.y(), q.y(), q.z(), q.w(), -q.x(), q.z(), -q.y(), q.x(),
      q.w();
  a.block<4, 4>(4, 4) = l;
  return a;
}

// kind 0: rigid block diagonal (orthogonal), 1: scaled blocks {0,1}, {2..6}, {7} (not orthogonal), 2: dense.
MatX frame_a(rlfd::detail::Rng& rng, int kind) {
  if (kind == 0) return rigid_a(rng);
  MatX a = MatX::Zero(8, 8);
  if (kind == 1) {
    a.block(0, 0, 2, 2) = random_spd(rng, 2);
    a.block(2, 2, 5, 5) = MatX::Identity(5, 5) + 0.3 * MatX::NullaryExpr(5, 5, [&] { return rng.normal(); });
    a(7, 7) = 2.0 + rng.uniform();
    return a;
  }
  return MatX::Identity(8, 8) + 0.3 * MatX::NullaryExpr(8, 8, [&] { return rng.normal(); });
}

// Dense oracle for component i: world covariance and mean of the product.
void oracle(const rlfd::TaskParameterizedGmm<double>& g, int i, const std::vector<MatX>& a, const std::vector<VecX>& b,
            MatX& cov, VecX& mean) {
  const int d = g.dim();
  MatX lam = MatX::Zero(d, d);
  VecX eta = VecX::Zero(d);
  for (std::size_t p = 0; p < a.size(); ++p) {
    const MatX s = a[p] * g.covariances[static_cast<std::size_t>(i)][p] * a[p].transpose();
    const MatX sinv = s.inverse();
    lam += sinv;
    eta += sinv * (a[p] * g.means[static_cast<std::size_t>(i)][p] + b[p]);
  }
  cov = lam.inverse();
  mean = cov * eta;
}

template <typename Scalar, int Dim>
void check_product(const rlfd::TaskParameterizedGmm<double>& model, const std::vector<MatX>& a,
                   const std::vector<VecX>& b, bool orthogonal) {
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  rlfd::TaskParameterizedGmm<Scalar> ms(model.num_components(), model.num_frames(), model.dim());
  ms.priors = model.priors.cast<Scalar>();
  for (std::size_t i = 0; i < model.means.size(); ++i)
    for (std::size_t p = 0; p < model.means[i].size(); ++p) {
      ms.means[i][p] = model.means[i][p].cast<Scalar>();
      ms.covariances[i][p] = model.covariances[i][p].cast<Scalar>();
    }
  rlfd::TpgmmProduct<Scalar, Dim> prod(ms, orthogonal);
  for (std::size_t p = 0; p < a.size(); ++p)
    REQUIRE(prod.set_frame(static_cast<int>(p), M(a[p].cast<Scalar>()), b[p].cast<Scalar>()));
  REQUIRE(prod.update() == rlfd::ProductStatus::kOk);
  // float: the product amplifies the input rounding by the conditioning of the precisions
  const double tol = std::is_same<Scalar, float>::value ? 2e-3 : 1e-9;
  for (int i = 0; i < model.num_components(); ++i) {
    MatX cov;
    VecX mean;
    oracle(model, i, a, b, cov, mean);
    const MatX got_cov = prod.product().covariances[static_cast<std::size_t>(i)].template cast<double>();
    const VecX got_mean = prod.product().means[static_cast<std::size_t>(i)].template cast<double>();
    RLFD_CHECK_APPROX(got_cov, cov, tol * (1.0 + cov.norm()), tol);
    RLFD_CHECK_APPROX(got_mean, mean, tol * (1.0 + mean.norm()), tol);
  }
}

}  // namespace

TEST_CASE("contiguous_blocks is the finest block-diagonal partition", "[learn][tpgmm][product]") {
  rlfd::detail::Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + static_cast<int>(rng.uniform() * 9.0);
    MatX m = MatX::Zero(n, n);
    for (int k = 0; k < n; ++k)
      for (int q = 0; q < n; ++q)
        if (rng.uniform() < 0.12 || (k == q && rng.uniform() < 0.8)) m(k, q) = rng.normal();
    std::vector<int> first(static_cast<std::size_t>(n)), last(static_cast<std::size_t>(n));
    rlfd::detail::contiguous_blocks(m, first.data(), last.data());
    // oracle: boundary before index c iff no non-zero couples [0, c) with [c, n)
    std::vector<int> start_of(static_cast<std::size_t>(n));
    int s = 0;
    for (int c = 0; c < n; ++c) {
      bool boundary = c == 0;
      if (c > 0) {
        boundary = true;
        for (int r = 0; r < c && boundary; ++r)
          for (int q = c; q < n; ++q)
            if (m(r, q) != 0.0 || m(q, r) != 0.0) {
              boundary = false;
              break;
            }
      }
      if (boundary) s = c;
      start_of[static_cast<std::size_t>(c)] = s;
    }
    for (int j = 0; j < n; ++j) {
      CHECK(first[static_cast<std::size_t>(j)] == start_of[static_cast<std::size_t>(j)]);
      int e = j;
      while (e + 1 < n && start_of[static_cast<std::size_t>(e + 1)] == start_of[static_cast<std::size_t>(j)]) ++e;
      CHECK(last[static_cast<std::size_t>(j)] == e);
    }
  }
}

TEMPLATE_TEST_CASE("Cholesky, SPD inverse and triangular inverse agree with Eigen", "[learn][linalg]", float, double) {
  using Scalar = TestType;
  rlfd::detail::Rng rng(3);
  const Scalar tol = Scalar(2000) * std::numeric_limits<Scalar>::epsilon();
  for (int n = 1; n <= 9; ++n) {
    const MatX s = random_spd(rng, n);
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> a = s.cast<Scalar>();
    Eigen::Matrix<Scalar, 8, 8> fixed_a = Eigen::Matrix<Scalar, 8, 8>::Identity();
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> l_ref =
        Eigen::LLT<MatX>(s).matrixL().toDenseMatrix().cast<Scalar>();
    const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> inv_ref = s.inverse().cast<Scalar>();
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> l = a, w(n, n), inv(n, n), linv(n, n);
    l.template triangularView<Eigen::StrictlyUpper>().setConstant(
        std::numeric_limits<Scalar>::quiet_NaN());  // never read
    REQUIRE(rlfd::detail::cholesky_in_place(l));
    RLFD_CHECK_APPROX(l, l_ref, tol, tol);
    rlfd::detail::spd_inverse_from_cholesky(l, w, inv);
    RLFD_CHECK_APPROX(inv, inv_ref, tol * inv_ref.norm(), tol);
    rlfd::detail::lower_triangular_inverse(l, linv);
    RLFD_CHECK_APPROX((linv * l).eval(), (Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>::Identity(n, n)),
                      tol * Scalar(10), tol);
    if (n <= 8) {  // the fixed-size (register) path, embedded in an identity
      fixed_a.topLeftCorner(n, n) = a;
      Eigen::Matrix<Scalar, 8, 8> fl = fixed_a, fw, finv;
      REQUIRE(rlfd::detail::cholesky_in_place(fl));
      RLFD_CHECK_APPROX((fl.topLeftCorner(n, n).eval()), l_ref, tol, tol);
      rlfd::detail::spd_inverse_from_cholesky(fl, fw, finv);
      RLFD_CHECK_APPROX((finv.topLeftCorner(n, n).eval()), inv_ref, tol * inv_ref.norm(), tol);
    }
    Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic> bad = a;
    bad(n - 1, n - 1) = -Scalar(1) - bad.row(n - 1).squaredNorm();
    CHECK_FALSE(rlfd::detail::cholesky_in_place(bad));
  }
}

TEMPLATE_TEST_CASE("Fast product of frames equals the dense oracle: fixed Dim 8 and dynamic, all frame kinds",
                   "[learn][tpgmm][product]", float, double) {
  using Scalar = TestType;
  rlfd::detail::Rng rng(std::is_same<Scalar, float>::value ? 21 : 22);
  for (int trial = 0; trial < 12; ++trial) {
    const auto model = random_model(rng, 10, 3, 8);
    const int kind = trial % 3;
    std::vector<MatX> a;
    std::vector<VecX> b;
    for (int p = 0; p < 3; ++p) {
      a.push_back(frame_a(rng, p == 2 && kind == 0 ? 2 : kind));  // the rigid case mixes in one dense frame
      b.push_back(VecX::NullaryExpr(8, [&] { return rng.normal(); }));
    }
    if (kind == 0) a[2] = rigid_a(rng);
    check_product<Scalar, 8>(model, a, b, false);
    check_product<Scalar, Eigen::Dynamic>(model, a, b, false);
    if (kind == 0) {
      check_product<Scalar, 8>(model, a, b, true);
      check_product<Scalar, Eigen::Dynamic>(model, a, b, true);
    }
  }
}

TEST_CASE("Fast product: changing block structure between updates, TpGmr<double, 8, 1, 7>, no allocation",
          "[learn][tpgmm][product]") {
  rlfd::detail::Rng rng(5);
  const auto model = random_model(rng, 10, 3, 8);
  rlfd::TpgmmProduct<double, 8> fixed(model);
  rlfd::TpgmmProduct<double> dynamic(model);
  rlfd::TpReproductionOptions<double> ro;
  ro.gmr.quaternion_output = 3;
  rlfd::TpGmr<double, 8, 1, 7> tpgmr(model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  rlfd::TpGmr<double> tpgmr_dyn(model, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = tpgmr.make_workspace();
  auto ws_dyn = tpgmr_dyn.make_workspace();
  Eigen::Matrix<double, 8, 8> a[3];
  Eigen::Matrix<double, 8, 1> b[3];
  const Eigen::MatrixXd a_dense = frame_a(rng, 2), a_rigid = rigid_a(rng), a_part = frame_a(rng, 1);
  const Eigen::VectorXd b0 = VecX::NullaryExpr(8, [&] { return rng.normal(); });
  Eigen::Matrix<double, 1, 1> t;
  t(0) = 0.3;
  Eigen::Matrix<double, 7, 1> mean;
  Eigen::Matrix<double, 7, 7> cov;
  Eigen::VectorXd mean_dyn(7), t_dyn(1);
  Eigen::MatrixXd cov_dyn(7, 7);
  t_dyn(0) = 0.3;
  for (int round = 0; round < 6; ++round) {
    for (int p = 0; p < 3; ++p) {
      const int kind = (round + p) % 3;
      a[p] = kind == 0 ? a_rigid : (kind == 1 ? a_part : a_dense);
      b[p] = b0 * (1.0 + 0.1 * p + 0.05 * round);
    }
    bool ok = true;
    rlfd::ProductStatus s1 = rlfd::ProductStatus::kDegenerate, s2 = s1;
    rlfd::GmrStatus g1 = rlfd::GmrStatus::kNoComponentActive, g2 = g1;
    RLFD_REQUIRE_NO_ALLOC {
      for (int p = 0; p < 3; ++p) {
        ok = fixed.set_frame(p, a[p], b[p]) && ok;
        ok = dynamic.set_frame(p, a[p], b[p]) && ok;
        ok = tpgmr.set_frame(p, a[p], b[p]) && ok;
        ok = tpgmr_dyn.set_frame(p, a[p], b[p]) && ok;
      }
      s1 = fixed.update();
      s2 = dynamic.update();
      g1 = tpgmr.predict(t, mean, cov, ws);
      g2 = tpgmr_dyn.predict(t_dyn, mean_dyn, cov_dyn, ws_dyn);
    }
    REQUIRE(ok);
    REQUIRE(s1 == rlfd::ProductStatus::kOk);
    REQUIRE(s2 == rlfd::ProductStatus::kOk);
    REQUIRE(g1 == rlfd::GmrStatus::kOk);
    REQUIRE(g2 == rlfd::GmrStatus::kOk);
    std::vector<MatX> av(a, a + 3);
    std::vector<VecX> bv(b, b + 3);
    for (int i = 0; i < 10; ++i) {
      MatX c;
      VecX m;
      oracle(model, i, av, bv, c, m);
      RLFD_CHECK_APPROX(MatX(fixed.product().covariances[static_cast<std::size_t>(i)]), c, 1e-9 * (1.0 + c.norm()),
                        1e-9);
      RLFD_CHECK_APPROX(VecX(fixed.product().means[static_cast<std::size_t>(i)]), m, 1e-9 * (1.0 + m.norm()), 1e-9);
      RLFD_CHECK_APPROX(dynamic.product().covariances[static_cast<std::size_t>(i)], c, 1e-9 * (1.0 + c.norm()), 1e-9);
      RLFD_CHECK_APPROX(dynamic.product().means[static_cast<std::size_t>(i)], m, 1e-9 * (1.0 + m.norm()), 1e-9);
    }
    RLFD_CHECK_APPROX(VecX(mean), mean_dyn, 1e-9, 1e-9);
    RLFD_CHECK_APPROX(MatX(cov), cov_dyn, 1e-9, 1e-9);
  }
}
