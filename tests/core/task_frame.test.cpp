// Tests of rlfd/core/task_frame.hpp. Oracles: Eigen's Isometry3 and Quaternion composition of poses,
// explicit inverses in long double, and pbdlib's frame-local data (tpgmm01/data_in_frames.csv = A\(x-b)).
#include "rlfd/core/task_frame.hpp"
#include "rlfd/io/csv.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/approx.hpp"
#include "support/no_alloc.hpp"
#include "support/peer_data.hpp"

namespace {

template <typename Scalar>
rlfd::Quaternion<Scalar> random_unit_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector4d q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().cast<Scalar>();
}

template <typename Scalar>
Eigen::Matrix<Scalar, 3, 1> random_position(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  return Eigen::Vector3d(u(rng), u(rng), u(rng)).cast<Scalar>();
}

// Reads a numeric CSV with a header line (peer data) by the library's reader; false if the file is
// missing.
bool read_rows(const std::string& path, Eigen::MatrixXd& rows) {
  if (!std::ifstream(path).good()) return false;
  rows = rlfd::read_csv(path).values;
  return true;
}

}  // namespace

TEMPLATE_TEST_CASE("from_pose builds blockdiag(1, R, L(q)) and [0, p, 0]", "[core][task_frame]", float, double) {
  using Scalar = TestType;
  using F = rlfd::TaskFrame<Scalar, 8>;
  using M8 = Eigen::Matrix<Scalar, 8, 8>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const auto q = random_unit_quaternion<Scalar>(rng);
    const auto p = random_position<Scalar>(rng);
    const F f = F::from_pose(p, q);
    M8 expected = M8::Zero();
    expected(0, 0) = 1;
    expected.template block<3, 3>(1, 1) = Eigen::Quaternion<Scalar>(q(0), q(1), q(2), q(3)).toRotationMatrix();
    expected.template block<4, 4>(4, 4) = rlfd::quat_left_matrix(q);
    RLFD_CHECK_APPROX(f.A, expected, tol, 0);
    Eigen::Matrix<Scalar, 8, 1> b_expected = Eigen::Matrix<Scalar, 8, 1>::Zero();
    b_expected.template segment<3>(1) = p;
    RLFD_CHECK_APPROX(f.b, b_expected, 0, 0);
    // A is orthogonal for a unit quaternion.
    RLFD_CHECK_APPROX((f.A.transpose() * f.A).eval(), M8::Identity().eval(), tol, 0);
    // A non-unit quaternion is normalised; the dynamic-size frame is the same.
    const F scaled = F::from_pose(p, (Scalar(3) * q).eval());
    RLFD_CHECK_APPROX(scaled.A, f.A, tol, 0);
    const auto dyn = rlfd::TaskFrame<Scalar>::from_pose(p, q);
    CHECK(dyn.dim() == 8);
    RLFD_CHECK_APPROX(dyn.A, f.A, 0, 0);
  }
}

TEMPLATE_TEST_CASE("A frame maps local poses like composing rigid transforms", "[core][task_frame]", float, double) {
  using Scalar = TestType;
  using F = rlfd::TaskFrame<Scalar, 8>;
  using V8 = Eigen::Matrix<Scalar, 8, 1>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(32);
  for (int trial = 0; trial < 100; ++trial) {
    const auto q_f = random_unit_quaternion<Scalar>(rng);
    const auto p_f = random_position<Scalar>(rng);
    const auto q_l = random_unit_quaternion<Scalar>(rng);
    const auto p_l = random_position<Scalar>(rng);
    const F f = F::from_pose(p_f, q_f);
    V8 x_local;
    x_local << Scalar(0.7), p_l, q_l;
    const V8 x_world = f.to_world(x_local);
    // Oracle: T_world_frame * T_frame_point with Eigen's geometry module.
    const Eigen::Quaternion<Scalar> ef(q_f(0), q_f(1), q_f(2), q_f(3));
    const Eigen::Quaternion<Scalar> el(q_l(0), q_l(1), q_l(2), q_l(3));
    Eigen::Transform<Scalar, 3, Eigen::Isometry> t_f = Eigen::Transform<Scalar, 3, Eigen::Isometry>::Identity();
    t_f.linear() = ef.toRotationMatrix();
    t_f.translation() = p_f;
    const Eigen::Matrix<Scalar, 3, 1> p_world = t_f * p_l;
    const Eigen::Quaternion<Scalar> q_world = ef * el;
    CHECK(x_world(0) == Scalar(0.7));
    RLFD_CHECK_APPROX(x_world.template segment<3>(1).eval(), p_world, 10 * tol, 0);
    RLFD_CHECK_APPROX(x_world.template segment<4>(4).eval(),
                      rlfd::Quaternion<Scalar>(q_world.w(), q_world.x(), q_world.y(), q_world.z()), tol, 0);
    // to_local inverts to_world; inverse() is the inverse frame.
    RLFD_CHECK_APPROX(f.to_local(x_world), x_local, 10 * tol, 0);
    RLFD_CHECK_APPROX(f.inverse().to_world(x_world), x_local, 10 * tol, 0);
  }
}

TEMPLATE_TEST_CASE("to_local and to_world on Gaussians and sample matrices", "[core][task_frame]", float, double) {
  using Scalar = TestType;
  using F = rlfd::TaskFrame<Scalar>;
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using V = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  using LM = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Index d = 2 + trial % 6;
    // A general (non-orthogonal) well-conditioned A = I + small perturbation.
    M a = M::Identity(d, d);
    V b(d);
    for (Eigen::Index i = 0; i < d; ++i) {
      b(i) = Scalar(u(rng));
      for (Eigen::Index j = 0; j < d; ++j) a(i, j) += Scalar(0.3 * u(rng));
    }
    const F f(a, b);
    M x(d, 7);
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) = Scalar(u(rng));
    // Oracle: explicit inverse in long double.
    const LM a_inv = a.template cast<long double>().inverse();
    const LM expected = a_inv * (x.template cast<long double>().colwise() - b.template cast<long double>());
    const M local = f.to_local(x);
    RLFD_CHECK_APPROX(local.template cast<long double>().eval(), expected, 100 * tol, 0);
    for (Eigen::Index n = 0; n < x.cols(); ++n) RLFD_CHECK_APPROX(f.to_local(x.col(n)), local.col(n), 10 * tol, 0);
    RLFD_CHECK_APPROX(f.to_world(local), x, 100 * tol, 0);

    // Gaussians: to_world = N(A mu + b, A S A^T), to_local inverts it.
    M s = M::Identity(d, d);
    s(0, 1) = s(1, 0) = Scalar(0.3);
    const rlfd::Gaussian<Scalar> g(V::Zero(d), s);
    const auto gw = f.to_world(g);
    RLFD_CHECK_APPROX(gw.mean(), b, 0, 0);
    const LM al = a.template cast<long double>();
    RLFD_CHECK_APPROX(gw.covariance().template cast<long double>().eval(),
                      (al * s.template cast<long double>() * al.transpose()).eval(), 10 * tol, 0);
    const auto back = f.to_local(gw);
    RLFD_CHECK_APPROX(back.mean(), g.mean(), 100 * tol, 0);
    RLFD_CHECK_APPROX(back.covariance(), g.covariance(), 100 * tol, 0);
    CHECK_THROWS_WITH(f.to_world(rlfd::Gaussian<Scalar>(d + 1)), Catch::Contains("dimension"));
  }
}

TEMPLATE_TEST_CASE("Task frames validate their input", "[core][task_frame]", float, double) {
  using Scalar = TestType;
  using F = rlfd::TaskFrame<Scalar>;
  using M = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
  using V = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  CHECK_THROWS_WITH(F(M::Zero(3, 3), V::Zero(3)), Catch::Contains("singular"));
  CHECK_THROWS_WITH(F(M::Identity(3, 2), V::Zero(3)), Catch::Contains("not square"));
  CHECK_THROWS_WITH(F(M::Identity(3, 3), V::Zero(2)), Catch::Contains("b has 2 entries"));
  M nan = M::Identity(2, 2);
  nan(0, 1) = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK_THROWS_WITH(F(nan, V::Zero(2)), Catch::Contains("NaN"));
  const Eigen::Matrix<Scalar, 3, 1> p(1, 2, 3);
  CHECK_THROWS_WITH(F::from_pose(p, rlfd::Quaternion<Scalar>::Zero()), Catch::Contains("zero quaternion"));
  CHECK_THROWS_WITH(F::from_pose(Eigen::Matrix<Scalar, 3, 1>(std::numeric_limits<Scalar>::infinity(), 0, 0),
                                 rlfd::quat_identity<Scalar>()),
                    Catch::Contains("position"));
  CHECK_THROWS_WITH(F::from_pose_at(6, 0, 3, p, rlfd::quat_identity<Scalar>()), Catch::Contains("do not fit"));
  CHECK_THROWS_WITH(F::from_pose_at(8, 0, 2, p, rlfd::quat_identity<Scalar>()), Catch::Contains("overlap"));
  CHECK_THROWS_AS((rlfd::TaskFrame<Scalar, 3>::identity(4)), std::invalid_argument);
  // Defaults: the identity for a fixed size, an empty frame for Dynamic.
  const rlfd::TaskFrame<Scalar, 3> id3;
  CHECK(id3.A == Eigen::Matrix<Scalar, 3, 3>::Identity());
  CHECK(id3.b.isZero(0));
  CHECK(F().dim() == 0);
}

TEMPLATE_TEST_CASE("from_pose_at handles other layouts", "[core][task_frame]", float, double) {
  using Scalar = TestType;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(34);
  const auto q = random_unit_quaternion<Scalar>(rng);
  const auto p = random_position<Scalar>(rng);
  // 7-D pose without time [x, y, z, qw, qx, qy, qz].
  const auto f7 = rlfd::TaskFrame<Scalar, 7>::from_pose_at(7, 0, 3, p, q);
  const auto f8 = rlfd::TaskFrame<Scalar, 8>::from_pose(p, q);
  RLFD_CHECK_APPROX(f7.A, (f8.A.template bottomRightCorner<7, 7>().eval()), tol, 0);
  RLFD_CHECK_APPROX(f7.b, f8.b.template tail<7>().eval(), 0, 0);
  // Position only, [t, x, y, z].
  const auto f4 = rlfd::TaskFrame<Scalar>::from_pose_at(4, 1, -1, p, q);
  RLFD_CHECK_APPROX(f4.A, (f8.A.template topLeftCorner<4, 4>().eval()), tol, 0);
}

TEST_CASE("Fixed-size to_local and to_world of a vector do not allocate", "[core][task_frame]") {
  std::mt19937 rng(35);
  const auto f =
      rlfd::TaskFrame<double, 8>::from_pose(random_position<double>(rng), random_unit_quaternion<double>(rng));
  Eigen::Matrix<double, 8, 1> x = Eigen::Matrix<double, 8, 1>::Ones();
  Eigen::Matrix<double, 8, 1> y;
  RLFD_REQUIRE_NO_ALLOC { y = f.to_local(f.to_world(x)); }
  RLFD_CHECK_APPROX(y, x, 1e-13, 0);
}

TEST_CASE("Frame-local data matches pbdlib's A^-1 (x - b) (tpgmm01)", "[core][task_frame][peer]") {
  const std::string dir = std::string(RLFD_PEER_DATA_DIR) + "/pbdlib-oracle/tpgmm01/";
  Eigen::MatrixXd frames, demos, local;
  if (std::string(RLFD_PEER_DATA_DIR).empty() || !read_rows(dir + "frames.csv", frames) ||
      !read_rows(dir + "demos.csv", demos) || !read_rows(dir + "data_in_frames.csv", local)) {
    rlfd::test::peer_data_missing("pbdlib-oracle/tpgmm01");
    return;
  }
  // frames.csv: demo, frame, A11, A12, A21, A22, b1, b2 (A row-major).
  std::map<std::pair<int, int>, rlfd::TaskFrame<double, 2>> frame_of;
  REQUIRE(frames.cols() == 8);
  for (Eigen::Index i = 0; i < frames.rows(); ++i) {
    const auto r = frames.row(i);
    Eigen::Matrix2d a;
    a << r[2], r[3], r[4], r[5];
    frame_of.emplace(std::make_pair(static_cast<int>(r[0]), static_cast<int>(r[1])),
                     rlfd::TaskFrame<double, 2>(a, Eigen::Vector2d(r[6], r[7])));
  }
  // demos.csv: demo, k, x1, x2.
  REQUIRE(demos.cols() == 4);
  std::map<std::pair<int, int>, Eigen::Vector2d> sample;
  for (Eigen::Index i = 0; i < demos.rows(); ++i) {
    const auto r = demos.row(i);
    sample[{static_cast<int>(r[0]), static_cast<int>(r[1])}] = Eigen::Vector2d(r[2], r[3]);
  }
  // data_in_frames.csv: demo, k, frame, x1, x2.
  REQUIRE(local.rows() == 1600);
  REQUIRE(local.cols() == 5);
  for (Eigen::Index i = 0; i < local.rows(); ++i) {
    const auto r = local.row(i);
    const int demo = static_cast<int>(r[0]);
    const int k = static_cast<int>(r[1]);
    const int frame = static_cast<int>(r[2]);
    INFO("demo " << demo << ", sample " << k << ", frame " << frame);
    const Eigen::Vector2d got = frame_of.at({demo, frame}).to_local(sample.at({demo, k}));
    RLFD_CHECK_APPROX(got, Eigen::Vector2d(r[3], r[4]), 1e-12, 1e-9);
  }
}
