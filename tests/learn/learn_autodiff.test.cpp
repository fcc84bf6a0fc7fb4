// Gmr and TpgmmProduct compile and run with an autodiff scalar (Eigen::AutoDiffScalar): values equal the
// double ones, and the derivatives are checked against translation equivariance: with one frame the product
// mean moves one-for-one with the frame origin b, and the GMR output does not change when b and the input
// move together.
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/learn/tpgmm_product.hpp"
#include "support/approx.hpp"

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>

namespace {
using Derivatives = Eigen::Matrix<double, 3, 1>;
using AD = Eigen::AutoDiffScalar<Derivatives>;
}  // namespace

TEST_CASE("TpgmmProduct and Gmr with an autodiff scalar", "[learn][autodiff]") {
  rlfd::detail::Rng rng(9);
  rlfd::TaskParameterizedGmm<double> g(3, 1, 3);
  rlfd::TaskParameterizedGmm<AD> gad(3, 1, 3);
  for (int i = 0; i < 3; ++i) {
    Eigen::Matrix3d m;
    for (int k = 0; k < 9; ++k) m(k) = rng.normal();
    const Eigen::Matrix3d c = m * m.transpose() + 0.5 * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d mu(rng.normal(), rng.normal(), rng.normal());
    g.means[static_cast<std::size_t>(i)][0] = mu;
    g.covariances[static_cast<std::size_t>(i)][0] = c;
    gad.means[static_cast<std::size_t>(i)][0] = mu.cast<AD>();
    gad.covariances[static_cast<std::size_t>(i)][0] = c.cast<AD>();
  }
  Eigen::Matrix3d a;
  a << 0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0;
  const Eigen::Vector3d b(0.3, -0.2, 1.1);
  Eigen::Matrix<AD, 3, 1> bad = b.cast<AD>();
  for (int r = 0; r < 3; ++r) bad(r).derivatives() = Derivatives::Unit(r);
  rlfd::TpgmmProduct<double, 3> pd(g, true);
  rlfd::TpgmmProduct<AD, 3> pa(gad, true);
  REQUIRE(pd.set_frame(0, a, b));
  REQUIRE(pa.set_frame(0, Eigen::Matrix<AD, 3, 3>(a.cast<AD>()), bad));
  REQUIRE(pd.update() == rlfd::ProductStatus::kOk);
  REQUIRE(pa.update() == rlfd::ProductStatus::kOk);
  for (std::size_t i = 0; i < 3; ++i)
    for (int r = 0; r < 3; ++r) {
      CHECK(pa.product().means[i](r).value() == Approx(pd.product().means[i](r)).epsilon(1e-12));
      for (int c = 0; c < 3; ++c) {
        CHECK(pa.product().covariances[i](r, c).value() ==
              Approx(pd.product().covariances[i](r, c)).epsilon(1e-12).margin(1e-12));
        CHECK(pa.product().means[i](r).derivatives()(c) == Approx(r == c ? 1.0 : 0.0).margin(1e-12));
      }
    }
  // GMR 1 -> 2 on the product, derivative w.r.t. the input through the scalar type.
  const rlfd::Gmr<double, 1, 2> gmr_d(pd.product(), {0}, {1, 2});
  const rlfd::Gmr<AD, 1, 2> gmr_a(pa.product(), {0}, {1, 2});
  auto wsd = gmr_d.make_workspace();
  auto wsa = gmr_a.make_workspace();
  for (double x = -1.0; x <= 1.0; x += 0.25) {
    Eigen::Matrix<double, 1, 1> xd;
    xd(0) = x;
    Eigen::Matrix<AD, 1, 1> xa;
    xa(0) = AD(x, Derivatives::UnitX());
    Eigen::Vector2d md;
    Eigen::Matrix2d cd;
    Eigen::Matrix<double, 2, 1> jd;
    Eigen::Matrix<AD, 2, 1> ma;
    Eigen::Matrix<AD, 2, 2> ca;
    REQUIRE(gmr_d.predict(xd, md, cd, jd, wsd) == rlfd::GmrStatus::kOk);
    REQUIRE(gmr_a.predict(xa, ma, ca, wsa) == rlfd::GmrStatus::kOk);
    for (int r = 0; r < 2; ++r) {
      CHECK(ma(r).value() == Approx(md(r)).epsilon(1e-10).margin(1e-12));
      // Translation equivariance: shifting the frame origin b and the input together leaves the outputs
      // unchanged (slot 0 seeds both x and b_0); b_1, b_2 shift output r one-for-one.
      CHECK(ma(r).derivatives()(0) == Approx(0.0).margin(1e-9));
      CHECK(ma(r).derivatives()(1) == Approx(r == 0 ? 1.0 : 0.0).margin(1e-9));
      CHECK(ma(r).derivatives()(2) == Approx(r == 1 ? 1.0 : 0.0).margin(1e-9));
    }
  }
}
