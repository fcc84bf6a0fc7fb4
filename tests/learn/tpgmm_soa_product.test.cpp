// The structure-of-arrays fast path of the product of frames (Eq. 4, detail::RigidProductSoa) against a
// dense long-double oracle Σ̂ = (Σ_p (A Σ Aᵀ)⁻¹)⁻¹, μ̂ = Σ̂ Σ_p (A Σ Aᵀ)⁻¹ (A μ + b): random rigid frames
// blockdiag(1, R, L(q)) and refinements of that layout, float and double, fixed Dim 8 and dynamic, K that
// do and do not fill the SIMD lane groups, ill-conditioned models, components whose product overflows
// (non positive definite / not finite: invalid, finite outputs, the others still exact), the fallback to
// the generic kernel for other block layouts, allocation-free updates; and the fixed-size GMR branches
// (conditional, covariance accumulation) against a dense conditional-Gaussian oracle.

#include "rlfd/learn/detail/random.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/tp_gmr.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "support/approx.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

namespace {

using MatX = Eigen::MatrixXd;
using VecX = Eigen::VectorXd;
using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<long double, Eigen::Dynamic, 1>;

// SPD with eigenvalues spread over [1, cond] times scale (random orthogonal basis).
MatX random_spd(rlfd::detail::Rng& rng, int d, double cond = 10.0, double scale = 1.0) {
  MatX m(d, d);
  for (Eigen::Index k = 0; k < m.size(); ++k) m(k) = rng.normal();
  const Eigen::HouseholderQR<MatX> qr(m);
  const MatX q = qr.householderQ();
  VecX ev(d);
  for (int j = 0; j < d; ++j) ev(j) = scale * std::pow(cond, d > 1 ? static_cast<double>(j) / (d - 1) : 0.0);
  return q * ev.asDiagonal() * q.transpose();
}

rlfd::TaskParameterizedGmm<double> random_model(rlfd::detail::Rng& rng, int k, int p, double cond) {
  rlfd::TaskParameterizedGmm<double> g(k, p, 8);
  for (int i = 0; i < k; ++i) {
    g.priors(i) = 0.5 + rng.uniform();
    for (int f = 0; f < p; ++f) {
      g.means[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)] =
          VecX::NullaryExpr(8, [&] { return rng.normal(); });
      g.covariances[static_cast<std::size_t>(i)][static_cast<std::size_t>(f)] =
          random_spd(rng, 8, cond, 0.2 + rng.uniform());
    }
  }
  g.priors /= g.priors.sum();
  return g;
}

// kind 0: the paper's rigid frame blockdiag(1, R, L(q)); 1: a scaled, non-orthogonal refinement
// blockdiag(s, M3, M2, M2') of the same layout; 2: identity; 3: blocks {0, 1}, {2..6}, {7} (not the rigid
// layout); 4: dense.
MatX frame_a(rlfd::detail::Rng& rng, int kind) {
  MatX a = MatX::Zero(8, 8);
  if (kind == 0) {
    Eigen::Quaterniond q(rng.normal(), rng.normal(), rng.normal(), rng.normal());
    q.normalize();
    a(0, 0) = rng.uniform() < 0.5 ? 1.0 : -1.0;
    a.block<3, 3>(1, 1) = q.toRotationMatrix();
    Eigen::Matrix4d l;
    l << q.w(), -q.x(), -q.y(), -q.z(), q.x(), q.w(), -q.z(), q.y(), q.y(), q.z(), q.w(), -q.x(), q.z(), -q.y(), q.x(),
        q.w();
    a.block<4, 4>(4, 4) = l;
  } else if (kind == 1) {
    a(0, 0) = 0.5 + rng.uniform();
    a.block<3, 3>(1, 1) = MatX::Identity(3, 3) + 0.4 * MatX::NullaryExpr(3, 3, [&] { return rng.normal(); });
    a.block<2, 2>(4, 4) = MatX::Identity(2, 2) + 0.4 * MatX::NullaryExpr(2, 2, [&] { return rng.normal(); });
    a.block<2, 2>(6, 6) = MatX::Identity(2, 2) + 0.4 * MatX::NullaryExpr(2, 2, [&] { return rng.normal(); });
  } else if (kind == 2) {
    a.setIdentity();
  } else if (kind == 3) {
    a.block(0, 0, 2, 2) = MatX::Identity(2, 2) + 0.3 * MatX::NullaryExpr(2, 2, [&] { return rng.normal(); });
    a.block(2, 2, 5, 5) = MatX::Identity(5, 5) + 0.3 * MatX::NullaryExpr(5, 5, [&] { return rng.normal(); });
    a(7, 7) = 2.0 + rng.uniform();
  } else {
    a = MatX::Identity(8, 8) + 0.3 * MatX::NullaryExpr(8, 8, [&] { return rng.normal(); });
  }
  return a;
}

// b = [0, p, 0] (the paper's frames) or a dense offset.
VecX frame_b(rlfd::detail::Rng& rng, bool rigid_offset) {
  VecX b = VecX::NullaryExpr(8, [&] { return rng.normal(); });
  if (rigid_offset) {
    b(0) = 0.0;
    b.tail(4).setZero();
  }
  return b;
}

// Long-double dense oracle for component i (from the double model, so both scalars share one truth).
void oracle(const rlfd::TaskParameterizedGmm<double>& g, int i, const std::vector<MatX>& a, const std::vector<VecX>& b,
            MatL& cov, VecL& mean) {
  MatL lam = MatL::Zero(8, 8);
  VecL eta = VecL::Zero(8);
  for (std::size_t p = 0; p < a.size(); ++p) {
    const MatL al = a[p].cast<long double>();
    const MatL s = al * g.covariances[static_cast<std::size_t>(i)][p].cast<long double>() * al.transpose();
    const MatL sinv = s.inverse();
    lam += sinv;
    eta += sinv * (al * g.means[static_cast<std::size_t>(i)][p].cast<long double>() + b[p].cast<long double>());
  }
  cov = lam.inverse();
  mean = cov * eta;
}

template <typename Scalar>
rlfd::TaskParameterizedGmm<Scalar> cast_model(const rlfd::TaskParameterizedGmm<double>& model) {
  rlfd::TaskParameterizedGmm<Scalar> ms(model.num_components(), model.num_frames(), model.dim());
  ms.priors = model.priors.cast<Scalar>();
  for (std::size_t i = 0; i < model.means.size(); ++i)
    for (std::size_t p = 0; p < model.means[i].size(); ++p) {
      ms.means[i][p] = model.means[i][p].cast<Scalar>();
      ms.covariances[i][p] = model.covariances[i][p].cast<Scalar>();
    }
  return ms;
}

// Relative tolerance of the product in Scalar: rounding amplified by the conditioning (cond of the model
// covariances, squared through the precision and back).
template <typename Scalar>
double product_tolerance(double cond) {
  const double eps = static_cast<double>(std::numeric_limits<Scalar>::epsilon());
  return 200.0 * eps * cond;
}

template <typename Scalar, int Dim>
void check_against_oracle(const rlfd::TaskParameterizedGmm<double>& model, const std::vector<MatX>& a,
                          const std::vector<VecX>& b, bool orthogonal, bool expect_fast, double tol) {
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  const auto ms = cast_model<Scalar>(model);
  rlfd::TpgmmProduct<Scalar, Dim> prod(ms, orthogonal);
  for (std::size_t p = 0; p < a.size(); ++p)
    REQUIRE(prod.set_frame(static_cast<int>(p), M(a[p].cast<Scalar>()), b[p].cast<Scalar>()));
  REQUIRE(prod.update() == rlfd::ProductStatus::kOk);
  CHECK(prod.fast_path_used() == expect_fast);
  for (int i = 0; i < model.num_components(); ++i) {
    MatL cov;
    VecL mean;
    oracle(model, i, a, b, cov, mean);
    INFO("component " << i << ", Dim " << Dim << ", orthogonal " << orthogonal);
    REQUIRE(prod.component_valid(i));
    const MatX got_cov = prod.product().covariances[static_cast<std::size_t>(i)].template cast<double>();
    const VecX got_mean = prod.product().means[static_cast<std::size_t>(i)].template cast<double>();
    const MatX want_cov = cov.cast<double>();
    const VecX want_mean = mean.cast<double>();
    RLFD_CHECK_APPROX(got_cov, want_cov, tol * want_cov.norm(), tol);
    RLFD_CHECK_APPROX(got_mean, want_mean, tol * (1.0 + want_mean.norm()), tol);
    CHECK(got_cov == got_cov.transpose());  // symmetric by construction
  }
}

}  // namespace

TEMPLATE_TEST_CASE("SoA product equals the dense long-double oracle on random rigid frames",
                   "[learn][tpgmm][product][soa]", float, double) {
  using Scalar = TestType;
  const int ks[] = {1, 3, 4, 5, 8, 9, 10, 13};
  for (int seed = 0; seed < 24; ++seed) {
    rlfd::detail::Rng rng(static_cast<std::uint64_t>(1000 + seed));
    const int k = ks[seed % 8];
    const int p = 1 + seed % 4;
    const auto model = random_model(rng, k, p, 10.0);
    std::vector<MatX> a;
    std::vector<VecX> b;
    bool all_orthogonal = true;
    for (int f = 0; f < p; ++f) {
      const int kind = (seed + f) % 5 == 4 ? 1 : ((seed + f) % 5 == 3 ? 2 : 0);  // mostly rigid, some scaled / identity
      all_orthogonal = all_orthogonal && kind != 1;
      a.push_back(frame_a(rng, kind));
      b.push_back(frame_b(rng, seed % 2 == 0));
    }
    INFO("seed " << seed << ", K " << k << ", P " << p);
    const double tol = product_tolerance<Scalar>(10.0);
    check_against_oracle<Scalar, 8>(model, a, b, false, true, tol);
    check_against_oracle<Scalar, Eigen::Dynamic>(model, a, b, false, true, tol);
    if (all_orthogonal) {
      check_against_oracle<Scalar, 8>(model, a, b, true, true, tol);
      check_against_oracle<Scalar, Eigen::Dynamic>(model, a, b, true, true, tol);
    }
  }
}

TEMPLATE_TEST_CASE("SoA product on ill-conditioned models stays within the conditioning bound",
                   "[learn][tpgmm][product][soa]", float, double) {
  using Scalar = TestType;
  // condition numbers of the frame covariances: 1e4 (double and float) and 1e7 (double only)
  const double cond = std::is_same<Scalar, float>::value ? 1e3 : 1e7;
  for (int seed = 0; seed < 6; ++seed) {
    rlfd::detail::Rng rng(static_cast<std::uint64_t>(2000 + seed));
    const auto model = random_model(rng, 10, 3, cond);
    std::vector<MatX> a;
    std::vector<VecX> b;
    for (int f = 0; f < 3; ++f) {
      a.push_back(frame_a(rng, 0));
      b.push_back(frame_b(rng, true));
    }
    INFO("seed " << seed);
    check_against_oracle<Scalar, 8>(model, a, b, true, true, product_tolerance<Scalar>(cond));
  }
}

TEMPLATE_TEST_CASE("SoA product: overflowing components are invalid with finite outputs, the others exact",
                   "[learn][tpgmm][product][soa]", float, double) {
  using Scalar = TestType;
  using M8 = Eigen::Matrix<Scalar, 8, 8>;
  using V8 = Eigen::Matrix<Scalar, 8, 1>;
  // B = A⁻ᵀ = s·(rigid) scales every precision by s²: components 0 and 5 get precisions ~1e10 times larger
  // than the rest, chosen so that only their product precision overflows (inf → not positive definite).
  const bool is_float = std::is_same<Scalar, float>::value;
  const double s = is_float ? 1e15 : 1e150;  // s² · 5 finite, s² · 6e9 beyond the largest finite value
  rlfd::detail::Rng rng(77);
  auto model = random_model(rng, 10, 3, 10.0);
  for (int f = 0; f < 3; ++f) {
    model.covariances[0][static_cast<std::size_t>(f)] *= 1e-10;
    model.covariances[5][static_cast<std::size_t>(f)] *= 1e-10;
  }
  std::vector<MatX> a;
  std::vector<VecX> b;
  for (int f = 0; f < 3; ++f) {
    a.push_back(frame_a(rng, 0) / s);
    b.push_back(frame_b(rng, true));
  }
  const auto ms = cast_model<Scalar>(model);
  for (int variant = 0; variant < 2; ++variant) {
    rlfd::TpgmmProduct<Scalar, 8> prod(ms, false);
    const M8 a0 = M8::Identity();
    const V8 b0 = V8::Zero();
    // first a regular product (identity frames), so that the invalid components have previous outputs
    for (int f = 0; f < 3; ++f) REQUIRE(prod.set_frame(f, a0, b0));
    REQUIRE(prod.update() == rlfd::ProductStatus::kOk);
    const V8 previous_mean = prod.product().means[0];
    if (variant == 1) prod.set_fast_path_enabled(false);  // the generic kernel must agree on the statuses
    for (int f = 0; f < 3; ++f)
      REQUIRE(prod.set_frame(f, M8(a[static_cast<std::size_t>(f)].cast<Scalar>()),
                             V8(b[static_cast<std::size_t>(f)].cast<Scalar>())));
    CHECK(prod.update() == rlfd::ProductStatus::kDegenerate);
    CHECK(prod.fast_path_used() == (variant == 0));
    for (int i = 0; i < 10; ++i) {
      INFO("variant " << variant << ", component " << i);
      const auto& cov = prod.product().covariances[static_cast<std::size_t>(i)];
      const auto& mean = prod.product().means[static_cast<std::size_t>(i)];
      CHECK(rlfd::detail::all_finite(cov));
      CHECK(rlfd::detail::all_finite(mean));
      if (i == 0 || i == 5) {
        CHECK_FALSE(prod.component_valid(i));
        if (i == 0) CHECK(mean == previous_mean);  // kept
        continue;
      }
      REQUIRE(prod.component_valid(i));
      MatL want_cov;
      VecL want_mean;
      oracle(model, i, a, b, want_cov, want_mean);
      const double tol = product_tolerance<Scalar>(10.0);
      const MatX wc = want_cov.cast<double>();
      RLFD_CHECK_APPROX(MatX(cov.template cast<double>()), wc, tol * wc.norm(), tol);
      const VecX wm = want_mean.cast<double>();
      RLFD_CHECK_APPROX(VecX(mean.template cast<double>()), wm, tol * (1.0 + wm.norm()), tol);
    }
  }
}

TEMPLATE_TEST_CASE("Frames outside the rigid layout fall back to the generic kernel, and back",
                   "[learn][tpgmm][product][soa]", float, double) {
  using Scalar = TestType;
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  rlfd::detail::Rng rng(std::is_same<Scalar, float>::value ? 31 : 32);
  const auto model = random_model(rng, 10, 3, 10.0);
  const auto ms = cast_model<Scalar>(model);
  rlfd::TpgmmProduct<Scalar, 8> fixed(ms);
  rlfd::TpgmmProduct<Scalar> dynamic(ms);
  const double tol = product_tolerance<Scalar>(10.0);
  // frame kinds per round: all rigid → one {0,1},{2..6},{7} → one dense → rigid again
  const int kinds[4][3] = {{0, 1, 2}, {0, 3, 0}, {4, 0, 1}, {0, 0, 0}};
  for (int round = 0; round < 4; ++round) {
    std::vector<MatX> a;
    std::vector<VecX> b;
    bool rigid = true;
    for (int f = 0; f < 3; ++f) {
      a.push_back(frame_a(rng, kinds[round][f]));
      b.push_back(frame_b(rng, false));
      rigid = rigid && kinds[round][f] <= 2;
    }
    for (int f = 0; f < 3; ++f) {
      REQUIRE(fixed.set_frame(f, M(a[static_cast<std::size_t>(f)].cast<Scalar>()),
                              b[static_cast<std::size_t>(f)].cast<Scalar>()));
      REQUIRE(dynamic.set_frame(f, M(a[static_cast<std::size_t>(f)].cast<Scalar>()),
                                b[static_cast<std::size_t>(f)].cast<Scalar>()));
    }
    REQUIRE(fixed.update() == rlfd::ProductStatus::kOk);
    REQUIRE(dynamic.update() == rlfd::ProductStatus::kOk);
    INFO("round " << round);
    CHECK(fixed.fast_path_used() == rigid);
    CHECK(dynamic.fast_path_used() == rigid);
    for (int i = 0; i < 10; ++i) {
      MatL cov;
      VecL mean;
      oracle(model, i, a, b, cov, mean);
      const MatX wc = cov.cast<double>();
      const VecX wm = mean.cast<double>();
      RLFD_CHECK_APPROX(MatX(fixed.product().covariances[static_cast<std::size_t>(i)].template cast<double>()), wc,
                        tol * wc.norm(), tol);
      RLFD_CHECK_APPROX(VecX(fixed.product().means[static_cast<std::size_t>(i)].template cast<double>()), wm,
                        tol * (1.0 + wm.norm()), tol);
      RLFD_CHECK_APPROX(MatX(dynamic.product().covariances[static_cast<std::size_t>(i)].template cast<double>()), wc,
                        tol * wc.norm(), tol);
      RLFD_CHECK_APPROX(VecX(dynamic.product().means[static_cast<std::size_t>(i)].template cast<double>()), wm,
                        tol * (1.0 + wm.norm()), tol);
    }
  }
}

TEMPLATE_TEST_CASE("SoA product updates and TpGmr steps do not allocate", "[learn][tpgmm][product][soa]", float,
                   double) {
  using Scalar = TestType;
  using M8 = Eigen::Matrix<Scalar, 8, 8>;
  using V8 = Eigen::Matrix<Scalar, 8, 1>;
  rlfd::detail::Rng rng(41);
  const auto ms = cast_model<Scalar>(random_model(rng, 10, 3, 10.0));
  rlfd::TpgmmProduct<Scalar, 8> fixed(ms, true);
  rlfd::TpgmmProduct<Scalar> dynamic(ms, false);
  rlfd::TpReproductionOptions<Scalar> ro;
  ro.orthogonal_frames = true;
  ro.gmr.quaternion_output = 3;
  rlfd::TpGmr<Scalar, 8, 1, 7> tpgmr(ms, {0}, {1, 2, 3, 4, 5, 6, 7}, ro);
  auto ws = tpgmr.make_workspace();
  M8 a[2][3];
  V8 b[2][3];
  for (int s = 0; s < 2; ++s)
    for (int f = 0; f < 3; ++f) {
      a[s][f] = frame_a(rng, 0).cast<Scalar>();
      b[s][f] = frame_b(rng, true).cast<Scalar>();
    }
  Eigen::Matrix<Scalar, 1, 1> t;
  Eigen::Matrix<Scalar, 7, 1> mean;
  Eigen::Matrix<Scalar, 7, 7> cov;
  bool ok = true;
  RLFD_REQUIRE_NO_ALLOC {
    for (int step = 0; step < 4; ++step) {
      const int s = step % 2;
      for (int f = 0; f < 3; ++f) {
        ok = fixed.set_frame(f, a[s][f], b[s][f]) && ok;
        ok = dynamic.set_frame(f, a[s][f], b[s][f]) && ok;
        ok = tpgmr.set_frame(f, a[s][f], b[s][f]) && ok;
      }
      ok = fixed.update() == rlfd::ProductStatus::kOk && ok;
      ok = dynamic.update() == rlfd::ProductStatus::kOk && ok;
      t(0) = Scalar(0.25) * static_cast<Scalar>(step);
      ok = tpgmr.predict(t, mean, cov, ws) == rlfd::GmrStatus::kOk && ok;
    }
  }
  CHECK(ok);
  CHECK(fixed.fast_path_used());
  CHECK(dynamic.fast_path_used());
  CHECK(tpgmr.product().fast_path_used());
}

TEMPLATE_TEST_CASE("Fixed-size GMR (conditional and covariance accumulation) equals the dense conditional oracle",
                   "[learn][gmr][soa]", float, double) {
  using Scalar = TestType;
  rlfd::detail::Rng rng(51);
  const double tol = std::is_same<Scalar, float>::value ? 2e-4 : 1e-10;
  for (int trial = 0; trial < 8; ++trial) {
    // D = 5: input dims {4, 1} (two, so the triangular solves have off-diagonal terms), outputs {0, 2, 3}
    const int k = 2 + trial;
    rlfd::GaussianMixture<double> g(k, 5);
    for (int i = 0; i < k; ++i) {
      g.priors(i) = 0.3 + rng.uniform();
      g.means[static_cast<std::size_t>(i)] = VecX::NullaryExpr(5, [&] { return 0.7 * rng.normal(); });
      g.covariances[static_cast<std::size_t>(i)] = random_spd(rng, 5, 20.0, 0.5);
    }
    g.priors /= g.priors.sum();
    rlfd::GaussianMixture<Scalar> gs(k, 5);
    gs.priors = g.priors.cast<Scalar>();
    for (int i = 0; i < k; ++i) {
      gs.means[static_cast<std::size_t>(i)] = g.means[static_cast<std::size_t>(i)].cast<Scalar>();
      gs.covariances[static_cast<std::size_t>(i)] = g.covariances[static_cast<std::size_t>(i)].cast<Scalar>();
    }
    const std::vector<int> in{4, 1}, out{0, 2, 3};
    rlfd::GmrOptions<Scalar> opt;
    opt.output_regularization = Scalar(1e-3);
    const rlfd::Gmr<Scalar, 2, 3> gmr(gs, in, out, opt);
    auto ws = gmr.make_workspace();
    for (int n = 0; n < 5; ++n) {
      VecX x(2);
      x << rng.normal(), rng.normal();
      // oracle: h_i ∝ π_i N(x | μ_I, Σ_II), μ̂_i = μ_O + Σ_OI Σ_II⁻¹ (x − μ_I), Σ̂ = Σ h_i (Σ_cond + μ̂_i μ̂_iᵀ) − μ̂ μ̂ᵀ
      std::vector<VecL> mu_i;
      std::vector<MatL> cond_i;
      VecL logw(k);
      for (int i = 0; i < k; ++i) {
        const MatL s = g.covariances[static_cast<std::size_t>(i)].cast<long double>();
        const VecL m = g.means[static_cast<std::size_t>(i)].cast<long double>();
        MatL sii(2, 2), soi(3, 2), soo(3, 3);
        VecL mi(2), mo(3);
        for (int r = 0; r < 2; ++r) {
          mi(r) = m(in[static_cast<std::size_t>(r)]);
          for (int c = 0; c < 2; ++c) sii(r, c) = s(in[static_cast<std::size_t>(r)], in[static_cast<std::size_t>(c)]);
        }
        for (int r = 0; r < 3; ++r) {
          mo(r) = m(out[static_cast<std::size_t>(r)]);
          for (int c = 0; c < 2; ++c) soi(r, c) = s(out[static_cast<std::size_t>(r)], in[static_cast<std::size_t>(c)]);
          for (int c = 0; c < 3; ++c) soo(r, c) = s(out[static_cast<std::size_t>(r)], out[static_cast<std::size_t>(c)]);
        }
        const MatL sinv = sii.inverse();
        const VecL d = x.cast<long double>() - mi;
        logw(i) = std::log(static_cast<long double>(g.priors(i))) - 0.5L * d.dot(sinv * d) -
                  0.5L * std::log(sii.determinant());
        mu_i.push_back(mo + soi * sinv * d);
        cond_i.push_back(soo - soi * sinv * soi.transpose());
      }
      const long double mx = logw.maxCoeff();
      VecL h = (logw.array() - mx).exp().matrix();
      h /= h.sum();
      VecL mean = VecL::Zero(3);
      for (int i = 0; i < k; ++i) mean += h(i) * mu_i[static_cast<std::size_t>(i)];
      MatL cov = MatL::Zero(3, 3);
      for (int i = 0; i < k; ++i) {
        const VecL q = mu_i[static_cast<std::size_t>(i)] - mean;
        cov += h(i) * (cond_i[static_cast<std::size_t>(i)] + q * q.transpose());
      }
      cov.diagonal().array() += 1e-3L;
      Eigen::Matrix<Scalar, 2, 1> xs = x.cast<Scalar>();
      Eigen::Matrix<Scalar, 3, 1> got_mean;
      Eigen::Matrix<Scalar, 3, 3> got_cov;
      REQUIRE(gmr.predict(xs, got_mean, got_cov, ws) == rlfd::GmrStatus::kOk);
      INFO("trial " << trial << ", sample " << n);
      const VecX wm = mean.cast<double>();
      const MatX wc = cov.cast<double>();
      // Element-wise copy: Eigen's vectorised fixed-3 → dynamic assignment trips GCC 12's
      // -Warray-bounds (a false positive on its dead packet path) under -march=native.
      VecX got_mean_d(3);
      for (Eigen::Index r = 0; r < 3; ++r) got_mean_d(r) = static_cast<double>(got_mean(r));
      RLFD_CHECK_APPROX(got_mean_d, wm, tol * (1.0 + wm.norm()), tol);
      RLFD_CHECK_APPROX(MatX(got_cov.template cast<double>()), wc, tol * (1.0 + wc.norm()), tol);
      CHECK(got_cov == got_cov.transpose());
    }
  }
}
