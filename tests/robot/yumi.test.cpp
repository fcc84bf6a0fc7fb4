// YuMi models against independent oracles: Orocos KDL on the public URDF (80 reference rows, both
// arms, both geometries) and central finite differences of the forward kinematics.
#include "rlfd/robot/yumi.hpp"
#include "rlfd/io/csv.hpp"

#include "support/approx.hpp"
#include "support/finite_difference.hpp"
#include "support/no_alloc.hpp"
#include "support/peer_data.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

struct KdlRow {
  int id;
  Eigen::Matrix<double, 7, 1> q;
  Eigen::Vector3d tcp_p;
  Eigen::Vector4d tcp_q;  // w, x, y, z
  Eigen::Vector3d tool0_p;
  Eigen::Vector4d tool0_q;
  Eigen::Matrix<double, 6, 7> J;
};

// The numeric rows of a CSV file with a header line and '#' comments, by the library's reader.
std::vector<std::vector<double>> read_numeric_rows(const std::string& path) {
  const rlfd::CsvTable table = rlfd::read_csv(path);
  std::vector<std::vector<double>> rows(static_cast<std::size_t>(table.values.rows()));
  for (Eigen::Index i = 0; i < table.values.rows(); ++i)
    for (Eigen::Index j = 0; j < table.values.cols(); ++j)
      rows[static_cast<std::size_t>(i)].push_back(table.values(i, j));
  return rows;
}

std::vector<KdlRow> read_kdl_rows(const std::string& file) {
  const std::string path = std::string(RLFD_TEST_DATA_DIR) + "/yumi/" + file;
  INFO("reading " << path);
  REQUIRE(std::ifstream(path).good());
  std::vector<KdlRow> rows;
  for (const std::vector<double>& v : read_numeric_rows(path)) {
    REQUIRE(v.size() == 64u);
    KdlRow r;
    r.id = static_cast<int>(v[0]);
    for (int i = 0; i < 7; ++i) r.q(i) = v[static_cast<std::size_t>(1 + i)];
    r.tcp_p = Eigen::Vector3d(v[8], v[9], v[10]);
    r.tcp_q = Eigen::Vector4d(v[11], v[12], v[13], v[14]);
    r.tool0_p = Eigen::Vector3d(v[15], v[16], v[17]);
    r.tool0_q = Eigen::Vector4d(v[18], v[19], v[20], v[21]);
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 7; ++j) r.J(i, j) = v[static_cast<std::size_t>(22 + 7 * i + j)];
    rows.push_back(r);
  }
  return rows;
}

// Rotation matrix of a unit quaternion (w, x, y, z): the textbook formula, independent of the chain.
Eigen::Matrix3d rotation_of(const Eigen::Vector4d& q) {
  const double w = q(0), x = q(1), y = q(2), z = q(3);
  Eigen::Matrix3d R;
  R << 1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),  //
      2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),   //
      2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y);
  return R;
}

// Rotation angle between two rotation matrices (robust near 0 via the skew part).
double rotation_distance(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d E = A.transpose() * B;
  const Eigen::Vector3d s(E(2, 1) - E(1, 2), E(0, 2) - E(2, 0), E(1, 0) - E(0, 1));
  return std::atan2(0.5 * s.norm(), 0.5 * (E.trace() - 1.0));
}

template <typename Scalar>
Scalar fk_tolerance() {
  // The oracle agrees with an exact-pi/2 DH table to ~3e-11; float is limited by its epsilon.
  return std::max(Scalar(1e-10), Scalar(256) * std::numeric_limits<Scalar>::epsilon());
}

template <typename Scalar>
Scalar jacobian_tolerance() {
  return std::max(Scalar(1e-9), Scalar(256) * std::numeric_limits<Scalar>::epsilon());
}

template <typename Model, typename Scalar>
void check_against_kdl(const std::string& file) {
  using Tcp = rlfd::SerialChain<Model, Scalar>;
  using Tool0 = rlfd::SerialChain<rlfd::YumiArm<Model::side, Model::geometry, rlfd::YumiTool::kTool0>, Scalar>;
  const Tcp tcp_chain;
  const Tool0 tool0_chain;
  typename Tcp::Data data;
  typename Tool0::Data data0;
  typename Tcp::Jacobian J;
  const auto rows = read_kdl_rows(file);
  REQUIRE(rows.size() == 20u);
  const double tol = static_cast<double>(fk_tolerance<Scalar>());
  const double jtol = static_cast<double>(jacobian_tolerance<Scalar>());
  for (const KdlRow& r : rows) {
    INFO(file << " row id " << r.id);
    const typename Tcp::JointVector q = r.q.cast<Scalar>();
    tcp_chain.forward_kinematics(q, data);
    tcp_chain.tool_jacobian(data, J);
    tool0_chain.forward_kinematics(q, data0);
    RLFD_CHECK_APPROX(data.p_tool.template cast<double>(), r.tcp_p, tol, 0.0);
    RLFD_CHECK_APPROX(data0.p_tool.template cast<double>(), r.tool0_p, tol, 0.0);
    CHECK(rotation_distance(data.R_tool.template cast<double>(), rotation_of(r.tcp_q)) <= tol);
    CHECK(rotation_distance(data0.R_tool.template cast<double>(), rotation_of(r.tool0_q)) <= tol);
    // tool0 is DH frame 7 itself.
    RLFD_CHECK_APPROX(data.p[7].template cast<double>(), r.tool0_p, tol, 0.0);
    RLFD_CHECK_APPROX(J.template cast<double>(), r.J, jtol, 0.0);
  }
}

}  // namespace

TEMPLATE_TEST_CASE("YuMi FK and tool Jacobian match Orocos KDL on the URDF (80 rows)", "[robot][yumi][kdl]", double,
                   float) {
  using namespace rlfd;
  SECTION("left, urdf") { check_against_kdl<YumiLeftArm, TestType>("reference_configs_urdf_left.csv"); }
  SECTION("right, urdf") { check_against_kdl<YumiRightArm, TestType>("reference_configs_urdf_right.csv"); }
  SECTION("left, abb") { check_against_kdl<YumiLeftArmAbb, TestType>("reference_configs_abb_left.csv"); }
  SECTION("right, abb") { check_against_kdl<YumiRightArmAbb, TestType>("reference_configs_abb_right.csv"); }
}

TEST_CASE("the geometries differ only in the elbow, the arms only in the base", "[robot][yumi]") {
  using namespace rlfd;
  CHECK(YumiLeftArm::dh[2].a == 0.04188);
  CHECK(YumiLeftArmAbb::dh[2].a == 0.0405);
  CHECK(YumiLeftArmAbb::dh[2].d == 0.2515);
  for (std::size_t i = 0; i < 7; ++i) {
    CHECK(YumiLeftArm::dh[i].alpha == YumiRightArm::dh[i].alpha);
    if (i != 2) CHECK(YumiLeftArm::dh[i].a == YumiLeftArmAbb::dh[i].a);
  }
  // The base rotations are proper rotations.
  const SerialChain<YumiLeftArm> left;
  const SerialChain<YumiRightArm> right;
  CHECK((left.base_rotation() * left.base_rotation().transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-14);
  CHECK(std::abs(right.base_rotation().determinant() - 1.0) < 1e-14);
  CHECK(left.tool_translation()(2) == kYumiTcpOffset);
  // Physical order: the third joint is URDF joint_7 (±168.5°), the fourth joint_3 (−123.5°..80°).
  CHECK(YumiLeftArm::q_min[2] == -2.9408797896);
  CHECK(YumiLeftArm::q_max[3] == 1.3962634016);
}

namespace {

using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, double>;
using VectorX = Eigen::VectorXd;

// Position of a point with coordinates `local` in DH frame k, as a function of q (the oracle).
VectorX attached_point(const Chain& chain, const VectorX& q, int k, const Eigen::Vector3d& local) {
  Chain::Data d;
  chain.forward_kinematics(Chain::JointVector(q), d);
  return d.p[static_cast<std::size_t>(k)] + d.R[static_cast<std::size_t>(k)] * local;
}

Chain::JointVector random_q(const Chain& chain, std::mt19937& rng) {
  Chain::JointVector q;
  for (int i = 0; i < 7; ++i) {
    // Up to 20 % beyond the limits: FK is geometry and must not care.
    const double lo = chain.position_lower()(i), hi = chain.position_upper()(i);
    std::uniform_real_distribution<double> u(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo));
    q(i) = u(rng);
  }
  return q;
}

}  // namespace

TEST_CASE("YuMi point Jacobians match finite differences on every link (1000 configurations)", "[robot][yumi][fd]") {
  const Chain chain;
  std::mt19937 rng(20260613u);
  std::uniform_real_distribution<double> box(-0.15, 0.15);
  Chain::Data data;
  Chain::LinearJacobian J;
  double worst = 0.0;
  for (int trial = 0; trial < 1000; ++trial) {
    const Chain::JointVector q = random_q(chain, rng);
    chain.forward_kinematics(q, data);
    for (int k = 0; k <= 7; ++k) {
      const Eigen::Vector3d local(box(rng), box(rng), box(rng));
      const Eigen::Vector3d x = data.p[static_cast<std::size_t>(k)] + data.R[static_cast<std::size_t>(k)] * local;
      chain.point_jacobian(data, k, x, J);
      const Eigen::MatrixXd J_fd = rlfd::test::central_jacobian<double>(
          [&](const VectorX& qq) { return attached_point(chain, qq, k, local); }, VectorX(q));
      const double err = (J - J_fd).cwiseAbs().maxCoeff();
      worst = std::max(worst, err);
      if (err > 1e-8) {
        INFO("trial " << trial << ", frame " << k);
        RLFD_REQUIRE_APPROX(J, J_fd, 1e-8, 0.0);
      }
      // Columns from `frame` on are exactly zero.
      for (int j = k; j < 7; ++j) REQUIRE(J.col(j).isZero(0.0));
    }
  }
  INFO("worst |J - J_fd| = " << worst);
  CHECK(worst < 1e-8);
}

TEST_CASE("YuMi capsule points: the Jacobian of a capsule end point matches finite differences", "[robot][yumi][fd]") {
  const Chain chain;
  std::mt19937 rng(7u);
  Chain::Data data;
  Chain::LinearJacobian J;
  REQUIRE(Chain::num_capsules == 8);
  for (int trial = 0; trial < 100; ++trial) {
    const Chain::JointVector q = random_q(chain, rng);
    chain.forward_kinematics(q, data);
    for (int c = 0; c < Chain::num_capsules; ++c) {
      Eigen::Vector3d a, b;
      chain.capsule_segment(data, c, a, b);
      const int k = chain.capsule_frame(c);
      const Eigen::Vector3d local = Eigen::Vector3d(rlfd::YumiLeftArm::capsules[static_cast<std::size_t>(c)].p1.data());
      chain.point_jacobian(data, k, b, J);
      const Eigen::MatrixXd J_fd = rlfd::test::central_jacobian<double>(
          [&](const VectorX& qq) { return attached_point(chain, qq, k, local); }, VectorX(q));
      INFO("trial " << trial << ", capsule " << c);
      RLFD_REQUIRE_APPROX(J, J_fd, 1e-8, 0.0);
      RLFD_REQUIRE_APPROX(b, attached_point(chain, VectorX(q), k, local), 1e-15, 1e-15);
    }
  }
}

TEST_CASE("YuMi frame velocities match finite differences of FK along qdot (1000 configurations)",
          "[robot][yumi][fd]") {
  const Chain chain;
  std::mt19937 rng(99u);
  std::uniform_real_distribution<double> rate(-1.0, 1.0);
  std::uniform_real_distribution<double> box(-0.15, 0.15);
  Chain::Data data, dp, dm;
  const double h = 1e-6;
  for (int trial = 0; trial < 1000; ++trial) {
    const Chain::JointVector q = random_q(chain, rng);
    Chain::JointVector qd;
    for (int i = 0; i < 7; ++i) qd(i) = rate(rng) * chain.velocity_limit()(i);
    chain.forward_kinematics(q, data);
    chain.frame_velocities(qd, data);
    chain.forward_kinematics(q + h * qd, dp);
    chain.forward_kinematics(q - h * qd, dm);
    for (std::size_t k = 0; k <= 7; ++k) {
      INFO("trial " << trial << ", frame " << k);
      const Eigen::Vector3d v_fd = (dp.p[k] - dm.p[k]) / (2 * h);
      const Eigen::Matrix3d Rdot = (dp.R[k] - dm.R[k]) / (2 * h);
      const Eigen::Matrix3d W = Rdot * data.R[k].transpose();  // skew(w)
      const Eigen::Vector3d w_fd(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
      RLFD_REQUIRE_APPROX(data.v[k], v_fd, 1e-7, 1e-7);
      RLFD_REQUIRE_APPROX(data.w[k], w_fd, 1e-7, 1e-7);
      // A point d away from origin k (Eq. 5: v_B + w × d).
      const Eigen::Vector3d local(box(rng), box(rng), box(rng));
      const Eigen::Vector3d x = data.p[k] + data.R[k] * local;
      const Eigen::Vector3d xdot_fd = ((dp.p[k] + dp.R[k] * local) - (dm.p[k] + dm.R[k] * local)) / (2 * h);
      RLFD_REQUIRE_APPROX(chain.point_velocity(data, static_cast<int>(k), x), xdot_fd, 1e-7, 1e-7);
    }
  }
}

TEST_CASE("YuMi online calls do not allocate", "[robot][yumi][no_alloc]") {
  const Chain chain;
  Chain::Data data;
  Chain::Jacobian J;
  Chain::LinearJacobian Jp;
  Chain::JointVector q = Chain::JointVector::Constant(0.3);
  const Chain::JointVector qd = Chain::JointVector::Constant(0.1);
  Eigen::Vector3d a, b;
  double sink = 0.0;
  RLFD_REQUIRE_NO_ALLOC {
    for (int it = 0; it < 10; ++it) {
      chain.forward_kinematics(q, data);
      chain.tool_jacobian(data, J);
      chain.frame_velocities(qd, data);
      for (int c = 0; c < Chain::num_capsules; ++c) {
        chain.capsule_segment(data, c, a, b);
        chain.point_jacobian(data, chain.capsule_frame(c), b, Jp);
        sink += Jp.norm() + chain.capsule_radius(c);
      }
      q = chain.clamp_position(q + chain.clamp_velocity(qd));
      sink += chain.limit_margin(q) + (chain.within_limits(q) ? 1.0 : 0.0);
    }
  }
  CHECK(std::isfinite(sink));
}

// ------------------------------------------------------------------------------------------------
// A second, independent oracle for the ABB-nominal geometry: ten flange (tool0) poses read in ABB
// RobotStudio (robotstudio_cases.csv in the peer data, from rpiRobotics/yumi-ik). RobotStudio's arm
// base frame is DH frame 0 moved 0.206 m down its own z axis (one constant for all ten cases).

namespace {

template <typename Model>
void robotstudio_errors(const std::vector<std::vector<double>>& rows, double& worst_mm, double& worst_deg) {
  using C = rlfd::SerialChain<rlfd::YumiArm<Model::side, Model::geometry, rlfd::YumiTool::kTool0>>;
  const C chain;
  typename C::Data d;
  const double deg = 3.14159265358979323846 / 180.0;
  worst_mm = 0.0;
  worst_deg = 0.0;
  for (const auto& r : rows) {
    REQUIRE(r.size() == 14u);
    typename C::JointVector q;
    for (int i = 0; i < 7; ++i) q(i) = r[static_cast<std::size_t>(1 + i)] * deg;
    chain.forward_kinematics(q, d);
    const Eigen::Vector3d p = d.R[0].transpose() * (d.p[7] - d.p[0]) + Eigen::Vector3d(0, 0, 0.206);
    const Eigen::Matrix3d R = d.R[0].transpose() * d.R[7];
    const Eigen::Matrix3d R_rs = (Eigen::AngleAxisd(r[13] * deg, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(r[12] * deg, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(r[11] * deg, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
    worst_mm = std::max(worst_mm, (p * 1e3 - Eigen::Vector3d(r[8], r[9], r[10])).norm());
    worst_deg = std::max(worst_deg, rotation_distance(R, R_rs) / deg);
  }
}

}  // namespace

TEST_CASE("YuMi ABB-nominal geometry reproduces RobotStudio flange poses", "[robot][yumi][robotstudio]") {
  const std::string peer = RLFD_PEER_DATA_DIR;
  const std::string path = peer + "/yumi/robotstudio_cases.csv";
  if (peer.empty() || !std::ifstream(path).good()) {
    rlfd::test::peer_data_missing("yumi/robotstudio_cases.csv");
    return;
  }
  const auto rows = read_numeric_rows(path);
  REQUIRE(rows.size() == 10u);
  double mm = 0.0, degs = 0.0;
  robotstudio_errors<rlfd::YumiLeftArmAbb>(rows, mm, degs);
  INFO("abb: worst position error " << mm << " mm, orientation " << degs << " deg");
  CHECK(mm < 0.01);    // readings are given to 0.01 mm
  CHECK(degs < 0.01);  // and to 0.01 deg
  robotstudio_errors<rlfd::YumiLeftArm>(rows, mm, degs);
  INFO("urdf: worst position error " << mm << " mm");
  CHECK(mm > 1.0);  // the URDF's elbow misses RobotStudio by about 1.4 mm: the oracle discriminates
}
