// Link capsules: construction from fitted cylinders, containment of the gripper's two fitted
// cylinders in its single capsule (dense sampling), and the capsules moving with their frames.
#include "rlfd/robot/link_geometry.hpp"
#include "rlfd/robot/yumi.hpp"

#include "support/approx.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <random>

namespace {

Eigen::Vector3d vec(const std::array<double, 3>& a) { return Eigen::Vector3d(a[0], a[1], a[2]); }

// Distance from x to the segment a–b (the oracle: clamp the projection).
double segment_distance(const Eigen::Vector3d& x, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((x - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (x - (a + t * ab)).norm();
}

// Largest distance from the capsule's segment of points on the surface of a cylinder (line point c,
// unit axis u, span [s0, s1], radius r), sampled densely (surface, end discs).
double worst_cylinder_distance(const rlfd::CapsuleSpec& cap, const Eigen::Vector3d& c, const Eigen::Vector3d& u,
                               double s0, double s1, double r) {
  Eigen::Vector3d e1 = u.unitOrthogonal();
  Eigen::Vector3d e2 = u.cross(e1);
  double worst = 0.0;
  const int n_s = 200, n_phi = 180, n_r = 10;
  for (int i = 0; i <= n_s; ++i) {
    const double s = s0 + (s1 - s0) * i / n_s;
    for (int j = 0; j < n_phi; ++j) {
      const double phi = 2 * 3.141592653589793 * j / n_phi;
      for (int k = (i == 0 || i == n_s) ? 0 : n_r; k <= n_r; ++k) {  // discs at the ends, rim elsewhere
        const double rho = r * k / n_r;
        const Eigen::Vector3d x = c + s * u + rho * (std::cos(phi) * e1 + std::sin(phi) * e2);
        worst = std::max(worst, segment_distance(x, vec(cap.p0), vec(cap.p1)));
      }
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("capsule_from_cylinder places the segment along the signed axis", "[robot][link_geometry]") {
  using rlfd::LinkAxis;
  const auto c = rlfd::capsule_from_cylinder(3, LinkAxis::kMinusY, {0.1, 0.2, 0.3}, -0.5, 0.25, 0.07);
  CHECK(c.frame == 3);
  CHECK(c.radius == 0.07);
  RLFD_CHECK_APPROX(vec(c.p0), Eigen::Vector3d(0.1, 0.7, 0.3), 1e-15, 0.0);
  RLFD_CHECK_APPROX(vec(c.p1), Eigen::Vector3d(0.1, -0.05, 0.3), 1e-15, 0.0);
  constexpr auto z = rlfd::capsule_from_cylinder(1, LinkAxis::kPlusZ, {0.0, 0.0, 0.0}, 0.0, 1.0, 0.1);
  static_assert(z.p1[2] == 1.0, "capsule_from_cylinder is constexpr");
  const auto x = rlfd::capsule_from_cylinder(0, LinkAxis::kMinusX, {0.0, 0.0, 0.0}, 0.0, 2.0, 0.1);
  CHECK(x.p1[0] == -2.0);
}

TEST_CASE("YuMi: 8 capsules, links 1..7 on their own DH frames, the gripper last on frame 7",
          "[robot][yumi][link_geometry]") {
  using Chain = rlfd::SerialChain<rlfd::YumiLeftArm>;
  STATIC_REQUIRE(Chain::num_capsules == 8);
  const Chain chain;
  for (int c = 0; c < 7; ++c) CHECK(chain.capsule_frame(c) == c + 1);
  CHECK(chain.capsule_frame(7) == 7);
  for (int c = 0; c < 8; ++c) {
    CHECK(chain.capsule_radius(c) > 0.03);
    CHECK(chain.capsule_radius(c) < 0.09);
  }
  // The right arm uses the same per-link geometry in its DH frames.
  for (std::size_t c = 0; c < 8; ++c) {
    CHECK(rlfd::YumiRightArm::capsules[c].frame == rlfd::YumiLeftArm::capsules[c].frame);
    CHECK(rlfd::YumiRightArm::capsules[c].radius == rlfd::YumiLeftArm::capsules[c].radius);
    CHECK(vec(rlfd::YumiRightArm::capsules[c].p0) == vec(rlfd::YumiLeftArm::capsules[c].p0));
  }
}

TEST_CASE("YuMi gripper capsule contains both fitted gripper cylinders", "[robot][yumi][link_geometry]") {
  // Cylinders fitted to the Smart Gripper collision meshes, in frame 7 = tool0 (cylinders_left.txt):
  // base: line through (0, 0.0039, 0) along z, span [0, 0.0931], radius 0.042;
  // closed fingers: the z axis, span [0.0837, 0.1359], radius 0.0121.
  const rlfd::CapsuleSpec& grip = rlfd::YumiLeftArm::capsules[7];
  const Eigen::Vector3d z(0, 0, 1);
  CHECK(worst_cylinder_distance(grip, Eigen::Vector3d(0, 0.0039, 0), z, 0.0, 0.0931, 0.042) <= grip.radius + 1e-12);
  CHECK(worst_cylinder_distance(grip, Eigen::Vector3d(0, 0, 0), z, 0.0837, 0.1359, 0.0121) <= grip.radius + 1e-12);
  // ... and it is not absurdly larger: the finger tips are within 1 mm of the capsule surface.
  const double tip = segment_distance(Eigen::Vector3d(0, -0.0121, 0.1359), vec(grip.p0), vec(grip.p1));
  CHECK(tip > grip.radius - 1e-3);
}

TEST_CASE("YuMi link capsules contain their fitted cylinders", "[robot][yumi][link_geometry]") {
  // Each link capsule keeps its cylinder's axis, span and radius (cylinders_left.txt, r_min lines).
  struct Cyl {
    Eigen::Vector3d c, u;
    double s0, s1, r;
  };
  const Eigen::Vector3d my(0, -1, 0), pz(0, 0, 1);
  const Cyl cyl[7] = {{{0.0161, 0, 0.0158}, my, -0.1000, 0.0489, 0.0825},
                      {{-0.0154, -0.0190, 0}, pz, -0.0483, 0.1728, 0.0793},
                      {{-0.0228, 0, 0.0210}, my, -0.0787, 0.0482, 0.0759},
                      {{0.0195, -0.0201, 0}, pz, -0.0482, 0.1646, 0.0747},
                      {{-0.0139, 0, 0.0172}, my, -0.1004, 0.0320, 0.0631},
                      {{0.0124, -0.0170, 0}, pz, -0.0663, 0.0328, 0.0584},
                      {{0, 0, 0}, pz, -0.0180, 0.0055, 0.0315}};
  for (std::size_t k = 0; k < 7; ++k) {
    INFO("link " << k + 1);
    const auto& cap = rlfd::YumiLeftArm::capsules[k];
    CHECK(worst_cylinder_distance(cap, cyl[k].c, cyl[k].u, cyl[k].s0, cyl[k].s1, cyl[k].r) <= cap.radius + 1e-12);
  }
}

TEST_CASE("capsule segments move rigidly with their frames", "[robot][yumi][link_geometry]") {
  using Chain = rlfd::SerialChain<rlfd::YumiLeftArm>;
  const Chain chain;
  Chain::Data data;
  std::mt19937 rng(1u);
  std::uniform_real_distribution<double> u(-2.5, 2.5);
  for (int trial = 0; trial < 200; ++trial) {
    Chain::JointVector q;
    for (int i = 0; i < 7; ++i) q(i) = u(rng);
    chain.forward_kinematics(q, data);
    for (int c = 0; c < Chain::num_capsules; ++c) {
      Eigen::Vector3d a, b;
      chain.capsule_segment(data, c, a, b);
      const auto& spec = rlfd::YumiLeftArm::capsules[static_cast<std::size_t>(c)];
      const auto k = static_cast<std::size_t>(spec.frame);
      // Back in the frame the points are the model's constants; the length is preserved.
      RLFD_CHECK_APPROX(data.R[k].transpose() * (a - data.p[k]), vec(spec.p0), 1e-14, 0.0);
      RLFD_CHECK_APPROX(data.R[k].transpose() * (b - data.p[k]), vec(spec.p1), 1e-14, 0.0);
      CHECK(std::abs((b - a).norm() - (vec(spec.p1) - vec(spec.p0)).norm()) < 1e-14);
    }
    // Consecutive capsules overlap (the envelope has no gaps): the segments come closer than the
    // sum of the radii (dense sampling of both segments).
    for (int c = 0; c + 1 < Chain::num_capsules; ++c) {
      Eigen::Vector3d a0, b0, a1, b1;
      chain.capsule_segment(data, c, a0, b0);
      chain.capsule_segment(data, c + 1, a1, b1);
      double closest = 1e9;
      for (int i = 0; i <= 100; ++i)
        closest = std::min(closest, segment_distance(a0 + (b0 - a0) * (i / 100.0), a1, b1));
      INFO("trial " << trial << ", capsules " << c << " and " << c + 1);
      CHECK(closest <= chain.capsule_radius(c) + chain.capsule_radius(c + 1));
    }
  }
}
