// The reactive controller (control/reactive_controller.hpp) and a closed-loop kinematic simulation with it.
#include "bindings.hpp"
#include "convert.hpp"
#include "yumi_arms.hpp"

#include "rlfd/control/reactive_controller.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/safety/esf.hpp"

#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

namespace rlfd_python {
namespace {

using Settings = rlfd::ReactiveControllerSettings<double>;
using Frame8 = rlfd::TaskFrame<double, 8>;
using Vector7 = Eigen::Matrix<double, 7, 1>;

/// What one step() commanded and saw (a copy of ReactiveController::Command).
struct StepResult {
  Vector7 qdot = Vector7::Zero();
  rlfd::ControlMode mode = rlfd::ControlMode::kStop;
  rlfd::ControlStatus status = rlfd::ControlStatus::kOk;
  double k = 0, esf_min = 0, closest_distance = 0, damping = 0, sigma_min = 0, velocity_scale = 1,
         acceleration_scale = 1;
  bool esf_min_exact = true, tube_reset = false, outside_tube = false;
  int closest_capsule = -1, closest_obstacle = -1, position_limited_joints = 0;
  Eigen::Vector3d target_position, tool_position;
  Eigen::Vector4d target_orientation, tool_orientation, tube_violation;
  Eigen::Matrix<double, 7, 7> target_covariance;
  Eigen::Matrix<double, 6, 1> pose_error;
};

/// Per-cycle records of a closed-loop run; column layout as `rlfd simulate` writes cycles.csv.
struct Simulation {
  long cycles = 0;
  int obstacles = 0;
  std::string policy;
  Eigen::VectorXd t, k, esf_min, clearance, step_time_us;
  Eigen::MatrixXd q, qdot, tool_position, tool_orientation, target_position;  // cycles x n
  std::vector<int> mode, status, closest_capsule, closest_obstacle;
};

template <typename Cmd>
StepResult result_of(const Cmd& c) {
  StepResult r;
  r.qdot = c.qdot;
  r.mode = c.mode;
  r.status = c.status;
  r.k = c.k;
  r.esf_min = c.esf_min;
  r.esf_min_exact = c.esf_min_exact;
  r.closest_capsule = c.closest_capsule;
  r.closest_obstacle = c.closest_obstacle;
  r.closest_distance = c.closest_distance;
  r.tube_reset = c.tube_reset;
  r.target_position = c.target_position;
  r.target_orientation = c.target_orientation;
  r.target_covariance = c.target_covariance;
  r.tube_violation = c.tube_violation;
  r.outside_tube = c.outside_tube;
  r.tool_position = c.tool_position;
  r.tool_orientation = c.tool_orientation;
  r.pose_error = c.pose_error;
  r.damping = c.damping;
  r.sigma_min = c.sigma_min;
  r.velocity_scale = c.velocity_scale;
  r.acceleration_scale = c.acceleration_scale;
  r.position_limited_joints = c.position_limited_joints;
  return r;
}

class ControllerApi {
 public:
  virtual ~ControllerApi() = default;
  virtual rlfd::ControlStatus update_frames(const std::vector<Frame8>& frames) = 0;
  virtual StepResult step(double t, const Vector7& q, const std::vector<rlfd::Obstacle<double>>& obstacles, double dt,
                          const Vector7* qdot_measured) = 0;
  virtual int attach_capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius) = 0;
  virtual void detach_all() = 0;
  virtual int num_attached() const = 0;
  virtual void reset() = 0;
  virtual bool set_time_rate(double rate) = 0;
  virtual double time_rate() const = 0;
  virtual int num_frames() const = 0;
  virtual const Settings& settings() const = 0;
  virtual Vector7 q_min() const = 0;
  virtual Vector7 q_max() const = 0;
  /// The closed loop: at t = n dt the obstacles of cycle n (row n of `obstacles`, n_obstacles x 7 each:
  /// centre, radius, velocity), step(t, q), q <- q + qdot dt.
  virtual Simulation simulate(const Vector7& q0, const std::vector<double>& obstacles, int n_obstacles, long cycles,
                              double dt) = 0;
};

template <typename Model>
class Controller final : public ControllerApi {
 public:
  using Chain = rlfd::SerialChain<Model, double>;
  Controller(const rlfd::TaskParameterizedGmm<double>& model, const Settings& s) : c_(model, s) {}
  rlfd::ControlStatus update_frames(const std::vector<Frame8>& frames) override { return c_.update_frames(frames); }
  StepResult step(double t, const Vector7& q, const std::vector<rlfd::Obstacle<double>>& obstacles, double dt,
                  const Vector7* qdot_measured) override {
    const int n = static_cast<int>(obstacles.size());
    if (qdot_measured != nullptr) return result_of(c_.step(t, q, *qdot_measured, obstacles.data(), n, dt));
    return result_of(c_.step(t, q, obstacles.data(), n, dt));
  }
  int attach_capsule(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, double radius) override {
    return c_.attach_capsule(p0, p1, radius);
  }
  void detach_all() override { c_.detach_all(); }
  int num_attached() const override { return c_.num_attached(); }
  void reset() override { c_.reset(); }
  bool set_time_rate(double rate) override { return c_.set_time_rate(rate); }
  double time_rate() const override { return c_.time_rate(); }
  int num_frames() const override { return c_.num_frames(); }
  const Settings& settings() const override { return c_.settings(); }
  Vector7 q_min() const override { return c_.chain().position_lower(); }
  Vector7 q_max() const override { return c_.chain().position_upper(); }

  Simulation simulate(const Vector7& q0, const std::vector<double>& obstacles, int n_obstacles, long cycles,
                      double dt) override {
    Simulation s;
    s.cycles = cycles;
    s.obstacles = n_obstacles;
    s.policy = rlfd::to_string(c_.settings().policy);
    s.t.resize(cycles);
    s.k.resize(cycles);
    s.esf_min.resize(cycles);
    s.clearance.resize(cycles);
    s.step_time_us.resize(cycles);
    s.q.resize(cycles, 7);
    s.qdot.resize(cycles, 7);
    s.tool_position.resize(cycles, 3);
    s.tool_orientation.resize(cycles, 4);
    s.target_position.resize(cycles, 3);
    s.mode.resize(static_cast<std::size_t>(cycles));
    s.status.resize(static_cast<std::size_t>(cycles));
    s.closest_capsule.resize(static_cast<std::size_t>(cycles));
    s.closest_obstacle.resize(static_cast<std::size_t>(cycles));
    std::vector<rlfd::Obstacle<double>> obs(static_cast<std::size_t>(n_obstacles));
    const Chain& chain = c_.chain();
    typename Chain::Data data;
    Vector7 q = q0;
    for (long n = 0; n < cycles; ++n) {
      const double t = static_cast<double>(n) * dt;
      for (int o = 0; o < n_obstacles; ++o) {
        const double* row =
            obstacles.data() +
            (static_cast<std::size_t>(n) * static_cast<std::size_t>(n_obstacles) + static_cast<std::size_t>(o)) * 7;
        rlfd::Obstacle<double>& ob = obs[static_cast<std::size_t>(o)];
        ob.center = Eigen::Vector3d(row[0], row[1], row[2]);
        ob.radius = row[3];
        ob.velocity = Eigen::Vector3d(row[4], row[5], row[6]);
      }
      const auto start = std::chrono::steady_clock::now();
      const auto& cmd = c_.step(t, q, obs.data(), n_obstacles, dt);
      const auto stop = std::chrono::steady_clock::now();
      s.step_time_us(n) = std::chrono::duration<double, std::micro>(stop - start).count();

      // The state at which the step ran, and the clearance from the chain's capsules (the ESF's geometric
      // distance of each capsule to each obstacle, velocities aside).
      chain.forward_kinematics(q, data);
      double clearance = std::numeric_limits<double>::infinity();
      for (int c = 0; c < Chain::num_capsules; ++c) {
        rlfd::MovingCapsule<double> capsule;
        chain.capsule_segment(data, c, capsule.a, capsule.b);
        capsule.radius = chain.capsule_radius(c);
        for (const auto& o : obs) {
          rlfd::Obstacle<double> still = o;
          still.velocity.setZero();
          clearance = std::min(clearance, rlfd::link_esf(capsule, still, 0.0).distance);
        }
      }
      Eigen::Vector4d q_tool = rlfd::rotation_to_quat(data.R_tool);
      if (q_tool(0) < 0) q_tool = -q_tool;
      s.t(n) = t;
      s.q.row(n) = q.transpose();
      s.qdot.row(n) = cmd.qdot.transpose();
      s.tool_position.row(n) = data.p_tool.transpose();
      s.tool_orientation.row(n) = q_tool.transpose();
      s.target_position.row(n) = cmd.target_position.transpose();
      s.mode[static_cast<std::size_t>(n)] = static_cast<int>(cmd.mode);
      s.status[static_cast<std::size_t>(n)] = static_cast<int>(cmd.status);
      s.k(n) = cmd.k;
      s.esf_min(n) = cmd.esf_min;
      s.closest_capsule[static_cast<std::size_t>(n)] = cmd.closest_capsule;
      s.closest_obstacle[static_cast<std::size_t>(n)] = cmd.closest_obstacle;
      s.clearance(n) = n_obstacles > 0 ? clearance : std::numeric_limits<double>::infinity();
      q += cmd.qdot * dt;  // the kinematic plant
    }
    return s;
  }

 private:
  rlfd::ReactiveController<Model, double> c_;
};

// ---------------------------------------------------------------- settings from keyword arguments

rlfd::ControlPolicy policy_arg(const std::string& p, const char* fn) {
  if (p == "paper") return rlfd::ControlPolicy::kPaper;
  if (p == "clik-only") return rlfd::ControlPolicy::kClikOnly;
  if (p == "no-avoidance") return rlfd::ControlPolicy::kNoAvoidance;
  bad_argument(fn, "policy", "must be 'paper', 'clik-only' or 'no-avoidance', got '" + p + "'");
}

const std::vector<std::string>& setting_names() {
  static const std::vector<std::string> names = {"policy",
                                                 "gain_position",
                                                 "gain_orientation",
                                                 "feed_forward",
                                                 "damping_max",
                                                 "singular_threshold",
                                                 "max_correction_speed",
                                                 "max_correction_rate",
                                                 "rho0",
                                                 "rho1",
                                                 "tube_lambda",
                                                 "recovery_time",
                                                 "on_contact",
                                                 "alpha",
                                                 "eta",
                                                 "k_v",
                                                 "exact_all_pairs",
                                                 "obstacle_capacity",
                                                 "attached_capsule_capacity",
                                                 "velocity_limit_scale",
                                                 "joint_acceleration_limit",
                                                 "model_time_rate",
                                                 "output_regularization",
                                                 "skip_negligible_components",
                                                 "keep_orientation",
                                                 "saturate_joint_limits",
                                                 "rigid_frames"};
  return names;
}

Settings settings_from(const py::kwargs& kw, const char* fn) {
  Settings s;
  for (const auto& item : kw) {
    const std::string key = py::cast<std::string>(item.first);
    const py::handle v = item.second;
    auto num = [&]() {
      const double x = py::cast<double>(v);
      if (!std::isfinite(x)) bad_argument(fn, key.c_str(), "must be a finite number");
      return x;
    };
    auto bound = [&]() {  // a bound: > 0, +inf for none
      const double x = py::cast<double>(v);
      if (!(x > 0)) bad_argument(fn, key.c_str(), "must be > 0 (math.inf: no bound)");
      return x;
    };
    if (key == "policy")
      s.policy = policy_arg(py::cast<std::string>(v), fn);
    else if (key == "gain_position")
      s.clik.gain_position = num();
    else if (key == "gain_orientation")
      s.clik.gain_orientation = num();
    else if (key == "feed_forward")
      s.clik.feed_forward = py::cast<bool>(v);
    else if (key == "damping_max")
      s.clik.damping_max = num();
    else if (key == "singular_threshold")
      s.clik.singular_threshold = num();
    else if (key == "max_correction_speed")
      s.clik.max_correction_speed = bound();
    else if (key == "max_correction_rate")
      s.clik.max_correction_rate = bound();
    else if (key == "rho0")
      s.adaptation.rho0 = num();
    else if (key == "rho1")
      s.adaptation.rho1 = num();
    else if (key == "tube_lambda")
      s.adaptation.lambda = num();
    else if (key == "recovery_time")
      s.adaptation.recovery_time = num();
    else if (key == "on_contact") {
      const std::string c = py::cast<std::string>(v);
      if (c == "stop")
        s.adaptation.on_contact = rlfd::ContactPolicy::kProtectiveStop;
      else if (c == "evade")
        s.adaptation.on_contact = rlfd::ContactPolicy::kEvadeOnly;
      else
        bad_argument(fn, "on_contact", "must be 'stop' or 'evade', got '" + c + "'");
    } else if (key == "alpha")
      s.avoidance.alpha = num();
    else if (key == "eta")
      s.avoidance.eta = num();
    else if (key == "k_v")
      s.avoidance.k_v = num();
    else if (key == "exact_all_pairs")
      s.avoidance.exact_all_pairs = py::cast<bool>(v);
    else if (key == "obstacle_capacity")
      s.obstacle_capacity = py::cast<int>(v);
    else if (key == "attached_capsule_capacity")
      s.attached_capsule_capacity = py::cast<int>(v);
    else if (key == "velocity_limit_scale")
      s.velocity_limit_scale = num();
    else if (key == "joint_acceleration_limit")
      s.joint_acceleration_limit = bound();
    else if (key == "model_time_rate")
      s.model_time_rate = num();
    else if (key == "output_regularization")
      s.output_regularization = num();
    else if (key == "skip_negligible_components")
      s.skip_negligible_components = py::cast<bool>(v);
    else if (key == "keep_orientation")
      s.keep_orientation = py::cast<bool>(v);
    else if (key == "saturate_joint_limits")
      s.saturate_joint_limits = py::cast<bool>(v);
    else if (key == "rigid_frames")
      s.rigid_frames = py::cast<bool>(v);
    else {
      std::string all;
      for (const auto& n : setting_names()) all += (all.empty() ? "" : ", ") + n;
      throw py::type_error(std::string(fn) + ": unknown setting '" + key + "' (settings: " + all + ")");
    }
  }
  if (!(s.avoidance.alpha >= 0)) bad_argument(fn, "alpha", "must be >= 0");
  if (!(s.avoidance.eta >= 0)) bad_argument(fn, "eta", "must be >= 0");
  if (!(s.avoidance.k_v >= 0)) bad_argument(fn, "k_v", "must be >= 0");
  return s;
}

py::dict settings_dict(const Settings& s) {
  py::dict d;
  d["policy"] = rlfd::to_string(s.policy);
  d["gain_position"] = s.clik.gain_position;
  d["gain_orientation"] = s.clik.gain_orientation;
  d["feed_forward"] = s.clik.feed_forward;
  d["damping_max"] = s.clik.damping_max;
  d["singular_threshold"] = s.clik.singular_threshold;
  d["max_correction_speed"] = s.clik.max_correction_speed;
  d["max_correction_rate"] = s.clik.max_correction_rate;
  d["rho0"] = s.adaptation.rho0;
  d["rho1"] = s.adaptation.rho1;
  d["tube_lambda"] = s.adaptation.lambda;
  d["recovery_time"] = s.adaptation.recovery_time;
  d["on_contact"] = s.adaptation.on_contact == rlfd::ContactPolicy::kProtectiveStop ? "stop" : "evade";
  d["alpha"] = s.avoidance.alpha;
  d["eta"] = s.avoidance.eta;
  d["k_v"] = s.avoidance.k_v;
  d["exact_all_pairs"] = s.avoidance.exact_all_pairs;
  d["obstacle_capacity"] = s.obstacle_capacity;
  d["attached_capsule_capacity"] = s.attached_capsule_capacity;
  d["velocity_limit_scale"] = s.velocity_limit_scale;
  d["joint_acceleration_limit"] = s.joint_acceleration_limit;
  d["model_time_rate"] = s.model_time_rate;
  d["output_regularization"] = s.output_regularization;
  d["skip_negligible_components"] = s.skip_negligible_components;
  d["keep_orientation"] = s.keep_orientation;
  d["saturate_joint_limits"] = s.saturate_joint_limits;
  d["rigid_frames"] = s.rigid_frames;
  return d;
}

std::unique_ptr<ControllerApi> make_controller(const rlfd::TaskParameterizedGmm<double>& model, const std::string& arm,
                                               const Settings& s, const char* fn) {
  if (model.dim() != 8) {
    bad_argument(fn, "model",
                 "must be an 8-D TP-GMM [t, x, y, z, qw, qx, qy, qz], got dimension " + std::to_string(model.dim()));
  }
  if (yumi_side(arm, fn) == rlfd::YumiSide::kLeft) return std::make_unique<Controller<rlfd::YumiLeftArm>>(model, s);
  return std::make_unique<Controller<rlfd::YumiRightArm>>(model, s);
}

std::vector<Frame8> frames8_arg(const py::handle& obj, int count, const char* fn) {
  const auto f = frames_from_python(obj, fn, "frames");
  if (static_cast<int>(f.size()) != count) {
    bad_argument(fn, "frames", "has " + std::to_string(f.size()) + " frames, the model " + std::to_string(count));
  }
  std::vector<Frame8> out;
  for (std::size_t p = 0; p < f.size(); ++p) {
    if (f[p].dim() != 8) bad_argument(fn, ("frames[" + std::to_string(p) + "]").c_str(), "must be 8-D");
    out.emplace_back(Eigen::Matrix<double, 8, 8>(f[p].A), Eigen::Matrix<double, 8, 1>(f[p].b));
  }
  return out;
}

/// Obstacles of one cycle: None, or an (n, 4) [x, y, z, radius] or (n, 7) [.., vx, vy, vz] array.
std::vector<rlfd::Obstacle<double>> obstacles_arg(const py::handle& obj, const char* fn) {
  std::vector<rlfd::Obstacle<double>> out;
  if (obj.is_none()) return out;
  const py::array a = as_float_array(obj, fn, "obstacles");
  if (a.ndim() != 2 || (a.shape(1) != 4 && a.shape(1) != 7)) {
    bad_argument(
        fn, "obstacles",
        "must have shape (n, 4) [x, y, z, radius] or (n, 7) [x, y, z, radius, vx, vy, vz], got " + shape_text(a));
  }
  require_finite(a, fn, "obstacles");
  const double* p = static_cast<const double*>(a.data());
  const py::ssize_t w = a.shape(1);
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    rlfd::Obstacle<double> o;
    o.center = Eigen::Vector3d(p[i * w], p[i * w + 1], p[i * w + 2]);
    o.radius = p[i * w + 3];
    if (o.radius < 0) bad_argument(fn, "obstacles", "row " + std::to_string(i) + " has a negative radius");
    if (w == 7) o.velocity = Eigen::Vector3d(p[i * w + 4], p[i * w + 5], p[i * w + 6]);
    out.push_back(o);
  }
  return out;
}

void check_q(const Vector7& q, const ControllerApi& c, const char* fn, const char* name) {
  const Vector7 lo = c.q_min(), hi = c.q_max();
  for (int i = 0; i < 7; ++i)
    if (q(i) < lo(i) || q(i) > hi(i)) {
      bad_argument(fn, name,
                   "q" + std::to_string(i + 1) + " = " + std::to_string(q(i)) + " is outside the joint's limits [" +
                       std::to_string(lo(i)) + ", " + std::to_string(hi(i)) + "] rad");
    }
}

/// Attached capsules: a list of (p0, p1, radius) in tool coordinates.
void attach_all(ControllerApi& c, const py::handle& obj, const char* fn) {
  if (obj.is_none()) return;
  if (!py::isinstance<py::sequence>(obj)) bad_argument(fn, "attached_capsules", "must be a list of (p0, p1, radius)");
  const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string name = "attached_capsules[" + std::to_string(i) + "]";
    const py::object item = seq[i];
    if (!py::isinstance<py::sequence>(item) || py::len(item) != 3)
      bad_argument(fn, name.c_str(), "must be (p0, p1, radius)");
    const py::sequence t = py::reinterpret_borrow<py::sequence>(item);
    const Eigen::Vector3d p0 = vector_arg(t[0], fn, (name + " p0").c_str(), 3),
                          p1 = vector_arg(t[1], fn, (name + " p1").c_str(), 3);
    const double r = py::cast<double>(t[2]);
    if (!(r >= 0) || !std::isfinite(r)) bad_argument(fn, name.c_str(), "must have a finite radius >= 0");
    if (c.attach_capsule(p0, p1, r) < 0) bad_argument(fn, name.c_str(), "exceeds attached_capsule_capacity");
  }
}

struct PyController {
  std::unique_ptr<ControllerApi> c;
  std::string arm;
};

template <typename T>
py::array_t<T> ints_out(const std::vector<int>& v) {
  py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
  T* p = a.mutable_data();
  for (std::size_t i = 0; i < v.size(); ++i) p[i] = static_cast<T>(v[i]);
  return a;
}

py::dict summary_of(const Simulation& s) {
  py::dict d;
  d["cycles"] = s.cycles;
  d["controller"] = s.policy;
  d["obstacles"] = s.obstacles;
  double min_esf = std::numeric_limits<double>::infinity(), min_clearance = std::numeric_limits<double>::infinity();
  long collisions = 0, failed = 0, modes[4] = {0, 0, 0, 0};
  for (long n = 0; n < s.cycles; ++n) {
    const auto st = static_cast<rlfd::ControlStatus>(s.status[static_cast<std::size_t>(n)]);
    if (rlfd::is_failure(st)) {
      ++failed;
    } else if (s.obstacles > 0) {
      min_esf = std::min(min_esf, s.esf_min(n));
    }
    if (s.obstacles > 0 && s.clearance(n) <= 0) ++collisions;
    min_clearance = std::min(min_clearance, s.clearance(n));
    ++modes[s.mode[static_cast<std::size_t>(n)] & 3];
  }
  d["min_esf"] = s.obstacles > 0 ? py::cast(min_esf) : py::none();
  d["min_clearance"] = s.obstacles > 0 ? py::cast(min_clearance) : py::none();
  d["collisions"] = collisions;
  d["final_position_error"] =
      s.cycles > 0 ? (s.target_position.row(s.cycles - 1) - s.tool_position.row(s.cycles - 1)).norm() : 0.0;
  d["cycles_task"] = modes[0];
  d["cycles_null_space"] = modes[1];
  d["cycles_variant"] = modes[2];
  d["cycles_stop"] = modes[3];
  d["failed_cycles"] = failed;
  std::vector<double> times(s.step_time_us.data(), s.step_time_us.data() + s.step_time_us.size());
  std::sort(times.begin(), times.end());
  const std::size_t mid = times.size() / 2;
  d["step_time_median_us"] =
      times.empty() ? 0.0 : (times.size() % 2 ? times[mid] : 0.5 * (times[mid - 1] + times[mid]));
  d["step_time_max_us"] = times.empty() ? 0.0 : times.back();
  return d;
}

}  // namespace

void bind_control(py::module_& m) {
  py::class_<StepResult>(m, "ControlCommand", "What one ReactiveController.step commanded and saw.")
      .def_property_readonly(
          "qdot", [](const StepResult& r) { return vector_out(r.qdot); },
          "Joint velocity command [rad/s], (7,) (0 on a stop or a failure).")
      .def_property_readonly(
          "mode", [](const StepResult& r) { return std::string(rlfd::to_string(r.mode)); },
          "Row of the k table: 'task', 'null_space', 'variant' or 'stop'.")
      .def_property_readonly(
          "mode_index", [](const StepResult& r) { return static_cast<int>(r.mode); },
          "The mode as a number: 0 task, 1 null_space, 2 variant, 3 stop.")
      .def_property_readonly(
          "status", [](const StepResult& r) { return std::string(rlfd::to_string(r.status)); },
          "'ok' or what the step found ('invalid_obstacle', 'gmr_failure', ...).")
      .def_readonly("k", &StepResult::k, "k of Eq. (15) this cycle.")
      .def_readonly("esf_min", &StepResult::esf_min,
                    "Smallest ESF over every capsule and obstacle [m] (exact when esf_min_exact; the largest double "
                    "without obstacles).")
      .def_readonly("esf_min_exact", &StepResult::esf_min_exact,
                    "False when esf_min is a certified lower bound above rho0.")
      .def_readonly("closest_capsule", &StepResult::closest_capsule,
                    "Capsule of esf_min (arm 0..7, then attached); -1 none.")
      .def_readonly("closest_obstacle", &StepResult::closest_obstacle, "Obstacle index of esf_min; -1 none.")
      .def_readonly("closest_distance", &StepResult::closest_distance, "Geometric distance of that pair [m].")
      .def_readonly("tube_reset", &StepResult::tube_reset, "Outside the tube while ESF_min <= rho1: k's target was 1.")
      .def_readonly("outside_tube", &StepResult::outside_tube,
                    "The tool is outside the tube x_n +- lambda sigma_n (Eq. 16).")
      .def_property_readonly(
          "target_position", [](const StepResult& r) { return vector_out(r.target_position); }, "x_n, (3,).")
      .def_property_readonly(
          "target_orientation", [](const StepResult& r) { return vector_out(r.target_orientation); },
          "q_n (w, x, y, z), (4,).")
      .def_property_readonly(
          "target_covariance", [](const StepResult& r) { return matrix_out(r.target_covariance); },
          "Sigma_n of the GMR outputs [x, y, z, qw, qx, qy, qz], (7, 7).")
      .def_property_readonly(
          "tube_violation", [](const StepResult& r) { return vector_out(r.tube_violation); },
          "|e_i| / (lambda sigma_i) for x, y, z and the orientation angle; > 1 is outside.")
      .def_property_readonly(
          "tool_position", [](const StepResult& r) { return vector_out(r.tool_position); }, "FK of q, (3,).")
      .def_property_readonly(
          "tool_orientation", [](const StepResult& r) { return vector_out(r.tool_orientation); },
          "FK of q as a quaternion, (4,).")
      .def_property_readonly(
          "pose_error", [](const StepResult& r) { return vector_out(r.pose_error); }, "[x_n - x; log(q_n q*)], (6,).")
      .def_readonly("damping", &StepResult::damping, "lambda of the damped pseudo-inverse.")
      .def_readonly("sigma_min", &StepResult::sigma_min, "Estimate of the Jacobian's smallest singular value.")
      .def_readonly("velocity_scale", &StepResult::velocity_scale,
                    "Uniform scale applied for the speed limits (1: none).")
      .def_readonly("acceleration_scale", &StepResult::acceleration_scale,
                    "Uniform scale of the change of qdot applied for joint_acceleration_limit (1: none).")
      .def_readonly("position_limited_joints", &StepResult::position_limited_joints,
                    "Joints cut by the position limits.");

  py::class_<PyController>(
      m, "ReactiveController",
      "The paper's online loop: TP-GMR target and tube (Eqs. 4, 16), ESF of every capsule against "
      "every obstacle (Eqs. 5-14), the k-adapted CLIK (Eqs. 15-17), joint limits; one step per cycle.")
      .def(py::init([](const rlfd::TaskParameterizedGmm<double>& model, const py::object& frames,
                       const std::string& arm, const py::kwargs& kw) {
             const char* fn = "ReactiveController";
             auto p = std::make_unique<PyController>();
             p->arm = arm;
             p->c = make_controller(model, arm, settings_from(kw, fn), fn);
             if (!frames.is_none()) {
               const auto st = p->c->update_frames(frames8_arg(frames, p->c->num_frames(), fn));
               if (st != rlfd::ControlStatus::kOk && st != rlfd::ControlStatus::kDegenerateProduct) {
                 bad_argument(fn, "frames", std::string("were refused (") + rlfd::to_string(st) + ")");
               }
             }
             return p;
           }),
           py::arg("model"), py::arg("frames") = py::none(), py::kw_only(), py::arg("arm") = "left",
           "A controller of the YuMi arm ('left' or 'right': URDF geometry, TCP tool) for an 8-D TP-GMM "
           "[t, x, y, z, qw, qx, qy, qz] with time as input. frames: its P task frames (else identities). Settings as "
           "keywords (defaults of the library): policy ('paper', 'clik-only', 'no-avoidance'), gain_position, "
           "gain_orientation, feed_forward, damping_max, singular_threshold, rho0, rho1, tube_lambda, recovery_time, "
           "on_contact ('stop', 'evade'), alpha, eta, k_v, exact_all_pairs, obstacle_capacity, "
           "attached_capsule_capacity, velocity_limit_scale, model_time_rate, output_regularization, "
           "skip_negligible_components, keep_orientation, saturate_joint_limits, rigid_frames. Raises ValueError on a "
           "bad setting or model.")
      .def(
          "update_frames",
          [](PyController& p, const py::handle& frames) {
            return std::string(rlfd::to_string(
                p.c->update_frames(frames8_arg(frames, p.c->num_frames(), "ReactiveController.update_frames"))));
          },
          py::arg("frames"),
          "New task frames (P TaskFrame of dimension 8, in the model's order). Returns 'ok', 'degenerate_product' or "
          "'invalid_frame' (then the previous frame is kept).")
      .def(
          "step",
          [](PyController& p, double t, const py::handle& q, const py::handle& obstacles, double dt,
             const py::handle& qdot) {
            const char* fn = "ReactiveController.step";
            number_arg(t, fn, "t");
            if (!(number_arg(dt, fn, "dt") > 0)) bad_argument(fn, "dt", "must be > 0");
            const Vector7 qv = vector_arg(q, fn, "q", 7);
            const auto obs = obstacles_arg(obstacles, fn);
            if (static_cast<int>(obs.size()) > p.c->settings().obstacle_capacity) {
              bad_argument(fn, "obstacles",
                           "has " + std::to_string(obs.size()) + " rows, more than obstacle_capacity (" +
                               std::to_string(p.c->settings().obstacle_capacity) + ")");
            }
            if (qdot.is_none()) return p.c->step(t, qv, obs, dt, nullptr);
            const Vector7 qd = vector_arg(qdot, fn, "qdot_measured", 7);
            return p.c->step(t, qv, obs, dt, &qd);
          },
          py::arg("t"), py::arg("q"), py::arg("obstacles") = py::none(), py::arg("dt") = 0.001, py::kw_only(),
          py::arg("qdot_measured") = py::none(),
          "One control cycle at model time t [s] for joint positions q (7,), obstacles (None, (n, 4) [x, y, z, radius] "
          "or (n, 7) with the velocity), cycle time dt. The arm's velocity is the previous command unless "
          "qdot_measured is given. Returns a ControlCommand.")
      .def(
          "attach_capsule",
          [](PyController& p, const py::handle& p0, const py::handle& p1, double radius) {
            const char* fn = "ReactiveController.attach_capsule";
            const Eigen::Vector3d a = vector_arg(p0, fn, "p0_tool", 3), b = vector_arg(p1, fn, "p1_tool", 3);
            if (!(number_arg(radius, fn, "radius") >= 0)) bad_argument(fn, "radius", "must be >= 0");
            const int i = p.c->attach_capsule(a, b, radius);
            if (i < 0) bad_argument(fn, "capsule", "does not fit: attached_capsule_capacity is full");
            return i;
          },
          py::arg("p0_tool"), py::arg("p1_tool"), py::arg("radius"),
          "Attaches a capsule (segment p0-p1 in tool coordinates, radius) to the tool, e.g. a grasped object; it joins "
          "the collision model from the next step. Returns its index among the attached capsules.")
      .def(
          "detach_all", [](PyController& p) { p.c->detach_all(); }, "Removes every attached capsule.")
      .def_property_readonly(
          "n_attached", [](const PyController& p) { return p.c->num_attached(); }, "Attached capsules.")
      .def(
          "reset", [](PyController& p) { p.c->reset(); },
          "Forgets k_last, ESF_min_last and the last command (frames and capsules stay).")
      .def(
          "set_time_rate",
          [](PyController& p, double rate) {
            if (!p.c->set_time_rate(rate))
              bad_argument("ReactiveController.set_time_rate", "rate", "must be finite and >= 0");
          },
          py::arg("rate"),
          "The rate r at which the caller advances the model time from the next step on, as a fraction of "
          "model_time_rate (a task clock that slows the task while the arm evades): the feed-forward becomes r dmu/dt.")
      .def_property_readonly(
          "time_rate", [](const PyController& p) { return p.c->time_rate(); },
          "The rate of set_time_rate (1 by default).")
      .def_property_readonly(
          "n_frames", [](const PyController& p) { return p.c->num_frames(); }, "P.")
      .def_readonly("arm", &PyController::arm, "'left' or 'right'.")
      .def_property_readonly(
          "settings", [](const PyController& p) { return settings_dict(p.c->settings()); },
          "The settings in force, as a dict.");

  py::class_<Simulation>(
      m, "Simulation",
      "Per-cycle records of a closed-loop run (the state at which each step ran), as `rlfd simulate` "
      "writes them.")
      .def_readonly("cycles", &Simulation::cycles, "Number of cycles.")
      .def_property_readonly(
          "t", [](const Simulation& s) { return vector_out(s.t); }, "Model time of each cycle, n dt.")
      .def_property_readonly(
          "q", [](const Simulation& s) { return matrix_out(s.q); }, "Joint positions, (cycles, 7).")
      .def_property_readonly(
          "qdot", [](const Simulation& s) { return matrix_out(s.qdot); }, "Commanded joint velocities, (cycles, 7).")
      .def_property_readonly(
          "tool_position", [](const Simulation& s) { return matrix_out(s.tool_position); }, "TCP, (cycles, 3).")
      .def_property_readonly(
          "tool_orientation", [](const Simulation& s) { return matrix_out(s.tool_orientation); },
          "TCP quaternion (w >= 0), (cycles, 4).")
      .def_property_readonly(
          "target_position", [](const Simulation& s) { return matrix_out(s.target_position); },
          "GMR mean x_n, (cycles, 3).")
      .def_property_readonly(
          "mode", [](const Simulation& s) { return ints_out<std::int8_t>(s.mode); },
          "0 task, 1 null_space, 2 variant, 3 stop.")
      .def_property_readonly(
          "k", [](const Simulation& s) { return vector_out(s.k); }, "k of Eq. (15).")
      .def_property_readonly(
          "esf_min", [](const Simulation& s) { return vector_out(s.esf_min); }, "The controller's ESF_min.")
      .def_property_readonly(
          "closest_capsule", [](const Simulation& s) { return ints_out<std::int32_t>(s.closest_capsule); },
          "Capsule of ESF_min (-1 none).")
      .def_property_readonly(
          "closest_obstacle", [](const Simulation& s) { return ints_out<std::int32_t>(s.closest_obstacle); },
          "Obstacle index of ESF_min (-1 none).")
      .def_property_readonly(
          "clearance", [](const Simulation& s) { return vector_out(s.clearance); },
          "Smallest geometric distance between an arm capsule and an obstacle (inf without obstacles).")
      .def_property_readonly(
          "status", [](const Simulation& s) { return ints_out<std::int32_t>(s.status); },
          "ControlStatus value of each step (0 ok).")
      .def_property_readonly(
          "step_time_us", [](const Simulation& s) { return vector_out(s.step_time_us); },
          "Wall time of each step() [us].")
      .def_property_readonly("summary", &summary_of,
                             "The summary of `rlfd simulate`: cycles, controller, obstacles, min_esf, min_clearance, "
                             "collisions, final_position_error, cycles_task/null_space/variant/stop, failed_cycles, "
                             "step_time_median_us, step_time_max_us.");

  m.def(
      "_simulate",
      [](const rlfd::TaskParameterizedGmm<double>& model, const py::handle& frames, const py::handle& q0, double dt,
         long cycles, const py::handle& obstacles, const std::string& arm, const py::handle& attached,
         const py::kwargs& kw) {
        const char* fn = "simulate";
        if (!(number_arg(dt, fn, "dt") > 0)) bad_argument(fn, "dt", "must be > 0");
        if (cycles < 1 || cycles > 100000000)
          bad_argument(fn, "cycles", "must be in [1, 10^8], got " + std::to_string(cycles));
        // Obstacles: (cycles, n, 7), one row per cycle and obstacle (centre, radius, velocity).
        int n_obstacles = 0;
        std::vector<double> obs;
        if (!obstacles.is_none()) {
          const py::array a = as_float_array(obstacles, fn, "obstacles");
          if (a.ndim() != 3 || a.shape(0) != cycles || a.shape(2) != 7) {
            bad_argument(fn, "obstacles",
                         "must have shape (" + std::to_string(cycles) + ", n, 7), got " + shape_text(a));
          }
          require_finite(a, fn, "obstacles");
          n_obstacles = static_cast<int>(a.shape(1));
          const double* p = static_cast<const double*>(a.data());
          obs.assign(p, p + a.size());
          for (py::ssize_t i = 0; i < a.size() / 7; ++i)
            if (obs[static_cast<std::size_t>(i) * 7 + 3] < 0) bad_argument(fn, "obstacles", "has a negative radius");
        }
        Settings s = settings_from(kw, fn);
        s.obstacle_capacity = n_obstacles;
        auto c = make_controller(model, arm, s, fn);
        const auto st = c->update_frames(frames8_arg(frames, c->num_frames(), fn));
        if (st != rlfd::ControlStatus::kOk)
          bad_argument(fn, "frames", std::string("were refused (") + rlfd::to_string(st) + ")");
        attach_all(*c, attached, fn);
        const Vector7 q = vector_arg(q0, fn, "q0", 7);
        check_q(q, *c, fn, "q0");
        py::gil_scoped_release release;
        return c->simulate(q, obs, n_obstacles, cycles, dt);
      },
      py::arg("model"), py::arg("frames"), py::arg("q0"), py::arg("dt"), py::arg("cycles"),
      py::arg("obstacles") = py::none(), py::arg("arm") = "left", py::arg("attached_capsules") = py::none(),
      "The closed loop behind rlfd.simulate (which takes a duration and obstacle waypoints): obstacles per cycle "
      "(cycles, n, 7).");
}

}  // namespace rlfd_python
