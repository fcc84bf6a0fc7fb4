// Tests of rlfd/core/demonstration.hpp: validation messages name the problem and the index; frames and
// frame-local data are what the task frames say.
#include "rlfd/core/demonstration.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/approx.hpp"

namespace {

// A valid 8-D pose demonstration [t, x, y, z, qw, qx, qy, qz] with N samples.
template <typename Scalar, int Dim>
Eigen::Matrix<Scalar, Dim, Eigen::Dynamic> pose_samples(Eigen::Index n) {
  Eigen::Matrix<Scalar, Dim, Eigen::Dynamic> s(8, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Scalar t = Scalar(0.01) * Scalar(i);
    s(0, i) = t;
    s(1, i) = std::sin(t);
    s(2, i) = std::cos(t);
    s(3, i) = t * t;
    const Eigen::Matrix<Scalar, 3, 1> v(Scalar(0.5) * t, Scalar(-0.2), Scalar(0.1) * t);
    s.col(i).template segment<4>(4) = rlfd::quat_exp(v);
  }
  return s;
}

template <typename Scalar, int Dim>
rlfd::TaskFrame<Scalar, Dim> some_frame(int which) {
  const Eigen::Matrix<Scalar, 3, 1> p(Scalar(which), Scalar(0.5), Scalar(-1));
  const Eigen::Matrix<Scalar, 3, 1> v(Scalar(0.1) * Scalar(which), Scalar(0.7), Scalar(-0.3));
  return rlfd::TaskFrame<Scalar, Dim>::from_pose(p, rlfd::quat_exp(v));
}

}  // namespace

TEMPLATE_TEST_CASE("A valid pose demonstration is stored, normalised and made continuous", "[core][demonstration]",
                   float, double) {
  using Scalar = TestType;
  using Demo = rlfd::Demonstration<Scalar, 8>;
  using F = rlfd::TaskFrame<Scalar, 8>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  auto s = pose_samples<Scalar, 8>(50);
  const auto reference = s;
  // Sign flips and a slight (in-tolerance) scale on some quaternions.
  s.col(10).template segment<4>(4) *= Scalar(-1);
  s.col(11).template segment<4>(4) *= Scalar(-1);
  s.col(30).template segment<4>(4) *= Scalar(1.0001);
  const std::vector<F> frames{some_frame<Scalar, 8>(1), some_frame<Scalar, 8>(2)};
  const Demo demo(s, frames, rlfd::SampleLayout::pose8(), "demonstration 4");
  CHECK(demo.dim() == 8);
  CHECK(demo.num_samples() == 50);
  CHECK(demo.num_frames() == 2);
  CHECK_FALSE(demo.has_moving_frames());
  CHECK(demo.label() == "demonstration 4");
  RLFD_CHECK_APPROX(demo.samples(), reference, 10 * tol, 0);
  RLFD_CHECK_APPROX(demo.time(), reference.row(0).eval(), 0, 0);
  RLFD_CHECK_APPROX(demo.frame(1, 17).A, frames[1].A, 0, 0);
  RLFD_CHECK_APPROX(demo.sample(3), reference.col(3).eval(), 10 * tol, 0);
  // Frame-local data: column n is A^-1 (x_n - b), checked through the inverse map.
  const auto local = demo.local_samples(1);
  RLFD_CHECK_APPROX(frames[1].to_world(local), demo.samples(), 10 * tol, 0);
  CHECK_THROWS_WITH(demo.local_samples(2), Catch::Contains("task frame 2") && Catch::Contains("there are 2"));
}

TEMPLATE_TEST_CASE("Moving frames give one pose per time step", "[core][demonstration]", float, double) {
  using Scalar = TestType;
  using Demo = rlfd::Demonstration<Scalar>;
  using F = rlfd::TaskFrame<Scalar>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  const auto s = pose_samples<Scalar, Eigen::Dynamic>(20);
  std::vector<std::vector<F>> frames(2);
  for (int n = 0; n < 20; ++n) {
    frames[0].push_back(some_frame<Scalar, Eigen::Dynamic>(n));
    frames[1].push_back(some_frame<Scalar, Eigen::Dynamic>(100 - n));
  }
  const Demo demo(s, frames, rlfd::SampleLayout::pose8(), "moving");
  CHECK(demo.has_moving_frames());
  CHECK(demo.num_frames() == 2);
  for (int n = 0; n < 20; ++n) {
    RLFD_CHECK_APPROX(demo.frame(0, n).b, frames[0][static_cast<std::size_t>(n)].b, 0, 0);
    RLFD_CHECK_APPROX(demo.frame(1, n).A, frames[1][static_cast<std::size_t>(n)].A, 0, 0);
  }
  const auto local = demo.local_samples(1);
  for (Eigen::Index n = 0; n < 20; ++n)
    RLFD_CHECK_APPROX(frames[1][static_cast<std::size_t>(n)].to_world(local.col(n)), s.col(n).eval(), 10 * tol, 0);

  frames[1].pop_back();
  CHECK_THROWS_WITH(Demo(s, frames, rlfd::SampleLayout::pose8(), "moving"),
                    Catch::Contains("moving: task frame 1 has 19 poses") && Catch::Contains("N = 20"));
}

TEMPLATE_TEST_CASE("Demonstration validation names the problem and the index", "[core][demonstration]", float, double) {
  using Scalar = TestType;
  using Demo = rlfd::Demonstration<Scalar>;
  using F = rlfd::TaskFrame<Scalar>;
  using S = typename Demo::Samples;
  const auto layout = rlfd::SampleLayout::pose8();
  const auto good = pose_samples<Scalar, Eigen::Dynamic>(30);
  const std::vector<F> frames{some_frame<Scalar, Eigen::Dynamic>(1)};
  REQUIRE_NOTHROW(Demo(good, frames, layout, "demo 2"));

  // N = 0.
  CHECK_THROWS_AS(Demo(S(8, 0), frames, layout, "demo 2"), std::invalid_argument);
  CHECK_THROWS_WITH(Demo(S(8, 0), frames, layout, "demo 2"), Catch::Contains("demo 2") && Catch::Contains("N = 0"));
  // Wrong D: against the layout, and against the frames.
  CHECK_THROWS_WITH(Demo(S::Zero(7, 5), frames, layout, "demo 2"),
                    Catch::Contains("D = 7") && Catch::Contains("expects D = 8"));
  auto plain = rlfd::SampleLayout::time_first();
  S nine = S::Zero(9, 3);
  nine.row(0) << 0, 1, 2;
  CHECK_THROWS_WITH(Demo(nine, frames, plain, "demo 2"),
                    Catch::Contains("task frame 0 has dimension 8") && Catch::Contains("D = 9"));
  // NaN and inf, with the sample index and the dimension.
  {
    S bad = good;
    bad(2, 17) = std::numeric_limits<Scalar>::quiet_NaN();
    CHECK_THROWS_WITH(Demo(bad, frames, layout, "demo 2"),
                      Catch::Contains("sample 17") && Catch::Contains("dimension 2") && Catch::Contains("NaN"));
    bad = good;
    bad(5, 3) = -std::numeric_limits<Scalar>::infinity();
    CHECK_THROWS_WITH(Demo(bad, frames, layout, "demo 2"),
                      Catch::Contains("sample 3") && Catch::Contains("dimension 5") && Catch::Contains("infinite"));
  }
  // Time not strictly increasing (equal, and decreasing).
  {
    S bad = good;
    bad(0, 12) = bad(0, 11);
    CHECK_THROWS_WITH(Demo(bad, frames, layout, "demo 2"),
                      Catch::Contains("time is not strictly increasing at sample 12"));
    bad = good;
    bad(0, 29) = Scalar(-1);
    CHECK_THROWS_WITH(Demo(bad, frames, layout, "demo 2"), Catch::Contains("at sample 29"));
  }
  // A quaternion off unit norm beyond the tolerance.
  {
    S bad = good;
    bad.col(21).template segment<4>(4) *= Scalar(1.01);
    CHECK_THROWS_WITH(Demo(bad, frames, layout, "demo 2"),
                      Catch::Contains("quaternion of sample 21") && Catch::Contains("has norm 1.0"));
    auto loose = layout;
    loose.quaternion_tolerance = 0.05;
    const Demo ok(bad, frames, loose, "demo 2");
    CHECK(ok.samples().col(21).template segment<4>(4).norm() ==
          Approx(1.0).epsilon(10 * std::numeric_limits<Scalar>::epsilon()));
    bad.col(21).template segment<4>(4).setZero();
    CHECK_THROWS_WITH(Demo(bad, frames, loose, "demo 2"), Catch::Contains("quaternion of sample 21"));
  }
  // Layout rows that do not fit.
  {
    auto bad_layout = layout;
    bad_layout.expected_dim = -1;
    bad_layout.quaternion_row = 6;
    CHECK_THROWS_WITH(Demo(good, frames, bad_layout, "demo 2"), Catch::Contains("quaternion rows [6, 10)"));
    bad_layout = layout;
    bad_layout.time_row = 5;
    CHECK_THROWS_WITH(Demo(good, frames, bad_layout, "demo 2"), Catch::Contains("inside the quaternion rows"));
    bad_layout = layout;
    bad_layout.time_row = 8;
    CHECK_THROWS_WITH(Demo(good, frames, bad_layout, "demo 2"), Catch::Contains("time row 8"));
  }
  // A malformed frame, constant and moving.
  {
    F singular = frames[0];
    singular.A.setZero();
    CHECK_THROWS_WITH(Demo(good, std::vector<F>{frames[0], singular}, layout, "demo 2"),
                      Catch::Contains("demo 2: task frame 1") && Catch::Contains("singular"));
    std::vector<std::vector<F>> moving(1, std::vector<F>(30, frames[0]));
    moving[0][13] = singular;
    CHECK_THROWS_WITH(Demo(good, moving, layout, "demo 2"),
                      Catch::Contains("task frame 0 at sample 13") && Catch::Contains("singular"));
  }
  // No frames at all is allowed (a plain GMM demonstration); time() needs a time row.
  const Demo no_frames(good, std::vector<F>{}, layout, "demo 2");
  CHECK(no_frames.num_frames() == 0);
  const Demo untimed(good, frames, rlfd::SampleLayout::plain(), "demo 2");
  CHECK_THROWS_WITH(untimed.time(), Catch::Contains("no time row"));
}

TEST_CASE("2-D time-first demonstrations (pbdlib / LASA layout)", "[core][demonstration]") {
  using Demo = rlfd::Demonstration<double, 3>;
  Demo::Samples s(3, 4);
  s << 0.0, 0.1, 0.2, 0.3, 1, 2, 3, 4, 5, 6, 7, 8;
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  a.bottomRightCorner<2, 2>() << 0, -1, 1, 0;
  const rlfd::TaskFrame<double, 3> f(a, Eigen::Vector3d(0, 1, 1));
  const Demo demo(s, {f}, rlfd::SampleLayout::time_first(), "letter G, demo 1");
  const auto local = demo.local_samples(0);
  // Rotation by +90 degrees about the origin shifted by (1, 1): local = R^T (x - b); time passes through.
  RLFD_CHECK_APPROX(local.row(0).eval(), s.row(0).eval(), 0, 0);
  CHECK(local(1, 0) == Approx(4.0));  // R^T (0, 4) = (4, 0)
  CHECK(local(2, 0) == Approx(0.0).margin(1e-15));
}
