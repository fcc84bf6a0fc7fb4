// The DTW core and both local costs compile and run with an autodiff scalar (Eigen::AutoDiffScalar).
// Away from ties DTW is differentiable: its derivative is the sum of the local costs' derivatives
// along the optimal path; checked against central finite differences of the double version.
#include "rlfd/learn/dtw.hpp"

#include <Eigen/Core>
#include <catch2/catch.hpp>
#include <unsupported/Eigen/AutoDiff>

#include <random>

namespace {
using Derivatives = Eigen::Matrix<double, 2, 1>;
using AD = Eigen::AutoDiffScalar<Derivatives>;
using Index = Eigen::Index;
}  // namespace

TEST_CASE("DTW with an autodiff scalar: derivatives equal finite differences", "[learn][dtw][autodiff]") {
  std::mt19937_64 rng(4);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    // Pose sequences; the derivatives are taken w.r.t. the x coordinate of reference sample 3 and the
    // (unnormalised) qx of query sample 5.
    Eigen::MatrixXd a(8, 12), b(8, 15);
    for (Index k = 0; k < a.size(); ++k) a(k) = g(rng);
    for (Index k = 0; k < b.size(); ++k) b(k) = g(rng);
    const Eigen::VectorXd alpha = Eigen::VectorXd::Constant(12, 0.3), beta = Eigen::VectorXd::Constant(12, 0.7);
    Eigen::Matrix<AD, Eigen::Dynamic, Eigen::Dynamic> a_ad = a.cast<AD>(), b_ad = b.cast<AD>();
    a_ad(1, 3).derivatives() = Derivatives::UnitX();
    b_ad(5, 5).derivatives() = Derivatives::UnitY();
    const Eigen::Matrix<AD, Eigen::Dynamic, 1> alpha_ad = alpha.cast<AD>(), beta_ad = beta.cast<AD>();
    const rlfd::PoseDtwCost<AD> cost_ad(a_ad, b_ad, alpha_ad, beta_ad);
    rlfd::DtwWorkspace<AD> ws;
    std::vector<rlfd::DtwPair> path;
    const AD c = rlfd::dtw_path<AD>(cost_ad, rlfd::DtwOptions{}, ws, path);

    const auto dtw_at = [&](double dx, double dq) {
      Eigen::MatrixXd ap = a, bp = b;
      ap(1, 3) += dx;
      bp(5, 5) += dq;
      return rlfd::dtw_pose<double>(ap, bp, alpha, beta).cost;
    };
    const double h = 1e-6;
    CHECK(c.value() == Approx(dtw_at(0, 0)).epsilon(1e-12));
    CHECK(c.derivatives()(0) == Approx((dtw_at(h, 0) - dtw_at(-h, 0)) / (2 * h)).epsilon(1e-5).margin(1e-7));
    CHECK(c.derivatives()(1) == Approx((dtw_at(0, h) - dtw_at(0, -h)) / (2 * h)).epsilon(1e-5).margin(1e-7));

    // The Euclidean cost too.
    const rlfd::EuclideanDtwCost<AD> e_ad(a_ad, b_ad);
    const AD e = rlfd::dtw_cost<AD>(e_ad, rlfd::DtwOptions{}, ws);
    const auto e_at = [&](double dx) {
      Eigen::MatrixXd ap = a;
      ap(1, 3) += dx;
      return rlfd::dtw_euclidean<double>(ap, b).cost;
    };
    CHECK(e.value() == Approx(e_at(0)).epsilon(1e-12));
    CHECK(e.derivatives()(0) == Approx((e_at(h) - e_at(-h)) / (2 * h)).epsilon(1e-5).margin(1e-7));
  }
}
