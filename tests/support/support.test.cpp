// Tests of the test helpers themselves: a guard or a comparison that cannot fail proves nothing.
#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

using rlfd::test::AllocationCounter;
using rlfd::test::compare_approx;

TEST_CASE("AllocationCounter sees operator new", "[support][no_alloc]") {
  AllocationCounter counter;
  auto v = std::make_unique<std::vector<int>>(100, 1);
  counter.stop();
  CHECK(counter.operator_new_calls() >= 2u);
  CHECK(v->size() == 100u);
}

TEST_CASE("AllocationCounter sees Eigen heap allocations", "[support][no_alloc]") {
  AllocationCounter counter;
  Eigen::MatrixXd m = Eigen::MatrixXd::Identity(7, 7);
  counter.stop();
  CHECK(counter.eigen_mallocs() >= 1u);
  CHECK(m.trace() == 7.0);
}

TEST_CASE("AllocationCounter counts nothing for fixed-size Eigen work", "[support][no_alloc]") {
  Eigen::Matrix<double, 6, 7> jac = Eigen::Matrix<double, 6, 7>::Random();
  Eigen::Matrix<double, 7, 1> qdot;
  AllocationCounter counter;
  const Eigen::Matrix<double, 6, 6> jjt = jac * jac.transpose() + Eigen::Matrix<double, 6, 6>::Identity();
  qdot = jac.transpose() * jjt.llt().solve(Eigen::Matrix<double, 6, 1>::Ones());
  counter.stop();
  CHECK(counter.total() == 0u);
  CHECK(std::isfinite(qdot.norm()));
}

TEST_CASE("RLFD_REQUIRE_NO_ALLOC passes on an allocation-free block", "[support][no_alloc]") {
  Eigen::Vector3d a(1, 2, 3);
  double s = 0;
  RLFD_REQUIRE_NO_ALLOC { s = a.dot(a); }
  CHECK(s == 14.0);
}

TEST_CASE("RLFD_REQUIRE_NO_ALLOC fails on a block that allocates", "[support][no_alloc][!shouldfail]") {
  std::vector<double> v;
  RLFD_REQUIRE_NO_ALLOC { v.resize(1000); }
}

TEST_CASE("RLFD_REQUIRE_NO_ALLOC fails on an Eigen heap allocation", "[support][no_alloc][!shouldfail]") {
  Eigen::VectorXd v;
  RLFD_REQUIRE_NO_ALLOC { v = Eigen::VectorXd::Ones(50); }
}

TEST_CASE("compare_approx: tolerances, shapes and NaN", "[support][approx]") {
  Eigen::Vector2d a(1.0, 2.0);
  CHECK(compare_approx(a, Eigen::Vector2d(1.0, 2.0 + 1e-12), 1e-10, 0).ok);
  CHECK_FALSE(compare_approx(a, Eigen::Vector2d(1.0, 2.1), 1e-10, 0).ok);
  CHECK(compare_approx(a, Eigen::Vector2d(1.0, 2.1), 0, 0.05).ok);
  CHECK_FALSE(compare_approx(a, Eigen::Vector3d(1.0, 2.0, 3.0), 1, 1).ok);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(compare_approx(Eigen::Vector2d(nan, 1), Eigen::Vector2d(nan, 1), 0, 0).ok);
  CHECK_FALSE(compare_approx(Eigen::Vector2d(nan, 1), Eigen::Vector2d(0, 1), 1e300, 1).ok);
  const double inf = std::numeric_limits<double>::infinity();
  CHECK_FALSE(compare_approx(Eigen::Vector2d(inf, 1), Eigen::Vector2d(-inf, 1), 1e300, 1).ok);
}

TEST_CASE("central finite differences recover a known Jacobian", "[support][finite_difference]") {
  auto f = [](const Eigen::VectorXd& x) {
    Eigen::VectorXd y(2);
    y << std::sin(x(0)) * x(1), x(0) * x(0) + std::exp(x(1));
    return y;
  };
  Eigen::VectorXd x(2);
  x << 0.3, -0.7;
  Eigen::MatrixXd expected(2, 2);
  expected << std::cos(0.3) * -0.7, std::sin(0.3), 0.6, std::exp(-0.7);
  const Eigen::MatrixXd jac = rlfd::test::central_jacobian<double>(f, x);
  RLFD_CHECK_APPROX(jac, expected, 1e-9, 0);
  CHECK(rlfd::test::central_derivative<double>([](double t) { return t * t * t; }, 2.0) == Approx(12.0).epsilon(1e-9));
}
