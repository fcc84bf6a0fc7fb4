// Tests of rlfd/core/quaternion.hpp. Oracles: Eigen::Quaternion (Hamilton convention, independent
// storage and code), rotation matrices, closed-form angle/axis constructions, round trips.
#include "rlfd/core/quaternion.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"

namespace {

template <typename Scalar>
using Vec3 = Eigen::Matrix<Scalar, 3, 1>;

template <typename Scalar>
rlfd::Quaternion<Scalar> random_unit_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector4d q(normal(rng), normal(rng), normal(rng), normal(rng));
  q.normalize();
  return q.cast<Scalar>();
}

template <typename Scalar>
Vec3<Scalar> random_unit_axis(std::mt19937& rng) {
  std::normal_distribution<double> normal(0.0, 1.0);
  Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
  return v.normalized().cast<Scalar>();
}

// Eigen::Quaternion from (w, x, y, z); its constructor takes w first.
template <typename Scalar>
Eigen::Quaternion<Scalar> to_eigen(const rlfd::Quaternion<Scalar>& q) {
  return Eigen::Quaternion<Scalar>(q(0), q(1), q(2), q(3));
}

template <typename Scalar>
rlfd::Quaternion<Scalar> from_eigen(const Eigen::Quaternion<Scalar>& q) {
  return rlfd::Quaternion<Scalar>(q.w(), q.x(), q.y(), q.z());
}

// Equal up to the sign q ~ -q.
template <typename Scalar>
bool same_rotation(const rlfd::Quaternion<Scalar>& a, const rlfd::Quaternion<Scalar>& b, Scalar tol) {
  return (a - b).cwiseAbs().maxCoeff() <= tol || (a + b).cwiseAbs().maxCoeff() <= tol;
}

// Angle of the relative rotation from rotation matrices, computed in long double (independent oracle):
// cos θ = (tr(Ra^T Rb) − 1) / 2.
template <typename Scalar>
long double rotation_matrix_angle(const rlfd::Quaternion<Scalar>& a, const rlfd::Quaternion<Scalar>& b) {
  const Eigen::Matrix<long double, 3, 3> ra = to_eigen<long double>(a.template cast<long double>()).toRotationMatrix();
  const Eigen::Matrix<long double, 3, 3> rb = to_eigen<long double>(b.template cast<long double>()).toRotationMatrix();
  long double c = ((ra.transpose() * rb).trace() - 1.0L) / 2.0L;
  c = std::max(-1.0L, std::min(1.0L, c));
  return std::acos(c);
}

}  // namespace

TEMPLATE_TEST_CASE("Hamilton product matches Eigen::Quaternion and the basis rules", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  const Q one(1, 0, 0, 0), i(0, 1, 0, 0), j(0, 0, 1, 0), k(0, 0, 0, 1);
  RLFD_CHECK_APPROX(rlfd::quat_multiply(i, j), k, 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_multiply(j, k), i, 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_multiply(k, i), j, 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_multiply(i, i), (-one).eval(), 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_multiply(j, i), (-k).eval(), 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_identity<Scalar>(), one, 0, 0);

  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const Q a = random_unit_quaternion<Scalar>(rng);
    const Q b = random_unit_quaternion<Scalar>(rng);
    const Q ab = rlfd::quat_multiply(a, b);
    RLFD_CHECK_APPROX(ab, from_eigen<Scalar>(to_eigen(a) * to_eigen(b)), tol, 0);
    // Composition of rotations: R(a ⊗ b) = R(a) R(b).
    RLFD_CHECK_APPROX(rlfd::quat_to_rotation(ab), (rlfd::quat_to_rotation(a) * rlfd::quat_to_rotation(b)).eval(), tol,
                      0);
    // Conjugate is the inverse of a unit quaternion.
    RLFD_CHECK_APPROX(rlfd::quat_multiply(a, rlfd::quat_conjugate(a)), one, tol, 0);
    // Works on blocks of a larger vector.
    Eigen::Matrix<Scalar, 8, 1> x;
    x << Scalar(0.5), Scalar(1), Scalar(2), Scalar(3), a;
    RLFD_CHECK_APPROX(rlfd::quat_multiply(x.template segment<4>(4), b), ab, 0, 0);
    RLFD_CHECK_APPROX(rlfd::quat_multiply(x.segment(4, 4), b), ab, 0, 0);
  }
}

TEMPLATE_TEST_CASE("Left and right multiplication matrices reproduce the product", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  using M4 = Eigen::Matrix<Scalar, 4, 4>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    // Arbitrary (non-unit) quaternions: the matrices are linear in both arguments.
    const Q a(Scalar(u(rng)), Scalar(u(rng)), Scalar(u(rng)), Scalar(u(rng)));
    const Q b(Scalar(u(rng)), Scalar(u(rng)), Scalar(u(rng)), Scalar(u(rng)));
    const Q ab = rlfd::quat_multiply(a, b);
    RLFD_CHECK_APPROX((rlfd::quat_left_matrix(a) * b).eval(), ab, 10 * tol, tol);
    RLFD_CHECK_APPROX((rlfd::quat_right_matrix(b) * a).eval(), ab, 10 * tol, tol);
    // Left and right multiplications commute (associativity): L(a) R(b) = R(b) L(a).
    RLFD_CHECK_APPROX((rlfd::quat_left_matrix(a) * rlfd::quat_right_matrix(b)).eval(),
                      (rlfd::quat_right_matrix(b) * rlfd::quat_left_matrix(a)).eval(), 100 * tol, tol);
    // For a unit quaternion L is orthogonal with L^T = L(q*).
    const Q q = random_unit_quaternion<Scalar>(rng);
    const M4 l = rlfd::quat_left_matrix(q);
    RLFD_CHECK_APPROX((l.transpose() * l).eval(), M4::Identity().eval(), tol, 0);
    RLFD_CHECK_APPROX(l.transpose().eval(), rlfd::quat_left_matrix(rlfd::quat_conjugate(q)), 0, 0);
  }
}

TEMPLATE_TEST_CASE("quat_angle equals the rotation-matrix angle and is sign-invariant", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(13);
  for (int trial = 0; trial < 300; ++trial) {
    const Q a = random_unit_quaternion<Scalar>(rng);
    const Q b = random_unit_quaternion<Scalar>(rng);
    const Scalar theta = rlfd::quat_angle(a, b);
    CHECK(theta >= Scalar(0));
    CHECK(theta <= Scalar(3.14159265358979323846));
    // acos of the trace loses accuracy near 0 and pi; compare where it is well-conditioned.
    const long double oracle = rotation_matrix_angle(a, b);
    if (oracle > 0.05L && oracle < 3.09L) CHECK(std::abs(static_cast<long double>(theta) - oracle) < 10.0L * tol);
    CHECK(rlfd::quat_angle((-a).eval(), b) == Approx(theta).margin(10 * eps));
    CHECK(rlfd::quat_angle(a, (-b).eval()) == Approx(theta).margin(10 * eps));
    CHECK(rlfd::quat_angle(b, a) == Approx(theta).margin(10 * eps));
    // Scale-invariant: the inputs need not be normalised.
    CHECK(rlfd::quat_angle((Scalar(3) * a).eval(), (Scalar(0.25) * b).eval()) == Approx(theta).margin(20 * eps));
  }
}

TEMPLATE_TEST_CASE("quat_angle is accurate near 0 and near pi", "[core][quaternion]", float, double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar pi = Scalar(3.14159265358979323846);
  std::mt19937 rng(14);
  for (int trial = 0; trial < 50; ++trial) {
    const Q q = random_unit_quaternion<Scalar>(rng);
    const Vec3<Scalar> axis = random_unit_axis<Scalar>(rng);
    CHECK(rlfd::quat_angle(q, q) == Approx(Scalar(0)).margin(4 * std::numeric_limits<Scalar>::epsilon()));
    CHECK(rlfd::quat_angle(q, (-q).eval()) == Approx(Scalar(0)).margin(4 * std::numeric_limits<Scalar>::epsilon()));
    const Scalar eps = std::numeric_limits<Scalar>::epsilon();
    for (const Scalar small : {Scalar(1e-3), Scalar(1e-5), Scalar(1e-7), Scalar(1e-12)}) {
      // From the identity, a small rotation's angle is recovered to relative precision (an acos of the
      // dot product would return 0 below sqrt(eps)).
      const Q e = rlfd::quat_exp((small * axis).eval());
      CHECK(rlfd::quat_angle(rlfd::quat_identity<Scalar>(), e) == Approx(small).epsilon(10 * eps));
      // From a random q, the composed r carries rounding of order eps: absolute accuracy.
      const Q r = rlfd::quat_multiply(q, e);
      CHECK(rlfd::quat_angle(q, r) == Approx(small).margin(16 * eps));
      // Near pi: a rotation by pi - small.
      const Q s = rlfd::quat_multiply(q, rlfd::quat_exp(((pi - small) * axis).eval()));
      CHECK(rlfd::quat_angle(q, s) == Approx(pi - small).epsilon(10 * std::numeric_limits<Scalar>::epsilon()));
    }
    const Q half_turn = rlfd::quat_multiply(q, Q(0, axis(0), axis(1), axis(2)));
    CHECK(rlfd::quat_angle(q, half_turn) == Approx(pi).epsilon(10 * std::numeric_limits<Scalar>::epsilon()));
  }
}

TEMPLATE_TEST_CASE("quat_exp matches angle-axis and quat_log inverts it", "[core][quaternion]", float, double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  const Scalar pi = Scalar(3.14159265358979323846);
  std::mt19937 rng(15);
  std::uniform_real_distribution<double> angle_dist(0.0, 0.999 * 3.14159265358979323846);
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3<Scalar> axis = random_unit_axis<Scalar>(rng);
    const Scalar angle = Scalar(angle_dist(rng));
    const Vec3<Scalar> v = angle * axis;
    const Q q = rlfd::quat_exp(v);
    CHECK(q.norm() == Approx(Scalar(1)).epsilon(10 * std::numeric_limits<Scalar>::epsilon()));
    // Oracle: Eigen's AngleAxis.
    const Q oracle = from_eigen<Scalar>(Eigen::Quaternion<Scalar>(Eigen::AngleAxis<Scalar>(angle, axis)));
    RLFD_CHECK_APPROX(q, oracle, tol, 0);
    // log(exp(v)) = v for |v| < pi.
    RLFD_CHECK_APPROX(rlfd::quat_log(q), v, 10 * tol, 10 * tol);
    // exp(log(q)) = ±q for any unit q; and log is sign- and scale-invariant.
    const Q p = random_unit_quaternion<Scalar>(rng);
    CHECK(same_rotation(rlfd::quat_exp(rlfd::quat_log(p)), p, 10 * tol));
    RLFD_CHECK_APPROX(rlfd::quat_log((-p).eval()), rlfd::quat_log(p), tol, tol);
    RLFD_CHECK_APPROX(rlfd::quat_log((Scalar(7) * p).eval()), rlfd::quat_log(p), 10 * tol, 10 * tol);
    CHECK(rlfd::quat_log(p).norm() <= pi * (Scalar(1) + tol));
    // The log's norm is the rotation angle from the identity.
    CHECK(rlfd::quat_log(p).norm() ==
          Approx(rlfd::quat_angle(rlfd::quat_identity<Scalar>(), p)).epsilon(10 * tol).margin(10 * tol));
  }
}

TEMPLATE_TEST_CASE("quat_log and quat_exp at the identity, tiny, huge and NaN inputs", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Q one = rlfd::quat_identity<Scalar>();
  RLFD_CHECK_APPROX(rlfd::quat_log(one), Vec3<Scalar>::Zero().eval(), 0, 0);
  RLFD_CHECK_APPROX(rlfd::quat_exp(Vec3<Scalar>::Zero()), one, 0, 0);
  // Tiny rotation vectors: exp(v) = (1, v/2) to first order, log recovers v to relative precision.
  for (const Scalar tiny : {Scalar(1e-30), Scalar(1e-20), Scalar(1e-8), Scalar(1e-4)}) {
    const Vec3<Scalar> v(tiny, Scalar(-2) * tiny, Scalar(0.5) * tiny);
    const Q q = rlfd::quat_exp(v);
    CHECK(q(0) == Approx(std::cos(Scalar(0.5) * v.norm())).epsilon(eps));
    RLFD_CHECK_APPROX(q.template tail<3>().eval(), (Scalar(0.5) * v).eval(), 0, 2 * eps + tiny * tiny);
    RLFD_CHECK_APPROX(rlfd::quat_log(q), v, 0, 4 * eps);
  }
  // Huge rotation vectors still give unit quaternions.
  for (const Scalar huge : {Scalar(1e3), Scalar(1e6), Scalar(1e30)}) {
    const Q q = rlfd::quat_exp(Vec3<Scalar>(huge, huge, Scalar(0)));
    CHECK(q.allFinite());
    CHECK(q.norm() == Approx(Scalar(1)).epsilon(10 * eps));
  }
  // Huge and tiny quaternions (not unit) have the same log as their normalised version.
  std::mt19937 rng(16);
  const Q p = random_unit_quaternion<Scalar>(rng);
  const Scalar big = std::numeric_limits<Scalar>::max() / Scalar(4);
  const Scalar small = std::numeric_limits<Scalar>::min() * Scalar(4);
  RLFD_CHECK_APPROX(rlfd::quat_log((big * p).eval()), rlfd::quat_log(p), 10 * eps, 10 * eps);
  RLFD_CHECK_APPROX(rlfd::quat_log((small * p).eval()), rlfd::quat_log(p), 10 * eps, 10 * eps);
  CHECK(rlfd::quat_angle((big * p).eval(), (small * p).eval()) == Approx(Scalar(0)).margin(100 * eps));
  RLFD_CHECK_APPROX(rlfd::quat_to_rotation((big * p).eval()), rlfd::quat_to_rotation(p), 10 * eps, 0);
  // Half-turn (w = 0): angle pi exactly.
  CHECK(rlfd::quat_log(Q(0, 0, 0, 1)).norm() == Approx(Scalar(3.14159265358979323846)).epsilon(eps));
  // NaN in, NaN out; the zero quaternion has no log.
  CHECK(rlfd::quat_log(Q(nan, 0, 0, 0)).hasNaN());
  CHECK(rlfd::quat_log(Q(0, 0, 0, 0)).hasNaN());
  CHECK(rlfd::quat_exp(Vec3<Scalar>(nan, 0, 0)).hasNaN());
  CHECK(std::isnan(rlfd::quat_angle(Q(nan, 0, 0, 0), one)));
}

TEMPLATE_TEST_CASE("quat_log and quat_exp are smooth across the series threshold", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using VecX = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
  // d/dv log(exp(v)) = I everywhere in |v| < pi; a jump between the series and the closed form would
  // show up in the finite-difference Jacobian.
  const Scalar threshold = std::sqrt(std::sqrt(std::numeric_limits<Scalar>::epsilon()));
  const Scalar fd_tol = std::is_same<Scalar, float>::value ? Scalar(2e-2) : Scalar(1e-7);
  std::mt19937 rng(17);
  for (const Scalar r : {threshold * Scalar(0.5), threshold, threshold * Scalar(2), Scalar(1), Scalar(3)}) {
    const Vec3<Scalar> axis = random_unit_axis<Scalar>(rng);
    const VecX v = (r * axis).eval();
    const auto f = [](const VecX& x) -> VecX { return rlfd::quat_log(rlfd::quat_exp(x)); };
    const auto jac = rlfd::test::central_jacobian<Scalar>(f, v);
    RLFD_CHECK_APPROX(jac, (Eigen::Matrix<Scalar, 3, 3>::Identity()).eval(), fd_tol, 0);
    // Continuity of exp at the threshold: the closed form and the series agree there.
    // quat_exp switches to its series when max |v_i| < threshold / 2.
    const Scalar switch_scale = Scalar(0.5) * threshold / axis.cwiseAbs().maxCoeff();
    const Vec3<Scalar> at = switch_scale * axis;
    const Vec3<Scalar> just_below = (switch_scale * (Scalar(1) - std::numeric_limits<Scalar>::epsilon())) * axis;
    RLFD_CHECK_APPROX(rlfd::quat_exp(at), rlfd::quat_exp(just_below), 4 * std::numeric_limits<Scalar>::epsilon(), 0);
  }
}

TEMPLATE_TEST_CASE("quat_normalized refuses zero and non-finite quaternions", "[core][quaternion]", float, double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  const Scalar eps = std::numeric_limits<Scalar>::epsilon();
  CHECK_THROWS_AS(rlfd::quat_normalized(Q::Zero()), std::invalid_argument);
  CHECK_THROWS_WITH(rlfd::quat_normalized(Q::Zero()), Catch::Contains("zero quaternion"));
  CHECK_THROWS_WITH(rlfd::quat_normalized(Q(std::numeric_limits<Scalar>::quiet_NaN(), 0, 0, 0)),
                    Catch::Contains("not finite"));
  CHECK_THROWS_WITH(rlfd::quat_normalized(Q(std::numeric_limits<Scalar>::infinity(), 0, 0, 0)),
                    Catch::Contains("not finite"));
  const Q q = rlfd::quat_normalized(Q(1, 2, 3, 4));
  CHECK(q.norm() == Approx(Scalar(1)).epsilon(2 * eps));
  RLFD_CHECK_APPROX(q, (Q(1, 2, 3, 4) / std::sqrt(Scalar(30))).eval(), 2 * eps, 0);
  // Tiny and huge inputs normalise without underflow or overflow.
  const Scalar tiny = std::numeric_limits<Scalar>::denorm_min();
  RLFD_CHECK_APPROX(rlfd::quat_normalized(Q(0, tiny, 0, 0)), Q(0, 1, 0, 0), 0, 0);
  const Scalar huge = std::numeric_limits<Scalar>::max();
  RLFD_CHECK_APPROX(rlfd::quat_normalized(Q(huge, huge, 0, 0)), Q(std::sqrt(Scalar(0.5)), std::sqrt(Scalar(0.5)), 0, 0),
                    2 * eps, 0);
}

TEMPLATE_TEST_CASE("Rotation matrix conversions round-trip, including half turns", "[core][quaternion]", float,
                   double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  using M3 = Eigen::Matrix<Scalar, 3, 3>;
  const Scalar tol = rlfd::test::default_tolerance<Scalar>();
  std::mt19937 rng(18);
  for (int trial = 0; trial < 300; ++trial) {
    const Q q = random_unit_quaternion<Scalar>(rng);
    const M3 r = rlfd::quat_to_rotation(q);
    RLFD_CHECK_APPROX(r, to_eigen(q).toRotationMatrix(), tol, 0);
    CHECK(r.determinant() == Approx(Scalar(1)).epsilon(tol));
    const Q back = rlfd::rotation_to_quat(r);
    CHECK(back(0) >= Scalar(0));
    CHECK(same_rotation(back, q, 10 * tol));
  }
  // Half turns about each axis and about a generic axis (trace = -1: the w = 0 branch is exercised).
  const M3 rx = (M3() << 1, 0, 0, 0, -1, 0, 0, 0, -1).finished();
  const M3 ry = (M3() << -1, 0, 0, 0, 1, 0, 0, 0, -1).finished();
  const M3 rz = (M3() << -1, 0, 0, 0, -1, 0, 0, 0, 1).finished();
  CHECK(same_rotation(rlfd::rotation_to_quat(rx), Q(0, 1, 0, 0), tol));
  CHECK(same_rotation(rlfd::rotation_to_quat(ry), Q(0, 0, 1, 0), tol));
  CHECK(same_rotation(rlfd::rotation_to_quat(rz), Q(0, 0, 0, 1), tol));
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3<Scalar> axis = random_unit_axis<Scalar>(rng);
    const Q half(0, axis(0), axis(1), axis(2));
    CHECK(same_rotation(rlfd::rotation_to_quat(rlfd::quat_to_rotation(half)), half, 10 * tol));
  }
  RLFD_CHECK_APPROX(rlfd::rotation_to_quat(M3::Identity()), rlfd::quat_identity<Scalar>(), 0, 0);
}

TEMPLATE_TEST_CASE("make_hemisphere_continuous removes sign jumps without changing rotations", "[core][quaternion]",
                   float, double) {
  using Scalar = TestType;
  using Q = rlfd::Quaternion<Scalar>;
  using Q4X = Eigen::Matrix<Scalar, 4, Eigen::Dynamic>;
  std::mt19937 rng(19);
  std::bernoulli_distribution flip(0.5);
  // A smooth path of rotations, with random signs.
  const Q start = random_unit_quaternion<Scalar>(rng);
  const Vec3<Scalar> omega(Scalar(0.3), Scalar(-0.2), Scalar(0.1));
  const int n = 100;
  Q4X smooth(4, n), signed_seq(4, n);
  for (int i = 0; i < n; ++i) {
    smooth.col(i) = rlfd::quat_multiply(start, rlfd::quat_exp((Scalar(i) * omega).eval()));
    signed_seq.col(i) = flip(rng) ? (-smooth.col(i)).eval() : smooth.col(i).eval();
  }
  Q4X seq = signed_seq;
  rlfd::make_hemisphere_continuous(seq);
  for (int i = 0; i < n; ++i) {
    CHECK((seq.col(i) == signed_seq.col(i) || seq.col(i) == (-signed_seq.col(i)).eval()));
    if (i > 0) CHECK(seq.col(i).dot(seq.col(i - 1)) >= Scalar(0));
  }
  CHECK(seq.col(0) == signed_seq.col(0));
  // With a reference, the first column goes to the reference's hemisphere.
  Q4X seq2 = signed_seq;
  rlfd::make_hemisphere_continuous(seq2, (-signed_seq.col(0)).eval());
  CHECK(seq2.col(0) == (-signed_seq.col(0)).eval());
  CHECK(seq2 == (-seq).eval());
  // On the quaternion rows of a larger sample matrix (a temporary block) and through Eigen::Ref.
  Eigen::Matrix<Scalar, 8, Eigen::Dynamic> samples(8, n);
  samples.setZero();
  samples.middleRows(4, 4) = signed_seq;
  rlfd::make_hemisphere_continuous(samples.template middleRows<4>(4));
  CHECK(samples.middleRows(4, 4) == seq);
  Q4X seq3 = signed_seq;
  Eigen::Ref<Q4X> ref(seq3);
  rlfd::make_hemisphere_continuous(ref);
  CHECK(seq3 == seq);
  // Empty sequence: nothing to do.
  Q4X empty(4, 0);
  rlfd::make_hemisphere_continuous(empty);
  CHECK(empty.cols() == 0);
}

TEST_CASE("Quaternion functions do not allocate", "[core][quaternion]") {
  using Q = rlfd::Quaternion<double>;
  std::mt19937 rng(20);
  const Q a = random_unit_quaternion<double>(rng);
  const Q b = random_unit_quaternion<double>(rng);
  Eigen::Matrix<double, 4, Eigen::Dynamic> seq(4, 16);
  seq.setRandom();
  double sink = 0.0;
  RLFD_REQUIRE_NO_ALLOC {
    const Q ab = rlfd::quat_multiply(a, b);
    const Eigen::Vector3d v = rlfd::quat_log(ab);
    const Q e = rlfd::quat_exp(v);
    sink += rlfd::quat_angle(e, ab) + rlfd::quat_left_matrix(a).sum() + rlfd::quat_right_matrix(b).sum() +
            rlfd::quat_to_rotation(a).sum() + rlfd::rotation_to_quat(rlfd::quat_to_rotation(b)).sum();
    rlfd::make_hemisphere_continuous(seq);
  }
  CHECK(std::isfinite(sink));
}
