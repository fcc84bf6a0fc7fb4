// The YuMi arms (FK, tool Jacobian, capsules, limits) and the elementary safety field (Eqs. 5-11).
#include "bindings.hpp"
#include "convert.hpp"
#include "yumi_arms.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/safety/esf.hpp"

#include <pybind11/stl.h>

#include <memory>
#include <string>

namespace rlfd_python {
namespace {

/// The kinematics of one configuration, as FK computes it.
struct Kinematics {
  Eigen::Vector3d position;
  Eigen::Matrix3d rotation;
  Eigen::Vector4d quaternion;
  Eigen::MatrixXd frame_positions;  // (dof + 1) x 3
  std::vector<Eigen::Matrix3d> frame_rotations;
};

/// One arm of any variant behind one interface (each variant is a compile-time model).
class ArmApi {
 public:
  virtual ~ArmApi() = default;
  virtual Kinematics fk(const Eigen::Matrix<double, 7, 1>& q) const = 0;
  virtual Eigen::Matrix<double, 6, 7> tool_jacobian(const Eigen::Matrix<double, 7, 1>& q) const = 0;
  virtual Eigen::Matrix<double, Eigen::Dynamic, 7> capsules(const Eigen::Matrix<double, 7, 1>& q) const = 0;
  virtual Eigen::Matrix<double, Eigen::Dynamic, 6> capsule_velocities(
      const Eigen::Matrix<double, 7, 1>& q, const Eigen::Matrix<double, 7, 1>& qdot) const = 0;
  virtual std::vector<int> capsule_frames() const = 0;
  virtual Eigen::Matrix<double, 7, 1> q_min() const = 0;
  virtual Eigen::Matrix<double, 7, 1> q_max() const = 0;
  virtual Eigen::Matrix<double, 7, 1> qd_max() const = 0;
};

template <typename Model>
class Arm final : public ArmApi {
 public:
  using Chain = rlfd::SerialChain<Model, double>;
  Kinematics fk(const Eigen::Matrix<double, 7, 1>& q) const override {
    typename Chain::Data d;
    chain_.forward_kinematics(q, d);
    Kinematics k;
    k.position = d.p_tool;
    k.rotation = d.R_tool;
    k.quaternion = rlfd::rotation_to_quat(d.R_tool);
    if (k.quaternion(0) < 0) k.quaternion = -k.quaternion;
    k.frame_positions.resize(static_cast<Eigen::Index>(Chain::kFrames), 3);
    for (std::size_t f = 0; f < Chain::kFrames; ++f) {
      k.frame_positions.row(static_cast<Eigen::Index>(f)) = d.p[f].transpose();
      k.frame_rotations.push_back(d.R[f]);
    }
    return k;
  }
  Eigen::Matrix<double, 6, 7> tool_jacobian(const Eigen::Matrix<double, 7, 1>& q) const override {
    typename Chain::Data d;
    typename Chain::Jacobian j;
    chain_.forward_kinematics(q, d);
    chain_.tool_jacobian(d, j);
    return j;
  }
  Eigen::Matrix<double, Eigen::Dynamic, 7> capsules(const Eigen::Matrix<double, 7, 1>& q) const override {
    typename Chain::Data d;
    chain_.forward_kinematics(q, d);
    Eigen::Matrix<double, Eigen::Dynamic, 7> out(Chain::num_capsules, 7);
    for (int c = 0; c < Chain::num_capsules; ++c) {
      Eigen::Vector3d a, b;
      chain_.capsule_segment(d, c, a, b);
      out.row(c) << a.transpose(), b.transpose(), chain_.capsule_radius(c);
    }
    return out;
  }
  Eigen::Matrix<double, Eigen::Dynamic, 6> capsule_velocities(const Eigen::Matrix<double, 7, 1>& q,
                                                              const Eigen::Matrix<double, 7, 1>& qdot) const override {
    typename Chain::Data d;
    chain_.forward_kinematics(q, d);
    chain_.frame_velocities(qdot, d);
    Eigen::Matrix<double, Eigen::Dynamic, 6> out(Chain::num_capsules, 6);
    for (int c = 0; c < Chain::num_capsules; ++c) {
      Eigen::Vector3d a, b;
      chain_.capsule_segment(d, c, a, b);
      const int f = chain_.capsule_frame(c);
      out.row(c) << chain_.point_velocity(d, f, a).transpose(), d.w[static_cast<std::size_t>(f)].transpose();
    }
    return out;
  }
  std::vector<int> capsule_frames() const override {
    std::vector<int> f;
    for (int c = 0; c < Chain::num_capsules; ++c) f.push_back(chain_.capsule_frame(c));
    return f;
  }
  Eigen::Matrix<double, 7, 1> q_min() const override { return chain_.position_lower(); }
  Eigen::Matrix<double, 7, 1> q_max() const override { return chain_.position_upper(); }
  Eigen::Matrix<double, 7, 1> qd_max() const override { return chain_.velocity_limit(); }

 private:
  Chain chain_;
};

template <rlfd::YumiSide S, rlfd::YumiGeometry G>
std::unique_ptr<ArmApi> arm_with_tool(rlfd::YumiTool t) {
  if (t == rlfd::YumiTool::kTcp) return std::make_unique<Arm<rlfd::YumiArm<S, G, rlfd::YumiTool::kTcp>>>();
  return std::make_unique<Arm<rlfd::YumiArm<S, G, rlfd::YumiTool::kTool0>>>();
}

template <rlfd::YumiSide S>
std::unique_ptr<ArmApi> arm_with_geometry(rlfd::YumiGeometry g, rlfd::YumiTool t) {
  if (g == rlfd::YumiGeometry::kUrdf) return arm_with_tool<S, rlfd::YumiGeometry::kUrdf>(t);
  return arm_with_tool<S, rlfd::YumiGeometry::kAbb>(t);
}

struct PyArm {
  std::string side, geometry, tool;
  std::unique_ptr<ArmApi> arm;
};

std::unique_ptr<PyArm> make_arm(const std::string& side, const std::string& geometry, const std::string& tool) {
  const char* fn = "YumiArm";
  const auto s = yumi_side(side, fn);
  rlfd::YumiGeometry g;
  if (geometry == "urdf") {
    g = rlfd::YumiGeometry::kUrdf;
  } else if (geometry == "abb") {
    g = rlfd::YumiGeometry::kAbb;
  } else {
    bad_argument(fn, "geometry", "must be 'urdf' or 'abb', got '" + geometry + "'");
  }
  rlfd::YumiTool t;
  if (tool == "tcp") {
    t = rlfd::YumiTool::kTcp;
  } else if (tool == "tool0") {
    t = rlfd::YumiTool::kTool0;
  } else {
    bad_argument(fn, "tool", "must be 'tcp' or 'tool0', got '" + tool + "'");
  }
  auto p = std::make_unique<PyArm>();
  p->side = side;
  p->geometry = geometry;
  p->tool = tool;
  p->arm = s == rlfd::YumiSide::kLeft ? arm_with_geometry<rlfd::YumiSide::kLeft>(g, t)
                                      : arm_with_geometry<rlfd::YumiSide::kRight>(g, t);
  return p;
}

Eigen::Vector3d vec3_arg(const py::handle& obj, const char* fn, const char* name) {
  return vector_arg(obj, fn, name, 3);
}

py::array_t<double> frame_rotations_out(const std::vector<Eigen::Matrix3d>& r) {
  py::array_t<double> a({static_cast<py::ssize_t>(r.size()), py::ssize_t{3}, py::ssize_t{3}});
  double* p = a.mutable_data();
  for (std::size_t f = 0; f < r.size(); ++f)
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        p[(f * 3 + static_cast<std::size_t>(i)) * 3 + static_cast<std::size_t>(j)] = r[f](i, j);
  return a;
}

}  // namespace

rlfd::YumiSide yumi_side(const std::string& side, const char* fn) {
  if (side == "left") return rlfd::YumiSide::kLeft;
  if (side == "right") return rlfd::YumiSide::kRight;
  bad_argument(fn, "arm", "must be 'left' or 'right', got '" + side + "'");
}

const char* esf_status_name(rlfd::EsfStatus s) {
  switch (s) {
    case rlfd::EsfStatus::kOk: return "ok";
    case rlfd::EsfStatus::kPenetration: return "penetration";
    case rlfd::EsfStatus::kCoincident: return "coincident";
    case rlfd::EsfStatus::kInvalidInput: return "invalid_input";
  }
  return "unknown";
}

void bind_robot(py::module_& m) {
  py::class_<Kinematics>(m, "ArmKinematics", "The forward kinematics of one joint configuration (base frame, metres).")
      .def_property_readonly(
          "position", [](const Kinematics& k) { return vector_out(k.position); }, "Tool point, (3,).")
      .def_property_readonly(
          "rotation", [](const Kinematics& k) { return matrix_out(k.rotation); }, "Tool orientation, (3, 3).")
      .def_property_readonly(
          "quaternion", [](const Kinematics& k) { return vector_out(k.quaternion); },
          "Tool orientation as a quaternion (w, x, y, z) with w >= 0.")
      .def_property_readonly(
          "frame_positions", [](const Kinematics& k) { return matrix_out(k.frame_positions); },
          "Origins of DH frames 0..7, (8, 3).")
      .def_property_readonly(
          "frame_rotations", [](const Kinematics& k) { return frame_rotations_out(k.frame_rotations); },
          "Orientations of DH frames 0..7, (8, 3, 3).");

  py::class_<PyArm>(m, "YumiArm",
                    "An ABB YuMi arm (compile-time DH model). Joint order is PHYSICAL: URDF joint_1, joint_2, joint_7, "
                    "joint_3, joint_4, joint_5, joint_6. Base frame yumi_body; metres, radians.")
      .def(py::init(&make_arm), py::arg("arm") = "left", py::kw_only(), py::arg("geometry") = "urdf",
           py::arg("tool") = "tcp",
           "arm: 'left' or 'right'; geometry: 'urdf' (the public URDF) or 'abb' (ABB's nominal elbow); tool: 'tcp' "
           "(Smart Gripper tool point, tool0 + 0.1142 m along z) or 'tool0' (the flange).")
      .def_readonly("arm", &PyArm::side, "'left' or 'right'.")
      .def_readonly("geometry", &PyArm::geometry, "'urdf' or 'abb'.")
      .def_readonly("tool", &PyArm::tool, "'tcp' or 'tool0'.")
      .def_property_readonly(
          "dof", [](const PyArm&) { return 7; }, "Degrees of freedom (7).")
      .def(
          "fk", [](const PyArm& a, const py::handle& q) { return a.arm->fk(vector_arg(q, "YumiArm.fk", "q", 7)); },
          py::arg("q"), "Forward kinematics for joint angles q (7,): an ArmKinematics (tool pose and every DH frame).")
      .def(
          "tool_jacobian",
          [](const PyArm& a, const py::handle& q) {
            return matrix_out(a.arm->tool_jacobian(vector_arg(q, "YumiArm.tool_jacobian", "q", 7)));
          },
          py::arg("q"), "Geometric Jacobian at the tool point in the base frame, (6, 7): rows vx, vy, vz, wx, wy, wz.")
      .def(
          "capsules",
          [](const PyArm& a, const py::handle& q) {
            return matrix_out(a.arm->capsules(vector_arg(q, "YumiArm.capsules", "q", 7)));
          },
          py::arg("q"),
          "The link capsules at q in the base frame, (8, 7): rows [ax, ay, az, bx, by, bz, radius] for links 1..7 and "
          "the gripper (last).")
      .def(
          "capsule_velocities",
          [](const PyArm& a, const py::handle& q, const py::handle& qdot) {
            return matrix_out(a.arm->capsule_velocities(vector_arg(q, "YumiArm.capsule_velocities", "q", 7),
                                                        vector_arg(qdot, "YumiArm.capsule_velocities", "qdot", 7)));
          },
          py::arg("q"), py::arg("qdot"),
          "The capsules' rigid motion at q with joint rates qdot, (8, 6): rows [velocity of a (3), omega (3)], the "
          "inputs of link_esf (Eq. 5).")
      .def_property_readonly(
          "capsule_frames", [](const PyArm& a) { return a.arm->capsule_frames(); }, "DH frame carrying each capsule.")
      .def_property_readonly(
          "q_min", [](const PyArm& a) { return vector_out(a.arm->q_min()); }, "Lower position limits [rad], (7,).")
      .def_property_readonly(
          "q_max", [](const PyArm& a) { return vector_out(a.arm->q_max()); }, "Upper position limits [rad], (7,).")
      .def_property_readonly(
          "qd_max", [](const PyArm& a) { return vector_out(a.arm->qd_max()); }, "Speed limits [rad/s], (7,).")
      .def(
          "within_limits",
          [](const PyArm& a, const py::handle& q) {
            const Eigen::VectorXd v = vector_arg(q, "YumiArm.within_limits", "q", 7);
            return ((v.array() >= a.arm->q_min().array()) && (v.array() <= a.arm->q_max().array())).all();
          },
          py::arg("q"), "Whether q_min <= q <= q_max for every joint.")
      .def("__repr__", [](const PyArm& a) {
        return "YumiArm('" + a.side + "', geometry='" + a.geometry + "', tool='" + a.tool + "')";
      });

  py::class_<rlfd::LinkEsf<double>>(m, "LinkEsf", "The ESF of one link capsule against one obstacle (Eqs. 8-11).")
      .def_readonly("esf", &rlfd::LinkEsf<double>::esf, "Minimum over the axis of the point ESF, radii subtracted [m].")
      .def_readonly("s", &rlfd::LinkEsf<double>::s, "Arc length from a of the minimising axis point S [m].")
      .def_property_readonly(
          "point", [](const rlfd::LinkEsf<double>& e) { return vector_out(e.point); }, "S, (3,).")
      .def_property_readonly(
          "point_velocity", [](const rlfd::LinkEsf<double>& e) { return vector_out(e.point_velocity); },
          "Velocity of S, (3,).")
      .def_property_readonly(
          "gradient", [](const rlfd::LinkEsf<double>& e) { return vector_out(e.gradient); },
          "dESF/dx at S (velocities held fixed), (3,).")
      .def_readonly("distance", &rlfd::LinkEsf<double>::distance,
                    "Geometric capsule-sphere distance (negative when they overlap) [m].")
      .def_property_readonly(
          "status", [](const rlfd::LinkEsf<double>& e) { return std::string(esf_status_name(e.status)); },
          "'ok', 'penetration' or 'coincident'.");

  py::class_<rlfd::PointEsf<double>>(m, "PointEsf", "The ESF of one robot point against one obstacle (Eqs. 5-7).")
      .def_readonly("esf", &rlfd::PointEsf<double>::esf, "The field, radii subtracted [m].")
      .def_readonly("distance", &rlfd::PointEsf<double>::distance, "Centre distance minus both radii [m].")
      .def_property_readonly(
          "gradient", [](const rlfd::PointEsf<double>& e) { return vector_out(e.gradient); }, "dESF/d(point), (3,).")
      .def_property_readonly(
          "status", [](const rlfd::PointEsf<double>& e) { return std::string(esf_status_name(e.status)); },
          "'ok', 'penetration' or 'coincident'.");

  m.def(
      "link_esf",
      [](const py::handle& a, const py::handle& b, double radius, const py::handle& center, double obstacle_radius,
         const py::handle& obstacle_velocity, const py::handle& velocity_a, const py::handle& omega, double alpha) {
        const char* fn = "link_esf";
        rlfd::MovingCapsule<double> c;
        c.a = vec3_arg(a, fn, "a");
        c.b = vec3_arg(b, fn, "b");
        c.radius = number_arg(radius, fn, "radius");
        c.velocity_a = vec3_arg(velocity_a, fn, "velocity_a");
        c.omega = vec3_arg(omega, fn, "omega");
        rlfd::Obstacle<double> o;
        o.center = vec3_arg(center, fn, "obstacle_center");
        o.radius = number_arg(obstacle_radius, fn, "obstacle_radius");
        o.velocity = vec3_arg(obstacle_velocity, fn, "obstacle_velocity");
        if (c.radius < 0) bad_argument(fn, "radius", "must be >= 0");
        if (o.radius < 0) bad_argument(fn, "obstacle_radius", "must be >= 0");
        if (!(number_arg(alpha, fn, "alpha") >= 0)) bad_argument(fn, "alpha", "must be >= 0");
        return rlfd::link_esf(c, o, alpha);
      },
      py::arg("a"), py::arg("b"), py::arg("radius"), py::arg("obstacle_center"), py::arg("obstacle_radius"),
      py::kw_only(), py::arg("obstacle_velocity") = std::vector<double>{0, 0, 0},
      py::arg("velocity_a") = std::vector<double>{0, 0, 0}, py::arg("omega") = std::vector<double>{0, 0, 0},
      py::arg("alpha") = 0.03,
      "Link ESF, Eqs. (8)-(11): the exact minimum over the capsule's axis a-b (radius) of the point field "
      "|d_P - d_O| - radii - alpha (d_P - d_O).(v_O - v_P)/|d_P - d_O| against a spherical obstacle (centre, radius, "
      "velocity); the axis point at arc length s moves with velocity_a + omega x (s u). alpha in seconds. One frame, "
      "metres and seconds. Returns a LinkEsf.");

  m.def(
      "point_esf",
      [](const py::handle& point, const py::handle& velocity, double point_radius, const py::handle& center,
         double obstacle_radius, const py::handle& obstacle_velocity, double alpha) {
        const char* fn = "point_esf";
        rlfd::Obstacle<double> o;
        o.center = vec3_arg(center, fn, "obstacle_center");
        o.radius = number_arg(obstacle_radius, fn, "obstacle_radius");
        o.velocity = vec3_arg(obstacle_velocity, fn, "obstacle_velocity");
        if (!(number_arg(point_radius, fn, "point_radius") >= 0)) bad_argument(fn, "point_radius", "must be >= 0");
        if (o.radius < 0) bad_argument(fn, "obstacle_radius", "must be >= 0");
        if (!(number_arg(alpha, fn, "alpha") >= 0)) bad_argument(fn, "alpha", "must be >= 0");
        return rlfd::point_esf<double>(vec3_arg(point, fn, "point"), vec3_arg(velocity, fn, "point_velocity"),
                                       point_radius, o, alpha);
      },
      py::arg("point"), py::arg("point_velocity"), py::arg("point_radius"), py::arg("obstacle_center"),
      py::arg("obstacle_radius"), py::kw_only(), py::arg("obstacle_velocity") = std::vector<double>{0, 0, 0},
      py::arg("alpha") = 0.03,
      "Point ESF, Eqs. (5)-(7), of a robot point (a sphere of point_radius) moving with point_velocity against a "
      "spherical obstacle. Returns a PointEsf.");
}

}  // namespace rlfd_python
