// rlfd simulate: a kinematic closed loop of the YuMi left arm (TCP) driven by the reactive controller
// (k-adapted CLIK, Eqs. 15-17, with ESF avoidance, Eqs. 5-14) following a saved TP-GMM for given frames,
// while spherical obstacles move as a CSV file says. One row per control cycle; q <- q + qdot dt.
#include "args.hpp"
#include "cli_data.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/control/reactive_controller.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/esf.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace rlfd_cli {
namespace {

using Arm = rlfd::YumiLeftArm;
using Controller = rlfd::ReactiveController<Arm, double>;
using Chain = rlfd::SerialChain<Arm, double>;

/// One obstacle's rows of the obstacle file, in time order.
struct ObstacleTrack {
  long id = 0;
  std::vector<double> t;
  std::vector<Eigen::Vector3d> center;
  std::vector<double> radius;
  std::vector<int> line;
};

/// Obstacles from a CSV file with the columns t,id,x,y,z,radius (any order; other columns ignored): one row
/// per obstacle and time, the rows of one id with increasing t. Tracks in increasing id.
std::vector<ObstacleTrack> read_obstacles(const std::string& path) {
  const rlfd::CsvTable table = rlfd::read_csv(path);
  const Eigen::Index tc = table.column("t"), ic = table.column("id"), xc = table.column("x"), yc = table.column("y"),
                     zc = table.column("z"), rc = table.column("radius");
  std::map<long, ObstacleTrack> by_id;
  for (Eigen::Index r = 0; r < table.values.rows(); ++r) {
    const int line = table.line_numbers[static_cast<std::size_t>(r)];
    const std::string where = path + ":" + std::to_string(line) + ": ";
    const double id = table.values(r, ic), t = table.values(r, tc), radius = table.values(r, rc);
    if (id != std::floor(id) || id < 0 || id > 1e9) {
      throw std::runtime_error(where + "id must be a whole number 0..1000000000, got " + rlfd::format_number(id));
    }
    if (radius < 0) throw std::runtime_error(where + "radius must be >= 0, got " + rlfd::format_number(radius));
    ObstacleTrack& track = by_id[static_cast<long>(id)];
    track.id = static_cast<long>(id);
    if (!track.t.empty() && !(t > track.t.back())) {
      throw std::runtime_error(where + "t = " + rlfd::format_number(t) + " of obstacle " + std::to_string(track.id) +
                               " is not after its previous row (line " + std::to_string(track.line.back()) +
                               ", t = " + rlfd::format_number(track.t.back()) + ")");
    }
    track.t.push_back(t);
    track.center.emplace_back(table.values(r, xc), table.values(r, yc), table.values(r, zc));
    track.radius.push_back(radius);
    track.line.push_back(line);
  }
  std::vector<ObstacleTrack> out;
  for (auto& [id, track] : by_id) out.push_back(std::move(track));
  return out;
}

/// The obstacle at time t: linear interpolation between its rows, the velocity of that segment; before
/// the first row and from the last row on it holds that row's position with zero velocity.
rlfd::Obstacle<double> obstacle_at(const ObstacleTrack& track, double t) {
  rlfd::Obstacle<double> o;
  o.velocity.setZero();
  if (t < track.t.front() || t >= track.t.back()) {
    const std::size_t k = t < track.t.front() ? 0 : track.t.size() - 1;
    o.center = track.center[k];
    o.radius = track.radius[k];
    return o;
  }
  const std::size_t k =
      static_cast<std::size_t>(std::upper_bound(track.t.begin(), track.t.end(), t) - track.t.begin()) - 1;
  const double span = track.t[k + 1] - track.t[k], w = (t - track.t[k]) / span;
  o.center = track.center[k] + w * (track.center[k + 1] - track.center[k]);
  o.radius = track.radius[k] + w * (track.radius[k + 1] - track.radius[k]);
  o.velocity = (track.center[k + 1] - track.center[k]) / span;
  return o;
}

/// Distance from point p to the segment a-b.
double segment_point_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = b - a;
  const double dd = d.squaredNorm();
  const double s = dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
  return (a + s * d - p).norm();
}

rlfd::ControlPolicy policy_of(const std::string& name) {
  if (name == "paper") return rlfd::ControlPolicy::kPaper;
  if (name == "clik-only") return rlfd::ControlPolicy::kClikOnly;
  if (name == "no-avoidance") return rlfd::ControlPolicy::kNoAvoidance;
  throw UsageError("--controller must be paper, clik-only or no-avoidance, got '" + name + "'");
}

/// The number of cycles of duration/dt: the nearest whole number when within 1e-9 (relative) of it, else rounded down.
long cycle_count(double duration, double dt) {
  const double ratio = duration / dt;
  const double nearest = std::round(ratio);
  return static_cast<long>(std::abs(ratio - nearest) <= 1e-9 * std::max(1.0, ratio) ? nearest : std::floor(ratio));
}

constexpr long kMaxCycles = 1000000;

}  // namespace

int run_simulate(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("simulate", tokens, {"frames", "q0", "obstacles", "dt", "duration", "out", "controller"}, {"json"});
  if (args.positionals().size() != 1) {
    throw UsageError("expected one MODEL file, got " + std::to_string(args.positionals().size()) +
                     " positional arguments");
  }
  const std::string model_path = args.positionals()[0];
  const std::string frames_path = args.required("frames");
  const std::string out_path = args.required("out");
  const std::vector<double> q0_list =
      Args::parse_numbers(args.required("q0"), {"q1", "q2", "q3", "q4", "q5", "q6", "q7"}, "--q0");
  const double dt = Args::parse_number(args.required("dt"), "--dt");
  const double duration = Args::parse_number(args.required("duration"), "--duration");
  if (!(dt > 0)) throw UsageError("--dt must be > 0 (seconds), got " + rlfd::format_number(dt));
  if (!(duration > 0)) throw UsageError("--duration must be > 0 (seconds), got " + rlfd::format_number(duration));
  const long cycles = cycle_count(duration, dt);
  if (cycles < 1) throw UsageError("--duration " + rlfd::format_number(duration) + " is shorter than one --dt");
  if (cycles > kMaxCycles) {
    throw UsageError("--duration / --dt gives " + std::to_string(cycles) + " cycles, more than " +
                     std::to_string(kMaxCycles));
  }
  const std::string controller_name = args.value("controller", "paper");
  rlfd::ReactiveControllerSettings<double> settings;
  settings.policy = policy_of(controller_name);

  const Chain chain;
  Chain::JointVector q;
  for (int i = 0; i < 7; ++i) {
    q(i) = q0_list[static_cast<std::size_t>(i)];
    const double lo = chain.position_lower()(i), hi = chain.position_upper()(i);
    if (q(i) < lo || q(i) > hi) {
      throw UsageError("--q0 q" + std::to_string(i + 1) + " = " + rlfd::format_number(q(i)) +
                       " is outside the joint's limits [" + rlfd::format_number(lo) + ", " + rlfd::format_number(hi) +
                       "] rad");
    }
  }

  // The model: a TP-GMM of [t, x, y, z, qw, qx, qy, qz] with time as the input.
  const rlfd::ModelFile file = rlfd::load_model(model_path);
  if (file.type != "tpgmm") throw std::runtime_error(model_path + ": simulate needs a tpgmm model, got " + file.type);
  if (file.dim != 8) {
    throw std::runtime_error(model_path + ": simulate needs an 8-D model [t,x,y,z,qw,qx,qy,qz], got dimension " +
                             std::to_string(file.dim));
  }
  if (file.settings.input_dims != std::vector<int>{0}) {
    throw std::runtime_error(model_path + ": simulate needs time (dimension 0) as the only input dimension");
  }
  bool pose_layout = false;
  const auto frame_sets = read_frames(frames_path, 1, 8, pose_layout);
  if (static_cast<int>(frame_sets[0].size()) != file.frames) {
    throw std::runtime_error(frames_path + ": " + std::to_string(frame_sets[0].size()) + " frames for a model with " +
                             std::to_string(file.frames));
  }
  std::vector<rlfd::TaskFrame<double, 8>> frames;
  for (const auto& f : frame_sets[0])
    frames.emplace_back(Eigen::Matrix<double, 8, 8>(f.A), Eigen::Matrix<double, 8, 1>(f.b));

  const std::vector<ObstacleTrack> tracks =
      args.has("obstacles") ? read_obstacles(args.value("obstacles")) : std::vector<ObstacleTrack>{};
  const int num_obstacles = static_cast<int>(tracks.size());
  settings.obstacle_capacity = num_obstacles;

  Controller controller(rlfd::tpgmm_from_model_file(file, model_path), settings);
  const rlfd::ControlStatus frame_status = controller.update_frames(frames);
  if (frame_status != rlfd::ControlStatus::kOk) {
    throw std::runtime_error(frames_path + ": the controller refused the frames (" + rlfd::to_string(frame_status) +
                             ")");
  }

  std::vector<std::string> columns = {"t",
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
  Eigen::MatrixXd rows(cycles, static_cast<Eigen::Index>(columns.size()));
  std::vector<rlfd::Obstacle<double>> obstacles(static_cast<std::size_t>(num_obstacles));
  std::vector<double> step_us(static_cast<std::size_t>(cycles));
  Chain::Data data;
  double min_esf = std::numeric_limits<double>::infinity(), min_clearance = std::numeric_limits<double>::infinity();
  long collisions = 0, failed = 0;
  long mode_cycles[4] = {0, 0, 0, 0};
  std::string first_failure;
  double final_error = 0;
  for (long n = 0; n < cycles; ++n) {
    const double t = static_cast<double>(n) * dt;
    for (int o = 0; o < num_obstacles; ++o)
      obstacles[static_cast<std::size_t>(o)] = obstacle_at(tracks[static_cast<std::size_t>(o)], t);
    const auto start = std::chrono::steady_clock::now();
    const Controller::Command& cmd = controller.step(t, q, obstacles.data(), num_obstacles, dt);
    const auto stop = std::chrono::steady_clock::now();
    step_us[static_cast<std::size_t>(n)] = std::chrono::duration<double, std::micro>(stop - start).count();

    // The clearance, independently of the controller: every arm capsule against every obstacle.
    chain.forward_kinematics(q, data);
    double clearance = std::numeric_limits<double>::infinity();
    for (int c = 0; c < Chain::num_capsules; ++c) {
      Eigen::Vector3d a, b;
      chain.capsule_segment(data, c, a, b);
      for (const auto& o : obstacles) {
        clearance = std::min(clearance, segment_point_distance(a, b, o.center) - chain.capsule_radius(c) - o.radius);
      }
    }
    if (num_obstacles > 0 && clearance <= 0) ++collisions;
    min_clearance = std::min(min_clearance, clearance);

    const bool failure = rlfd::is_failure(cmd.status);
    if (failure) {
      if (failed == 0) first_failure = std::string(rlfd::to_string(cmd.status)) + " at t = " + rlfd::format_number(t);
      ++failed;
    } else if (num_obstacles > 0) {
      min_esf = std::min(min_esf, cmd.esf_min);
    }
    ++mode_cycles[static_cast<int>(cmd.mode) & 3];
    const Eigen::Index r = n;
    rows(r, 0) = t;
    rows.block<1, 7>(r, 1) = q.transpose();
    rows.block<1, 3>(r, 8) = data.p_tool.transpose();
    Eigen::Vector4d q_tool = rlfd::rotation_to_quat(data.R_tool);
    if (q_tool(0) < 0) q_tool = -q_tool;
    rows.block<1, 4>(r, 11) = q_tool.transpose();
    rows.block<1, 3>(r, 15) = cmd.target_position.transpose();
    rows(r, 18) = static_cast<double>(cmd.mode);
    rows(r, 19) = cmd.k;
    rows(r, 20) = cmd.esf_min;
    rows(r, 21) = static_cast<double>(cmd.closest_capsule);
    rows(r, 22) = cmd.closest_obstacle >= 0
                      ? static_cast<double>(tracks[static_cast<std::size_t>(cmd.closest_obstacle)].id)
                      : -1.0;
    rows(r, 23) = num_obstacles > 0 ? clearance : std::numeric_limits<double>::max();
    rows(r, 24) = static_cast<double>(cmd.status);
    final_error = (cmd.target_position - data.p_tool).norm();
    q += cmd.qdot * dt;  // the kinematic plant
  }
  rlfd::write_csv(out_path, columns, rows);

  std::vector<double> sorted = step_us;
  std::sort(sorted.begin(), sorted.end());
  const std::size_t mid = sorted.size() / 2;
  const double median = sorted.size() % 2 ? sorted[mid] : 0.5 * (sorted[mid - 1] + sorted[mid]);
  Summary s;
  s.add("cycles", cycles);
  s.add("controller", controller_name);
  s.add("obstacles", num_obstacles);
  if (num_obstacles > 0) {
    s.add("min_esf", min_esf);
    s.add("min_clearance", min_clearance);
  } else {
    s.add("min_esf", "none");
    s.add("min_clearance", "none");
  }
  s.add("collisions", collisions);
  s.add("final_position_error", final_error);
  s.add("cycles_task", mode_cycles[0]);
  s.add("cycles_null_space", mode_cycles[1]);
  s.add("cycles_variant", mode_cycles[2]);
  s.add("cycles_stop", mode_cycles[3]);
  s.add("failed_cycles", failed);
  if (failed > 0) s.add("first_failure", first_failure);
  s.add("step_time_median_us", median);
  s.add("step_time_max_us", *std::max_element(step_us.begin(), step_us.end()));
  s.add("out", out_path);
  s.print(out, args.flag("json"));
  return 0;
}

}  // namespace rlfd_cli
