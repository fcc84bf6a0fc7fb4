// The online subcommands of the `rlfd` tool, tested through the executable: `esf` against dense sampling
// of the point field written here from its formula, finite differences and the plain segment-point distance;
// `simulate` against the GMR mean of a hand-written model, the YuMi's FK of the written joint positions, and
// obstacle interpolation and capsule clearances computed here.
#include "rlfd/core/quaternion.hpp"
#include "rlfd/io/csv.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"

#include "cli_run.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <utility>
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
  auto random_vector = [&](double scale) -> Eigen::Vector3d {
    return Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * scale;
  };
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
      {"esf --capsule 0,0,0,1,0,0" + obstacle,
       "--capsule: expected 7 comma-separated numbers ax,ay,az,bx,by,bz,radius, got 6"},
      {"esf --capsule 0,0,0,1,0,0,0.1,2" + obstacle, "--capsule: expected 7 comma-separated numbers"},
      {"esf" + capsule + " --obstacle 0.5,0.4,0.1",
       "--obstacle: expected 7 comma-separated numbers cx,cy,cz,radius,vx,vy,vz, got 3"},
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

namespace {

using Chain = rlfd::SerialChain<rlfd::YumiLeftArm, double>;
using Joints = Chain::JointVector;

constexpr double kTimeVar = 0.02;

/// A simulate scene: a 1-frame pose TP-GMM of three components at t = 0, 0.5, 1 whose world means are the
/// TCP poses of the joint path q_a -> q_b, a rotated and shifted task frame, and the files for `rlfd simulate`.
struct SimScene {
  rlfd::test::TempDir dir;
  Joints q_a, q_b;
  std::array<double, 3> times{{0.0, 0.5, 1.0}};
  std::array<Eigen::Vector3d, 3> world_positions;
  Eigen::Vector3d frame_position{0.05, -0.02, 0.1};
  Eigen::Vector4d frame_quaternion{std::cos(0.15), 0.0, 0.0, std::sin(0.15)};  // 0.3 rad about z

  SimScene() {
    q_a << -1.2933, -2.2480, 1.4120, 0.4712, -1.4556, 0.8622, -0.4067;
    q_b = q_a;
    q_b(0) += 0.2;
    q_b(1) -= 0.15;
    q_b(3) += 0.2;
    q_b(5) -= 0.1;
    const Chain chain;
    Chain::Data data;
    const Eigen::Matrix3d R_frame = rlfd::quat_to_rotation(frame_quaternion);
    const Eigen::Vector4d conj_frame(frame_quaternion(0), -frame_quaternion(1), -frame_quaternion(2),
                                     -frame_quaternion(3));
    std::string model =
        "rlfd-model 1\ntype tpgmm\ndim 8\nframes 1\ncomponents 3\ncolumns t x y z qw qx qy qz\n"
        "input_dims 0\ninput_range 0 1\nframe_layout pose\nregularization 1e-06\n";
    for (std::size_t i = 0; i < 3; ++i) {
      const Joints q = q_a + times[i] * (q_b - q_a);
      chain.forward_kinematics(q, data);
      world_positions[i] = data.p_tool;
      Eigen::Vector4d q_world = rlfd::rotation_to_quat(data.R_tool);
      if (q_world(0) < 0) q_world = -q_world;
      // Frame-local mean: A^-1 (x - b), A = blockdiag(1, R, L(q_frame)).
      const Eigen::Vector3d p_local = R_frame.transpose() * (data.p_tool - frame_position);
      const Eigen::Vector4d q_local = rlfd::quat_multiply(conj_frame, q_world);
      model += "component " + std::to_string(i + 1) + "\nprior " + rlfd::format_number(1.0 / 3.0) + "\nframe 1\nmean " +
               rlfd::format_number(times[i]);
      for (int d = 0; d < 3; ++d) model += " " + rlfd::format_number(p_local(d));
      for (int d = 0; d < 4; ++d) model += " " + rlfd::format_number(q_local(d));
      model += "\ncovariance\n";
      for (int r = 0; r < 8; ++r) {
        for (int c = 0; c < 8; ++c) model += (c ? " " : "") + std::string(r != c ? "0" : r == 0 ? "0.02" : "0.0001");
        model += "\n";
      }
    }
    model += "end\n";
    rlfd::test::write_text(file("task.model"), model);
    std::string frames = "demo,frame,x,y,z,qw,qx,qy,qz\n1,1";
    for (int d = 0; d < 3; ++d) frames += "," + rlfd::format_number(frame_position(d));
    for (int d = 0; d < 4; ++d) frames += "," + rlfd::format_number(frame_quaternion(d));
    rlfd::test::write_text(file("frames.csv"), frames + "\n");
  }

  std::string file(const std::string& name) const { return dir.file(name); }
  std::string q0() const { return list_of({q_a(0), q_a(1), q_a(2), q_a(3), q_a(4), q_a(5), q_a(6)}); }
  std::string command(const std::string& extra) const {
    return "simulate " + file("task.model") + " --frames " + file("frames.csv") + " --q0 " + q0() + " " + extra;
  }
  /// GMR of the model at t (equal priors and time variances, diagonal covariances): the mean of the
  /// world positions weighted by the time responsibilities.
  Eigen::Vector3d target(double t) const {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double total = 0;
    for (std::size_t i = 0; i < 3; ++i) {
      const double h = std::exp(-(t - times[i]) * (t - times[i]) / (2 * kTimeVar));
      sum += h * world_positions[i];
      total += h;
    }
    return sum / total;
  }
};

/// An obstacle row of the file: time, position, radius.
struct Waypoint {
  double t;
  Eigen::Vector3d p;
  double radius;
};

/// Position and radius at t: linear between waypoints, held before the first and after the last.
std::pair<Eigen::Vector3d, double> track_at(const std::vector<Waypoint>& w, double t) {
  if (t <= w.front().t) return {w.front().p, w.front().radius};
  for (std::size_t k = 0; k + 1 < w.size(); ++k) {
    if (t < w[k + 1].t) {
      const double u = (t - w[k].t) / (w[k + 1].t - w[k].t);
      return {(1 - u) * w[k].p + u * w[k + 1].p, (1 - u) * w[k].radius + u * w[k + 1].radius};
    }
  }
  return {w.back().p, w.back().radius};
}

std::string obstacle_csv(const std::vector<std::pair<int, std::vector<Waypoint>>>& obstacles) {
  std::string text = "t,id,x,y,z,radius\n";
  for (const auto& [id, track] : obstacles)
    for (const auto& w : track)
      text += rlfd::format_number(w.t) + "," + std::to_string(id) + "," + rlfd::format_number(w.p.x()) + "," +
              rlfd::format_number(w.p.y()) + "," + rlfd::format_number(w.p.z()) + "," + rlfd::format_number(w.radius) +
              "\n";
  return text;
}

/// Smallest capsule-obstacle distance of the arm at q: the plain distance from the obstacle centre to each
/// capsule's axis segment (a + s (b - a), s clamped to [0, 1]) minus both radii.
double clearance_at(const Joints& q, const Eigen::Vector3d& center, double radius) {
  const Chain chain;
  Chain::Data data;
  chain.forward_kinematics(q, data);
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < Chain::num_capsules; ++c) {
    Eigen::Vector3d a, b;
    chain.capsule_segment(data, c, a, b);
    const Eigen::Vector3d d = b - a;
    const double s = d.squaredNorm() > 0 ? std::clamp((center - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, (a + s * d - center).norm() - chain.capsule_radius(c) - radius);
  }
  return best;
}

const std::vector<std::string> kCycleColumns = {"t",
                                                "q1",
                                                "q2",
                                                "q3",
                                                "q4",
                                                "q5",
                                                "q6",
                                                "q7",
                                                "x",
                                                "y",
                                                "z",
                                                "qw",
                                                "qx",
                                                "qy",
                                                "qz",
                                                "xn",
                                                "yn",
                                                "zn",
                                                "mode",
                                                "k",
                                                "esf_min",
                                                "closest_capsule",
                                                "closest_obstacle",
                                                "clearance",
                                                "status"};

}  // namespace

TEST_CASE("rlfd simulate follows the model's target with a far obstacle and writes every cycle", "[cli][simulate]") {
  const SimScene scene;
  rlfd::test::write_text(scene.file("far.csv"), obstacle_csv({{4, {{0.0, {3, 3, 3}, 0.1}, {1.0, {3, 3, 2.5}, 0.1}}}}));
  const CliRun run = rlfd_cli(scene.command("--obstacles " + scene.file("far.csv") + " --dt 0.02 --duration 2 --out " +
                                            scene.file("cycles.csv")));
  INFO(run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(run.number("cycles") == 100);
  CHECK(run.text("controller") == "paper");
  CHECK(run.number("obstacles") == 1);
  CHECK(run.number("collisions") == 0);
  CHECK(run.number("cycles_task") == 100);
  CHECK(run.number("failed_cycles") == 0);
  CHECK(run.number("min_esf") > 2.0);
  CHECK(run.number("step_time_median_us") <= run.number("step_time_max_us"));
  const auto cycles = rlfd::read_csv(scene.file("cycles.csv"));
  CHECK(cycles.columns == kCycleColumns);
  REQUIRE(cycles.values.rows() == 100);
  const Chain chain;
  Chain::Data data;
  double min_clearance = std::numeric_limits<double>::infinity();
  for (Eigen::Index r = 0; r < cycles.values.rows(); ++r) {
    const double t = cycles.values(r, 0);
    CHECK(t == Approx(0.02 * static_cast<double>(r)).margin(1e-12));
    const Joints q = cycles.values.block<1, 7>(r, 1).transpose();
    if (r == 0) CHECK((q - scene.q_a).norm() == 0);
    chain.forward_kinematics(q, data);
    CHECK((cycles.values.block<1, 3>(r, 8).transpose() - data.p_tool).norm() < 1e-12);
    const Eigen::Vector4d quat = cycles.values.block<1, 4>(r, 11).transpose();
    CHECK((rlfd::quat_to_rotation(quat) - data.R_tool).norm() < 1e-9);
    CHECK((cycles.values.block<1, 3>(r, 15).transpose() - scene.target(t)).norm() < 1e-9);
    CHECK(cycles.values(r, 18) == 0);  // mode task
    CHECK(cycles.values(r, 19) == 1);  // k
    CHECK(cycles.values(r, 24) == 0);  // status ok
    const auto [center, radius] = track_at({{0.0, {3, 3, 3}, 0.1}, {1.0, {3, 3, 2.5}, 0.1}}, t);
    const double clearance = clearance_at(q, center, radius);
    CHECK(cycles.values(r, 23) == Approx(clearance).margin(1e-12));
    min_clearance = std::min(min_clearance, clearance);
  }
  CHECK(run.number("min_clearance") == Approx(min_clearance).margin(1e-12));
  // The target stops moving after t = 1 (the last component dominates): the TCP has reached it.
  const Eigen::Index last = cycles.values.rows() - 1;
  const double error = (cycles.values.block<1, 3>(last, 15) - cycles.values.block<1, 3>(last, 8)).norm();
  CHECK(run.number("final_position_error") == Approx(error).margin(1e-15));
  CHECK(error < 1e-3);

  // --duration not a whole number of --dt: rounded down; --json prints the same summary.
  const CliRun json = rlfd_cli(scene.command("--dt 0.03 --duration 1 --json --out " + scene.file("c2.csv")));
  REQUIRE(json.exit_code == 0);
  CHECK_THAT(json.out,
             Catch::StartsWith("{\"cycles\":33,\"controller\":\"paper\",\"obstacles\":0,\"min_esf\":\"none\""));
  CHECK(rlfd::read_csv(scene.file("c2.csv")).values.rows() == 33);
}

TEST_CASE("rlfd simulate: an obstacle crossing the arm, interpolated and held, under the three controllers",
          "[cli][simulate]") {
  const SimScene scene;
  const Eigen::Vector3d tcp = scene.world_positions[0];
  // Obstacle 7 sweeps through the gripper between t = 0.2 and 0.8, then stays; obstacle 2 stands far away.
  const std::vector<Waypoint> crossing = {{0.2, tcp + Eigen::Vector3d(0, 0.4, 0), 0.03},
                                          {0.8, tcp - Eigen::Vector3d(0, 0.4, 0), 0.05}};
  const std::vector<Waypoint> still = {{0.0, {2, -2, 1}, 0.2}};
  rlfd::test::write_text(scene.file("obstacles.csv"), obstacle_csv({{7, crossing}, {2, still}}));
  const Chain chain;
  for (const std::string controller : {"no-avoidance", "clik-only", "paper"}) {
    const CliRun run =
        rlfd_cli(scene.command("--obstacles " + scene.file("obstacles.csv") + " --controller " + controller +
                               " --dt 0.01 --duration 1.2 --out " + scene.file("cycles.csv")));
    INFO(controller << ": " << run.err);
    REQUIRE(run.exit_code == 0);
    CHECK(run.number("cycles") == 120);
    CHECK(run.number("obstacles") == 2);
    const auto cycles = rlfd::read_csv(scene.file("cycles.csv"));
    REQUIRE(cycles.values.rows() == 120);
    double min_clearance = std::numeric_limits<double>::infinity();
    int collisions = 0;
    std::array<int, 4> modes{};
    for (Eigen::Index r = 0; r < cycles.values.rows(); ++r) {
      const double t = cycles.values(r, 0);
      const Joints q = cycles.values.block<1, 7>(r, 1).transpose();
      const auto [c7, r7] = track_at(crossing, t);
      const auto [c2, r2] = track_at(still, t);
      const double clearance = std::min(clearance_at(q, c7, r7), clearance_at(q, c2, r2));
      CHECK(cycles.values(r, 23) == Approx(clearance).margin(1e-12));
      min_clearance = std::min(min_clearance, clearance);
      if (clearance <= 0) ++collisions;
      const double mode = cycles.values(r, 18);
      REQUIRE(mode >= 0);
      REQUIRE(mode <= 3);
      ++modes[static_cast<std::size_t>(mode)];
      const double closest = cycles.values(r, 22);
      CHECK((closest == -1 || closest == 7 || closest == 2));
      if (r + 1 < cycles.values.rows()) {
        // q <- q + qdot dt within the joint speed limits; a protective stop holds the arm.
        const Joints step = cycles.values.block<1, 7>(r + 1, 1).transpose() - q;
        for (int i = 0; i < 7; ++i) CHECK(std::abs(step(i)) <= 0.01 * chain.velocity_limit()(i) * (1 + 1e-12));
        if (mode == 3) {
          CHECK(step.norm() == 0);
          CHECK(cycles.values(r, 19) == 0);
        }
      }
    }
    CHECK(run.number("min_clearance") == Approx(min_clearance).margin(1e-12));
    CHECK(run.number("collisions") == collisions);
    CHECK(run.number("cycles_task") == modes[0]);
    CHECK(run.number("cycles_null_space") == modes[1]);
    CHECK(run.number("cycles_variant") == modes[2]);
    CHECK(run.number("cycles_stop") == modes[3]);
    if (controller == "no-avoidance") {
      CHECK(modes[0] == 120);  // the task alone, whatever the obstacles do
      CHECK(collisions > 0);   // the obstacle passes through the gripper
    } else {
      CHECK(modes[0] < 120);  // the obstacle's approach switches the mode
    }
    if (controller == "clik-only") CHECK(modes[2] + modes[3] == 0);  // never the variant or a stop
    if (controller == "paper") CHECK(modes[3] > 0);  // ESF_min <= 0 as the obstacle hits: protective stop
  }
}

TEST_CASE("rlfd simulate refuses bad files and arguments, naming them", "[cli][simulate][errors]") {
  const SimScene scene;
  const std::string out = scene.file("never.csv");
  const std::string timing = " --dt 0.02 --duration 0.2 --out " + out;
  struct Case {
    std::string args, expected;
    int exit_code;
  };
  auto obstacles = [&](const std::string& name, const std::string& text) {
    rlfd::test::write_text(scene.file(name), text);
    return " --obstacles " + scene.file(name);
  };
  const std::vector<Case> cases = {
      {scene.command("--dt -0.01 --duration 1 --out " + out), "--dt must be > 0 (seconds), got -0.01", 2},
      {scene.command("--dt 0 --duration 1 --out " + out), "--dt must be > 0", 2},
      {scene.command("--dt 0.02 --duration nan --out " + out), "--duration: expected a finite number, got 'nan'", 2},
      {scene.command("--dt 0.5 --duration 0.2 --out " + out), "--duration 0.2 is shorter than one --dt", 2},
      {scene.command("--dt 0.02 --out " + out), "'rlfd simulate' needs --duration", 2},
      {scene.command("--dt 0.02 --duration 0.2"), "'rlfd simulate' needs --out", 2},
      {scene.command("--controller fast" + timing), "--controller must be paper, clik-only or no-avoidance, got 'fast'",
       2},
      {"simulate " + scene.file("task.model") + " --frames " + scene.file("frames.csv") + " --q0 0,0,0,0,0,0" + timing,
       "--q0: expected 7 comma-separated numbers q1,q2,q3,q4,q5,q6,q7, got 6", 2},
      {"simulate " + scene.file("task.model") + " --frames " + scene.file("frames.csv") + " --q0 0,0,0,0,0,0,x" +
           timing,
       "--q0 q7: expected a finite number, got 'x'", 2},
      {"simulate " + scene.file("task.model") + " --frames " + scene.file("frames.csv") + " --q0 0,1.5,0,0,0,0,0" +
           timing,
       "--q0 q2 = 1.5 is outside the joint's limits", 2},
      {"simulate --frames " + scene.file("frames.csv") + " --q0 " + scene.q0() + timing, "expected one MODEL file", 2},
      {"simulate " + scene.file("nope.model") + " --frames " + scene.file("frames.csv") + " --q0 " + scene.q0() +
           timing,
       "nope.model: cannot open the model file", 1},
      {"simulate " + scene.file("task.model") + " --frames " + scene.file("nope.csv") + " --q0 " + scene.q0() + timing,
       "nope.csv: cannot open", 1},
      {scene.command("--obstacles " + scene.file("gone.csv") + timing), "gone.csv: cannot open", 1},
      {scene.command(obstacles("o1.csv", "t,id,x,y,z,radius\n0,1,0.5,0.2,0.3,0.1\n1,1,abc,0.2,0.3,0.1\n") + timing),
       "o1.csv:3:5: expected a number in column 'x', got 'abc'", 1},
      {scene.command(obstacles("o2.csv", "t,id,x,y,z,radius\n0,1,0.5,0.2,0.3,0.1\n1,1,0.5,0.2,0.3\n") + timing),
       "o2.csv:3:1: expected 6 columns as in the header, got 5", 1},
      {scene.command(obstacles("o3.csv", "t,id,x,y,z,radius\n0,1,0.5,0.2,0.3,0.1\n1,1,0.5,0.2,0.3,-0.1\n") + timing),
       "o3.csv:3: radius must be >= 0, got -0.1", 1},
      {scene.command(obstacles("o4.csv", "t,id,x,y,z,radius\n0,1.5,0.5,0.2,0.3,0.1\n") + timing),
       "o4.csv:2: id must be a whole number", 1},
      {scene.command(
           obstacles("o5.csv", "t,id,x,y,z,radius\n0,1,0.5,0.2,0.3,0.1\n0,2,1,1,1,0.1\n0,1,0.5,0.2,0.3,0.1\n") +
           timing),
       "o5.csv:4: t = 0 of obstacle 1 is not after its previous row (line 2, t = 0)", 1},
      {scene.command(obstacles("o6.csv", "t,id,x,y,z\n0,1,0.5,0.2,0.3\n") + timing), "o6.csv: no column named 'radius'",
       1},
      {scene.command(obstacles("o7.csv", "t,id,x,y,z,radius\n") + timing), "o7.csv: expected at least 1 data row", 1},
  };
  for (const auto& c : cases) {
    const CliRun run = rlfd_cli(c.args);
    INFO("rlfd " << c.args);
    CHECK(run.exit_code == c.exit_code);
    CHECK_THAT(run.err, Catch::Contains(c.expected));
    CHECK(run.out.empty());
    CHECK_FALSE(std::filesystem::exists(out));
  }
  // A gmm model, and frames that do not match the model.
  rlfd::test::write_text(scene.file("g.model"),
                         "rlfd-model 1\ntype gmm\ndim 1\nframes 1\ncomponents 1\ninput_dims 0\nframe_layout none\n"
                         "regularization 0\ncomponent 1\nprior 1\nframe 1\nmean 0\ncovariance 1\nend\n");
  const CliRun gmm = rlfd_cli("simulate " + scene.file("g.model") + " --frames " + scene.file("frames.csv") + " --q0 " +
                              scene.q0() + timing);
  CHECK(gmm.exit_code == 1);
  CHECK_THAT(gmm.err, Catch::Contains("g.model: simulate needs a tpgmm model, got gmm"));
  rlfd::test::write_text(scene.file("two.csv"), "demo,frame,x,y,z,qw,qx,qy,qz\n1,1,0,0,0,1,0,0,0\n1,2,0,0,0,1,0,0,0\n");
  const CliRun two = rlfd_cli("simulate " + scene.file("task.model") + " --frames " + scene.file("two.csv") + " --q0 " +
                              scene.q0() + timing);
  CHECK(two.exit_code == 1);
  CHECK_THAT(two.err, Catch::Contains("two.csv: 2 frames for a model with 1"));
  CHECK_FALSE(std::filesystem::exists(out));
}
