// The online subcommands of the `rlfd` tool, tested through the executable: `esf` against dense sampling
// of the point field written here from its formula, finite differences and the plain segment-point distance.
#include "rlfd/io/csv.hpp"

#include "cli_run.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using rlfd::test::CliRun;
using rlfd::test::rlfd_cli;

std::string list_of(const std::vector<double>& v) {
  std::string out;
  for (double x : v) out += (out.empty() ? "" : ",") + rlfd::format_number(x);
  return out;
}

/// One capsule-obstacle scene in the terms of the `esf` options.
struct EsfScene {
  Eigen::Vector3d a, b, velocity_a, omega, center, obstacle_velocity;
  double capsule_radius = 0, obstacle_radius = 0, alpha = 0.03;

  std::string arguments() const {
    return "esf --capsule " + list_of({a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), capsule_radius}) + " --velocity-a " +
           list_of({velocity_a.x(), velocity_a.y(), velocity_a.z()}) + " --omega " +
           list_of({omega.x(), omega.y(), omega.z()}) + " --obstacle " +
           list_of({center.x(), center.y(), center.z(), obstacle_radius, obstacle_velocity.x(), obstacle_velocity.y(),
                    obstacle_velocity.z()}) +
           " --alpha " + rlfd::format_number(alpha);
  }
  Eigen::Vector3d axis() const { return (b - a).normalized(); }
  double length() const { return (b - a).norm(); }
  /// Velocity of the axis point at arc length s: v_a + omega x (s u).
  Eigen::Vector3d velocity_at(double s) const { return velocity_a + omega.cross(s * axis()); }
  /// The point field with both radii subtracted: |d_P - d_O| - radii - alpha (d_P - d_O).(v_O - v_P) / |d_P - d_O|.
  double field(const Eigen::Vector3d& p, const Eigen::Vector3d& v_p) const {
    const Eigen::Vector3d r = p - center;
    return r.norm() - capsule_radius - obstacle_radius - alpha * r.dot(obstacle_velocity - v_p) / r.norm();
  }
  double field_at(double s) const { return field(a + s * axis(), velocity_at(s)); }
  /// Geometric distance: the segment-point distance minus both radii.
  double distance() const {
    const double t = std::clamp((center - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    return (a + t * (b - a) - center).norm() - capsule_radius - obstacle_radius;
  }
};

Eigen::Vector3d vector_of(const CliRun& run, const std::string& name) {
  return {run.number(name, 0), run.number(name, 1), run.number(name, 2)};
}

}  // namespace

TEST_CASE("rlfd esf equals the dense-sampled minimum of the point field along the axis", "[cli][esf]") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), positive(0.0, 1.0);
  auto random_vector = [&](double scale) -> Eigen::Vector3d { return Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * scale; };
  int checked = 0;
  for (int trial = 0; trial < 24; ++trial) {
    EsfScene scene;
    scene.a = random_vector(0.5);
    scene.b = scene.a + random_vector(0.3) + Eigen::Vector3d(0.05, 0, 0);
    scene.capsule_radius = 0.01 + 0.05 * positive(rng);
    scene.velocity_a = random_vector(0.5);
    scene.omega = random_vector(2.0);
    scene.obstacle_radius = 0.05 * positive(rng);
    scene.obstacle_velocity = random_vector(1.0);
    scene.alpha = trial == 0 ? 0.0 : 0.1 * positive(rng);
    // The obstacle 0.05..0.45 m beyond the capsule's surface, off a random axis point.
    const Eigen::Vector3d off = random_vector(1.0).cross(scene.axis()).normalized();
    scene.center = scene.a + positive(rng) * (scene.b - scene.a) +
                   (scene.capsule_radius + scene.obstacle_radius + 0.05 + 0.4 * positive(rng)) * off;
    const CliRun run = rlfd_cli(scene.arguments());
    INFO("trial " << trial << ": rlfd " << scene.arguments() << "\n" << run.err);
    REQUIRE(run.exit_code == 0);
    CHECK(run.text("status") == "ok");

    const double L = scene.length();
    double sampled_min = std::numeric_limits<double>::infinity(), sampled_s = 0;
    const int samples = 40000;
    for (int k = 0; k <= samples; ++k) {
      const double s = L * k / samples;
      const double f = scene.field_at(s);
      if (f < sampled_min) {
        sampled_min = f;
        sampled_s = s;
      }
    }
    const double esf = run.number("esf"), s = run.number("s");
    // Exact minimum: no sample is below it, and it is within the sampling error of the best sample.
    CHECK(esf <= sampled_min + 1e-12);
    CHECK(esf >= sampled_min - 1e-7);
    CHECK(s >= 0);
    CHECK(s <= L);
    // The reported point is the axis point at s, its field is the reported value.
    const Eigen::Vector3d point = vector_of(run, "point");
    CHECK((point - (scene.a + s * scene.axis())).norm() < 1e-12);
    CHECK((vector_of(run, "point_velocity") - scene.velocity_at(s)).norm() < 1e-12);
    CHECK(scene.field_at(s) == Approx(esf).margin(1e-12));
    // Where the minimum is inside the segment and well separated, s matches the sampled argmin.
    if (sampled_s > 1e-3 && sampled_s < L - 1e-3) CHECK(std::abs(s - sampled_s) < 1e-3);
    // Gradient: central differences of the field in the point's position, its velocity held fixed.
    const Eigen::Vector3d gradient = vector_of(run, "gradient");
    const double h = 1e-6;
    for (int d = 0; d < 3; ++d) {
      const Eigen::Vector3d e = Eigen::Vector3d::Unit(d) * h;
      const Eigen::Vector3d v_s = scene.velocity_at(s);
      const double fd = (scene.field(point + e, v_s) - scene.field(point - e, v_s)) / (2 * h);
      CHECK(gradient(d) == Approx(fd).margin(1e-7));
    }
    CHECK(run.number("distance") == Approx(scene.distance()).margin(1e-12));
    ++checked;
  }
  CHECK(checked == 24);
}

TEST_CASE("rlfd esf: defaults, a penetrating obstacle and --json", "[cli][esf]") {
  // Velocities default to zero: the field is the distance; alpha defaults to 0.03 s.
  const CliRun still = rlfd_cli("esf --capsule 0,0,0,1,0,0,0.1 --obstacle 0.5,0.4,0,0.1,0,0,0");
  REQUIRE(still.exit_code == 0);
  CHECK(still.number("esf") == Approx(0.2).margin(1e-15));
  CHECK(still.number("distance") == Approx(0.2).margin(1e-15));
  CHECK(still.number("s") == Approx(0.5).margin(1e-15));
  CHECK(still.number("gradient", 1) == Approx(-1.0).margin(1e-15));
  // An obstacle coming at 1 m/s straight towards the axis: ESF = 0.2 - 0.03 * 1 with the default alpha.
  const CliRun approaching = rlfd_cli("esf --capsule 0,0,0,1,0,0,0.1 --obstacle=0.5,0.4,0,0.1,0,-1,0");
  REQUIRE(approaching.exit_code == 0);
  CHECK(approaching.number("esf") == Approx(0.2 - 0.03).margin(1e-15));
  const CliRun slow = rlfd_cli("esf --capsule 0,0,0,1,0,0,0.1 --obstacle 0.5,0.4,0,0.1,0,-1,0 --alpha 0.1");
  CHECK(slow.number("esf") == Approx(0.2 - 0.1).margin(1e-15));
  // The obstacle overlaps the capsule: the penetration depth, status penetration, exit code 0.
  const CliRun inside = rlfd_cli("esf --capsule 0,0,0,1,0,0,0.1 --obstacle 1.05,0,0,0.1,0,0,0");
  REQUIRE(inside.exit_code == 0);
  CHECK(inside.text("status") == "penetration");
  CHECK(inside.number("distance") == Approx(-0.15).margin(1e-15));
  CHECK(inside.number("esf") <= inside.number("distance"));
  const CliRun json = rlfd_cli("esf --capsule 0,0,0,1,0,0,0.1 --obstacle 0.5,0.4,0,0.1,0,0,0 --json");
  REQUIRE(json.exit_code == 0);
  CHECK_THAT(json.out, Catch::StartsWith("{\"esf\":") && Catch::Contains("\"point\":[") &&
                           Catch::Contains("\"gradient\":[") && Catch::Contains("\"status\":\"ok\"}"));
}

TEST_CASE("rlfd esf refuses bad arguments, naming the option", "[cli][esf][errors]") {
  struct Case {
    std::string args, expected;
  };
  const std::string capsule = " --capsule 0,0,0,1,0,0,0.1", obstacle = " --obstacle 0.5,0.4,0,0.1,0,0,0";
  const std::vector<Case> cases = {
      {"esf" + obstacle, "'rlfd esf' needs --capsule"},
      {"esf" + capsule, "'rlfd esf' needs --obstacle"},
      {"esf --capsule 0,0,0,1,0,0" + obstacle, "--capsule: expected 7 comma-separated numbers ax,ay,az,bx,by,bz,radius, got 6"},
      {"esf --capsule 0,0,0,1,0,0,0.1,2" + obstacle, "--capsule: expected 7 comma-separated numbers"},
      {"esf" + capsule + " --obstacle 0.5,0.4,0.1", "--obstacle: expected 7 comma-separated numbers cx,cy,cz,radius,vx,vy,vz, got 3"},
      {"esf" + capsule + obstacle + " --omega 1,2", "--omega: expected 3 comma-separated numbers wx,wy,wz, got 2"},
      {"esf" + capsule + obstacle + " --velocity-a 1,,2", "--velocity-a vy: expected a finite number, got ''"},
      {"esf" + capsule + " --obstacle nan,0.4,0,0.1,0,0,0", "--obstacle cx: expected a finite number, got 'nan'"},
      {"esf --capsule 0,0,0,1,inf,0,0.1" + obstacle, "--capsule by: expected a finite number, got 'inf'"},
      {"esf --capsule 0,0,0,1,0,0,-0.1" + obstacle, "--capsule radius must be >= 0, got -0.1"},
      {"esf" + capsule + " --obstacle 0.5,0.4,0,-1,0,0,0", "--obstacle radius must be >= 0, got -1"},
      {"esf" + capsule + obstacle + " --alpha -0.03", "--alpha must be >= 0"},
      {"esf" + capsule + obstacle + " --alpha x", "--alpha: expected a finite number, got 'x'"},
      {"esf" + capsule + obstacle + " extra", "unexpected argument 'extra'"},
  };
  for (const auto& c : cases) {
    const CliRun run = rlfd_cli(c.args);
    INFO("rlfd " << c.args);
    CHECK(run.exit_code == 2);
    CHECK_THAT(run.err, Catch::Contains(c.expected));
    CHECK(run.out.empty());
  }
}
