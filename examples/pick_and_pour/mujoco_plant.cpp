// The MuJoCo plant (mujoco_plant.hpp): the robot from its URDF through MuJoCo's own URDF reader, the
// trial's objects added to the MJCF that MuJoCo writes of it, and the stepping of one trial.
#include "mujoco_plant.hpp"

#include <mujoco/mujoco.h>

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace pick_and_pour {
namespace fs = std::filesystem;

#ifndef RLFD_PICK_AND_POUR_ASSETS
#define RLFD_PICK_AND_POUR_ASSETS "assets"
#endif

std::string default_yumi_urdf() { return std::string(RLFD_PICK_AND_POUR_ASSETS) + "/yumi/yumi_mujoco.urdf"; }

namespace {

/// The URDF joint names of an arm in rlfd's physical order (joint_1, joint_2, joint_7, joint_3..joint_6).
std::array<std::string, 7> arm_joints(char side) {
  const char* order[7] = {"1", "2", "7", "3", "4", "5", "6"};
  std::array<std::string, 7> names;
  for (std::size_t i = 0; i < 7; ++i) names[i] = std::string("yumi_joint_") + order[i] + "_" + side;
  return names;
}

/// The right arm's parked pose (physical order) [rad]: folded beside the body, away from the left arm's task.
constexpr std::array<double, 7> kRightParked{0.0, -130 * kDeg, 135 * kDeg, 30 * kDeg, 0.0, 40 * kDeg, 0.0};

/// MuJoCo's XML reader keeps the last model it read in one global copy (for mj_saveLastXML): every read
/// and that save go through this lock, so that plants on several threads do not see each other's scenes.
std::mutex& xml_lock() {
  static std::mutex m;
  return m;
}

/// MuJoCo's error text on one line.
std::string one_line(const char* text) {
  std::string s(text);
  for (char& c : s)
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.9g", v);
  return b;
}
std::string vec(double x, double y, double z) { return fmt(x) + " " + fmt(y) + " " + fmt(z); }
std::string vec(const Vector3& p) { return vec(p.x(), p.y(), p.z()); }

/// A geom as an MJCF element.
std::string geom(const std::string& attrs) { return "<geom " + attrs + "/>\n"; }

// Collision bits: robot 1, obstacles 2, can 4, water 8, table and bucket 16. Two geoms collide when
// one's contype meets the other's conaffinity: the robot meets only the obstacles; the can meets the
// obstacles, the water, the table and the bucket; the water meets the can, the water, the table and the
// bucket. The gripper and the can do not collide (the weld holds the can).
constexpr int kRobotType = 1, kRobotAffinity = 0;
constexpr int kObstacleType = 2, kObstacleAffinity = 1 | 4;
constexpr int kCanType = 4, kCanAffinity = 2 | 8 | 16;
constexpr int kWaterType = 8, kWaterAffinity = 4 | 8 | 16;
constexpr int kFixtureType = 16, kFixtureAffinity = 4 | 8;

std::string bits(int type, int affinity) {
  return "contype=\"" + std::to_string(type) + "\" conaffinity=\"" + std::to_string(affinity) + "\"";
}

/// An open prism of `sides` thin boxes on a disc (the can, the bucket), in its body's frame.
std::string container(double radius, double height, double wall, int sides, const std::string& collision,
                      const std::string& extra) {
  std::string s = geom("type=\"cylinder\" size=\"" + fmt(radius) + " " + fmt(0.5 * wall) + "\" pos=\"0 0 " +
                       fmt(0.5 * wall) + "\" " + collision + " condim=\"3\" " + extra);
  const double half_width = 1.05 * radius * std::tan(kPi / sides);  // overlapping corners
  for (int i = 0; i < sides; ++i) {
    const double a = 2.0 * kPi * i / sides;
    const double rc = radius - 0.5 * wall;
    s += geom("type=\"box\" size=\"" + vec(0.5 * wall, half_width, 0.5 * height) + "\" pos=\"" +
              vec(rc * std::cos(a), rc * std::sin(a), 0.5 * height) + "\" quat=\"" + fmt(std::cos(0.5 * a)) + " 0 0 " +
              fmt(std::sin(0.5 * a)) + "\" " + collision + " condim=\"1\" " + extra);
  }
  return s;
}

}  // namespace

struct MujocoPlant::Impl {
  std::string urdf;
  PlantSettings settings;
  std::string robot_xml;             // MJCF of the robot as MuJoCo wrote it, meshdir made absolute
  Vector3 offset = Vector3::Zero();  // yumi_body (rlfd's base frame) in MuJoCo's world frame
  std::string xml;                   // the current scene
  mjModel* m = nullptr;
  mjData* d = nullptr;
  Chain chain;

  // Indices into the current model.
  std::array<int, 7> qadr_left{}, dof_left{}, act_left{};
  std::vector<int> robot_dofs, hold_acts;  // every robot dof; the servos that hold their initial position
  std::vector<double> hold_ctrl;
  std::vector<int> obstacle_mocap;  // mocap index per obstacle sphere
  std::vector<int> water_body;
  int can_body = -1, gripper_body = -1, bucket_mocap = -1, weld = -1;
  // Per geom: 0 other, 1 the left arm or its gripper, 2 the can, 3 + k obstacle sphere k.
  std::vector<int> role;
  std::vector<int> left_geoms;
  Vector3 weld_pos = Vector3::Zero();

  ~Impl() { free(); }
  void free() {
    if (d) mj_deleteData(d);
    if (m) mj_deleteModel(m);
    d = nullptr;
    m = nullptr;
  }

  int id(int type, const std::string& name) const {
    const int i = mj_name2id(m, type, name.c_str());
    if (i < 0)
      throw std::runtime_error(urdf + ": no " + std::string(type == mjOBJ_JOINT ? "joint" : "body") + " '" + name +
                               "'");
    return i;
  }

  Vector3 body_pos(int b) const { return Vector3(d->xpos[3 * b], d->xpos[3 * b + 1], d->xpos[3 * b + 2]) - offset; }
  Matrix3 body_rot(int b) const {
    Matrix3 R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = d->xmat[9 * b + 3 * r + c];
    return R;
  }

  mjModel* compile(const std::string& text, const std::string& what) const {
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* name = "rlfd_pick_and_pour_scene.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(text.size())) != 0)
      throw std::runtime_error(what + ": cannot hold the scene in MuJoCo's file system");
    const int f = mj_findFileVFS(vfs.get(), name);
    std::copy(text.begin(), text.end(), static_cast<char*>(vfs->filedata[f]));
    char error[1024] = "";
    mjModel* model = nullptr;
    {
      const std::lock_guard<std::mutex> lock(xml_lock());
      model = mj_loadXML(name, vfs.get(), error, sizeof error);
    }
    mj_deleteVFS(vfs.get());
    if (!model) throw std::runtime_error(what + ": " + one_line(error));
    return model;
  }
};

MujocoPlant::MujocoPlant(const std::string& urdf_path, const PlantSettings& settings)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.urdf = urdf_path;
  s.settings = settings;
  const std::string text = read_text(urdf_path);  // throws "<file>: cannot open"
  // The meshes it names must exist (MuJoCo's message for a missing one does not say which URDF asked).
  const fs::path dir = fs::absolute(fs::path(urdf_path)).parent_path();
  std::string meshdir;
  std::smatch match;
  if (std::regex_search(text, match, std::regex("<compiler[^>]*meshdir=\"([^\"]*)\""))) meshdir = match[1];
  const fs::path mesh_root = fs::path(meshdir).is_absolute() ? fs::path(meshdir) : dir / meshdir;
  const std::regex mesh_re("<mesh[^>]*filename=\"([^\"]*)\"");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), mesh_re); it != std::sregex_iterator(); ++it) {
    const fs::path mesh = mesh_root / fs::path((*it)[1].str()).filename();
    if (!fs::exists(mesh)) throw std::runtime_error(mesh.string() + ": missing mesh (named by " + urdf_path + ")");
  }
  char error[1024] = "";
  // MuJoCo writes the model it read as MJCF; the trial's objects are added to that text.
  const fs::path tmp = fs::temp_directory_path() / ("rlfd_yumi_" + std::to_string(::getpid()) + "_" +
                                                    std::to_string(reinterpret_cast<std::uintptr_t>(this)) + ".xml");
  mjModel* robot = nullptr;
  int saved = 0;
  {
    const std::lock_guard<std::mutex> lock(xml_lock());
    robot = mj_loadXML(urdf_path.c_str(), nullptr, error, sizeof error);
    if (robot) saved = mj_saveLastXML(tmp.string().c_str(), robot, error, sizeof error);
  }
  if (!robot) throw std::runtime_error(urdf_path + ": " + one_line(error));
  mjData* data = mj_makeData(robot);
  mj_forward(robot, data);
  const int body = mj_name2id(robot, mjOBJ_BODY, "yumi_body");
  const bool upright =
      body >= 0 && std::abs(data->xmat[9 * body] - 1) < 1e-9 && std::abs(data->xmat[9 * body + 4] - 1) < 1e-9;
  if (body >= 0) s.offset = Vector3(data->xpos[3 * body], data->xpos[3 * body + 1], data->xpos[3 * body + 2]);
  mj_deleteData(data);
  mj_deleteModel(robot);
  if (!saved) throw std::runtime_error(tmp.string() + ": " + one_line(error));
  if (body < 0) throw std::runtime_error(urdf_path + ": no link 'yumi_body'");
  if (!upright) throw std::runtime_error(urdf_path + ": 'yumi_body' is not upright in the world frame");
  std::string xml = read_text(tmp.string());
  fs::remove(tmp);
  // Meshes from the URDF's folder; room for the water's contacts.
  const std::string root = mesh_root.string() + "/";
  xml = std::regex_replace(xml, std::regex("meshdir=\"[^\"]*\""), "meshdir=\"" + root + "\"");
  xml = std::regex_replace(xml, std::regex("<size[^>]*/>"), "<size njmax=\"6000\" nconmax=\"3000\"/>");
  s.robot_xml = xml;
  for (const char* tag : {"</worldbody>", "</mujoco>", "<compiler"})
    if (s.robot_xml.find(tag) == std::string::npos)
      throw std::runtime_error(urdf_path + ": MuJoCo's model of it has no " + tag);
}

MujocoPlant::~MujocoPlant() = default;

void MujocoPlant::reset(const Scene& scene, const TrialSetup& trial, const JointVector& q0, double settle) {
  Impl& s = *impl_;
  const PlantSettings& ps = s.settings;
  const Vector3 o = s.offset;
  auto at = [&](double x, double y, double z) { return vec(Vector3(x, y, z) + o); };

  std::string world;
  // The table top is z = table_z; it holds the can and catches spilled water.
  world += geom("name=\"table\" type=\"box\" size=\"0.35 0.45 0.02\" pos=\"" + at(0.45, 0.1, scene.table_z - 0.02) +
                "\" " + bits(kFixtureType, kFixtureAffinity) + " condim=\"3\" rgba=\"0.6 0.45 0.3 1\"");
  // The can: a free body whose origin is the centre of its bottom.
  const Vector2 can = trial.placement.can;
  world += "<body name=\"can\" pos=\"" + at(can.x(), can.y(), scene.table_z) + "\">\n<freejoint/>\n";
  world += container(scene.can_radius, scene.can_height, ps.wall, 12, bits(kCanType, kCanAffinity),
                     "density=\"1000\" rgba=\"0.7 0.7 0.75 1\"");
  world += "</body>\n";
  // The bucket: a mocap body on the scenario's bucket path.
  const Vector2 bucket = trial.bucket.position(0.0);
  world += "<body name=\"bucket\" mocap=\"true\" pos=\"" + at(bucket.x(), bucket.y(), scene.table_z) + "\">\n";
  world += container(scene.bucket_radius, scene.bucket_height, 0.004, 16, bits(kFixtureType, kFixtureAffinity),
                     "rgba=\"0.2 0.4 0.8 0.6\"");
  world += "</body>\n";
  // The water: spheres in rings, layer on layer, on three slide joints each.
  const double r = ps.water_radius, inner = scene.can_radius - ps.wall;
  std::vector<Vector2> ring{Vector2::Zero()};
  for (double rr = 2 * r; rr + r < inner - 0.0005; rr += 2 * r) {
    const int n = static_cast<int>(std::floor(2 * kPi * rr / (2 * r + 0.0002)));
    for (int j = 0; j < n; ++j)
      ring.emplace_back(rr * std::cos(2 * kPi * j / n + 0.1 * rr / r), rr * std::sin(2 * kPi * j / n + 0.1 * rr / r));
  }
  std::string slides;
  for (const char* axis : {"1 0 0", "0 1 0", "0 0 1"})
    slides += "<joint type=\"slide\" axis=\"" + std::string(axis) + "\" damping=\"" + fmt(ps.water_drag) + "\"/>";
  slides += "\n";
  for (int i = 0; i < ps.water; ++i) {
    const auto layer = static_cast<std::size_t>(i) / ring.size();
    const Vector2& p = ring[static_cast<std::size_t>(i) % ring.size()];
    const double z = scene.table_z + ps.wall + r + 0.0005 + static_cast<double>(layer) * (2 * r + 0.0005);
    world += "<body name=\"water" + std::to_string(i) + "\" pos=\"" + at(can.x() + p.x(), can.y() + p.y(), z) +
             "\">\n" + slides +
             geom("type=\"sphere\" size=\"" + fmt(r) + "\" density=\"1000\" condim=\"1\" " +
                  bits(kWaterType, kWaterAffinity) + " rgba=\"0.2 0.5 1 1\"") +
             "</body>\n";
  }
  // The obstacles: one mocap body per sphere, with the margin that makes MuJoCo report distances.
  std::vector<rlfd::Obstacle<double>> spheres;
  trial.spheres(0.0, spheres);
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    world += "<body name=\"obstacle" + std::to_string(i) + "\" mocap=\"true\" pos=\"" + vec(spheres[i].center + o) +
             "\">\n" +
             geom("type=\"sphere\" size=\"" + fmt(spheres[i].radius) + "\" margin=\"" + fmt(ps.margin) + "\" gap=\"" +
                  fmt(ps.margin) + "\" " + bits(kObstacleType, kObstacleAffinity) +
                  " condim=\"3\" rgba=\"0.9 0.2 0.2 0.8\"") +
             "</body>\n";
  }

  // Servos on every robot joint (the fingers and the right arm hold their pose), the grasp weld.
  std::string actuators = "<actuator>\n";
  std::vector<std::string> robot_joints;
  for (char side : {'l', 'r'})
    for (const auto& j : arm_joints(side)) robot_joints.push_back(j);
  for (const char* j : {"gripper_l_joint", "gripper_l_joint_m", "gripper_r_joint", "gripper_r_joint_m"})
    robot_joints.emplace_back(j);
  for (const auto& j : robot_joints)
    actuators += "<general name=\"servo_" + j + "\" joint=\"" + j + "\" gainprm=\"" + fmt(ps.kp) +
                 "\" biastype=\"affine\" biasprm=\"0 " + fmt(-ps.kp) + " 0\"/>\n";
  actuators +=
      "</actuator>\n<equality><weld name=\"grasp\" body1=\"gripper_l_base\" body2=\"can\" active=\"false\" "
      "solref=\"0.02 1\"/></equality>\n";

  std::string xml = s.robot_xml;
  xml.insert(xml.rfind("</mujoco>"), actuators);
  xml.insert(xml.rfind("</worldbody>"), world);
  const std::size_t compiler_end = xml.find('>', xml.find("<compiler")) + 1;
  xml.insert(compiler_end, "\n  <option timestep=\"" + fmt(ps.timestep) +
                               "\" integrator=\"Euler\" solver=\"CG\" iterations=\"20\" tolerance=\"1e-6\"/>");
  s.xml = xml;

  s.free();
  s.m = s.compile(xml, s.urdf + " (scene of " + std::string(to_string(trial.scenario)) + " trial " +
                           std::to_string(trial.index) + ")");
  s.d = mj_makeData(s.m);
  mjModel* m = s.m;
  mjData* d = s.d;

  // Indices.
  const auto left = arm_joints('l'), right = arm_joints('r');
  for (std::size_t i = 0; i < 7; ++i) {
    const int j = s.id(mjOBJ_JOINT, left[i]);
    s.qadr_left[i] = m->jnt_qposadr[j];
    s.dof_left[i] = m->jnt_dofadr[j];
    s.act_left[i] = mj_name2id(m, mjOBJ_ACTUATOR, ("servo_" + left[i]).c_str());
  }
  s.robot_dofs.clear();
  s.hold_acts.clear();
  s.hold_ctrl.clear();
  for (const auto& name : robot_joints) {
    const int j = s.id(mjOBJ_JOINT, name);
    s.robot_dofs.push_back(m->jnt_dofadr[j]);
    m->dof_damping[m->jnt_dofadr[j]] = ps.kv;  // the servo's velocity gain, implicit in the integrator
  }
  for (std::size_t i = 0; i < 7; ++i) d->qpos[m->jnt_qposadr[s.id(mjOBJ_JOINT, right[i])]] = kRightParked[i];
  for (std::size_t i = 0; i < 7; ++i) d->qpos[s.qadr_left[i]] = q0(static_cast<Eigen::Index>(i));
  for (std::size_t k = 7; k < robot_joints.size(); ++k) {
    const int j = s.id(mjOBJ_JOINT, robot_joints[k]);
    if (std::find(left.begin(), left.end(), robot_joints[k]) != left.end()) continue;
    s.hold_acts.push_back(mj_name2id(m, mjOBJ_ACTUATOR, ("servo_" + robot_joints[k]).c_str()));
    s.hold_ctrl.push_back(d->qpos[m->jnt_qposadr[j]]);
  }
  s.can_body = s.id(mjOBJ_BODY, "can");
  s.gripper_body = s.id(mjOBJ_BODY, "gripper_l_base");
  s.bucket_mocap = m->body_mocapid[s.id(mjOBJ_BODY, "bucket")];
  s.weld = mj_name2id(m, mjOBJ_EQUALITY, "grasp");
  s.water_body.clear();
  for (int i = 0; i < ps.water; ++i) s.water_body.push_back(s.id(mjOBJ_BODY, "water" + std::to_string(i)));
  s.obstacle_mocap.clear();
  for (std::size_t i = 0; i < spheres.size(); ++i)
    s.obstacle_mocap.push_back(m->body_mocapid[s.id(mjOBJ_BODY, "obstacle" + std::to_string(i))]);
  // Roles of the geoms; the robot's meshes collide with the obstacles only.
  const int first_scene_body = s.id(mjOBJ_BODY, "can");
  std::vector<int> left_bodies;
  for (int k = 1; k <= 7; ++k) left_bodies.push_back(s.id(mjOBJ_BODY, "yumi_link_" + std::to_string(k) + "_l"));
  for (const char* b : {"gripper_l_base", "gripper_l_finger_r", "gripper_l_finger_l"})
    left_bodies.push_back(s.id(mjOBJ_BODY, b));
  s.role.assign(static_cast<std::size_t>(m->ngeom), 0);
  s.left_geoms.clear();
  for (int g = 0; g < m->ngeom; ++g) {
    const int b = m->geom_bodyid[g];
    if (b > 0 && b < first_scene_body) {
      m->geom_contype[g] = kRobotType;
      m->geom_conaffinity[g] = kRobotAffinity;
    }
    if (std::find(left_bodies.begin(), left_bodies.end(), b) != left_bodies.end()) {
      s.role[static_cast<std::size_t>(g)] = 1;
      s.left_geoms.push_back(g);
    } else if (b == s.can_body) {
      s.role[static_cast<std::size_t>(g)] = 2;
    } else if (m->body_mocapid[b] >= 0 && b != s.id(mjOBJ_BODY, "bucket")) {
      const auto k =
          std::find(s.obstacle_mocap.begin(), s.obstacle_mocap.end(), m->body_mocapid[b]) - s.obstacle_mocap.begin();
      s.role[static_cast<std::size_t>(g)] = 3 + static_cast<int>(k);
    }
  }
  m->eq_active[s.weld] = 0;
  mj_forward(m, d);
  // The water settles in the can while the arms hold still.
  const long steps = std::lround(settle / ps.timestep);
  for (long i = 0; i < steps; ++i) {
    begin_step();
    end_step(q0, JointVector::Zero());
  }
  d->time = 0;
}

const std::string& MujocoPlant::scene_xml() const { return impl_->xml; }
double MujocoPlant::timestep() const { return impl_->settings.timestep; }
int MujocoPlant::water_count() const { return impl_->settings.water; }

JointVector MujocoPlant::q() const {
  JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = impl_->d->qpos[impl_->qadr_left[static_cast<std::size_t>(i)]];
  return q;
}

void MujocoPlant::set_obstacles(const std::vector<rlfd::Obstacle<double>>& spheres) {
  Impl& s = *impl_;
  for (std::size_t i = 0; i < spheres.size() && i < s.obstacle_mocap.size(); ++i)
    for (int k = 0; k < 3; ++k) s.d->mocap_pos[3 * s.obstacle_mocap[i] + k] = spheres[i].center(k) + s.offset(k);
}

void MujocoPlant::set_bucket(const Vector2& xy) {
  Impl& s = *impl_;
  s.d->mocap_pos[3 * s.bucket_mocap] = xy.x() + s.offset.x();
  s.d->mocap_pos[3 * s.bucket_mocap + 1] = xy.y() + s.offset.y();
}

void MujocoPlant::begin_step() { mj_step1(impl_->m, impl_->d); }

void MujocoPlant::end_step(const JointVector& q_ref, const JointVector& qdot_ref) {
  Impl& s = *impl_;
  mjData* d = s.d;
  const double lead = s.settings.kv / s.settings.kp;  // kp·(q_ref + lead·q̇ − q) − kv·q̇_measured
  for (std::size_t i = 0; i < 7; ++i)
    d->ctrl[s.act_left[i]] = q_ref(static_cast<Eigen::Index>(i)) + lead * qdot_ref(static_cast<Eigen::Index>(i));
  for (std::size_t i = 0; i < s.hold_acts.size(); ++i) d->ctrl[s.hold_acts[i]] = s.hold_ctrl[i];
  mju_zero(d->qfrc_applied, s.m->nv);
  for (int dof : s.robot_dofs) d->qfrc_applied[dof] = d->qfrc_bias[dof];  // gravity and Coriolis compensation
  mj_step2(s.m, d);
}

MeshClearance MujocoPlant::mesh_clearance(bool with_can) const {
  const Impl& s = *impl_;
  MeshClearance out;
  for (int i = 0; i < s.d->ncon; ++i) {
    const mjContact& c = s.d->contact[i];
    int a = s.role[static_cast<std::size_t>(c.geom1)], b = s.role[static_cast<std::size_t>(c.geom2)];
    int robot = c.geom1, obstacle = b - 3;
    if (a >= 3) {
      std::swap(a, b);
      robot = c.geom2;
      obstacle = b - 3;
    }
    if (!(b >= 3 && (a == 1 || a == 2))) continue;
    if (c.dist <= 0) ++out.contacts;
    if ((with_can || a == 1) && c.dist < out.distance) {
      out.distance = c.dist;
      out.geom = robot;
      out.obstacle = obstacle;
    }
  }
  return out;
}

std::string MujocoPlant::geom_body(int g) const {
  if (g < 0) return "";
  const char* name = mj_id2name(impl_->m, mjOBJ_BODY, impl_->m->geom_bodyid[g]);
  return name ? name : "";
}

namespace {

/// The point of triangle (a, b, c) closest to p (by the Voronoi regions of its vertices, edges and face).
Vector3 closest_on_triangle(const Vector3& p, const Vector3& a, const Vector3& b, const Vector3& c) {
  const Vector3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

double MujocoPlant::mesh_sphere_distance(int g, const Vector3& center, double radius) const {
  const Impl& s = *impl_;
  const int mesh = s.m->geom_dataid[g];
  if (s.m->geom_type[g] != mjGEOM_MESH || mesh < 0) return std::numeric_limits<double>::quiet_NaN();
  Matrix3 R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = s.d->geom_xmat[9 * g + 3 * r + c];
  const Vector3 t(s.d->geom_xpos[3 * g], s.d->geom_xpos[3 * g + 1], s.d->geom_xpos[3 * g + 2]);
  const Vector3 p = R.transpose() * (center + s.offset - t);  // in the mesh's frame
  const float* v = s.m->mesh_vert + 3 * s.m->mesh_vertadr[mesh];
  const int* f = s.m->mesh_face + 3 * s.m->mesh_faceadr[mesh];
  const int n = s.m->mesh_vertnum[mesh];
  auto vertex = [&](int i) { return Vector3(v[3 * i], v[3 * i + 1], v[3 * i + 2]); };
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < s.m->mesh_facenum[mesh]; ++k) {
    const int i0 = f[3 * k], i1 = f[3 * k + 1], i2 = f[3 * k + 2];
    if (i0 < 0 || i1 < 0 || i2 < 0 || i0 >= n || i1 >= n || i2 >= n) return std::numeric_limits<double>::quiet_NaN();
    best = std::min(best, (closest_on_triangle(p, vertex(i0), vertex(i1), vertex(i2)) - p).squaredNorm());
  }
  return std::sqrt(best) - radius;
}

MeshClearance MujocoPlant::exact_arm_clearance(const std::vector<rlfd::Obstacle<double>>& obstacles) const {
  const Impl& s = *impl_;
  MeshClearance out;
  for (int i = 0; i < s.d->ncon; ++i) {
    const mjContact& c = s.d->contact[i];
    int robot = c.geom1, other = c.geom2;
    if (s.role[static_cast<std::size_t>(robot)] != 1) std::swap(robot, other);
    const int k = s.role[static_cast<std::size_t>(other)] - 3;
    if (s.role[static_cast<std::size_t>(robot)] != 1 || k < 0 || k >= static_cast<int>(obstacles.size())) continue;
    const auto& o = obstacles[static_cast<std::size_t>(k)];
    const double d = mesh_sphere_distance(robot, o.center, o.radius);
    if (d < out.distance) {
      out.distance = d;
      out.geom = robot;
      out.obstacle = k;
    }
  }
  return out;
}

void MujocoPlant::engage_grasp() {
  Impl& s = *impl_;
  mjModel* m = s.m;
  mjData* d = s.d;
  const int b1 = s.gripper_body, b2 = s.can_body;
  // eq_data of a weld: anchor (3), body2's position in body1 (3), body2's orientation in body1 (4), torque scale.
  mjtNum* data = m->eq_data + mjNEQDATA * s.weld;
  mjtNum dp[3] = {d->xpos[3 * b2] - d->xpos[3 * b1], d->xpos[3 * b2 + 1] - d->xpos[3 * b1 + 1],
                  d->xpos[3 * b2 + 2] - d->xpos[3 * b1 + 2]};
  mju_zero3(data);
  mju_rotVecMatT(data + 3, dp, d->xmat + 9 * b1);
  mjtNum q1_inv[4];
  mju_negQuat(q1_inv, d->xquat + 4 * b1);
  mju_mulQuat(data + 6, q1_inv, d->xquat + 4 * b2);
  data[10] = 1;
  m->eq_active[s.weld] = 1;
  s.weld_pos = Vector3(data[3], data[4], data[5]);
}

bool MujocoPlant::grasp_engaged() const { return impl_->m->eq_active[impl_->weld] != 0; }

double MujocoPlant::grasp_slip() const {
  const Impl& s = *impl_;
  if (!grasp_engaged()) return 0;
  const Vector3 held = s.body_pos(s.gripper_body) + s.body_rot(s.gripper_body) * s.weld_pos;
  return (held - s.body_pos(s.can_body)).norm();
}

CanPose MujocoPlant::can_pose(const Scene& scene) const {
  const Impl& s = *impl_;
  CanPose c;
  c.bottom = s.body_pos(s.can_body);
  c.axis = s.body_rot(s.can_body).col(2);
  c.mouth = c.bottom + scene.can_height * c.axis;
  return c;
}

WaterCount MujocoPlant::water(const Scene& scene, const Vector2& bucket) const {
  const Impl& s = *impl_;
  const CanPose can = can_pose(scene);
  const double inner = scene.can_radius - s.settings.wall, r = s.settings.water_radius;
  WaterCount w;
  for (int b : s.water_body) {
    const Vector3 p = s.body_pos(b);
    const Vector3 d = p - can.bottom;
    const double along = d.dot(can.axis);
    const double radial = (d - along * can.axis).norm();
    const double bucket_radial = (p.head<2>() - bucket).norm();
    if (along >= 0 && along <= scene.can_height && radial <= inner)
      ++w.in_can;
    else if (bucket_radial <= scene.bucket_radius && p.z() >= scene.table_z &&
             p.z() <= scene.table_z + scene.bucket_height + r)
      ++w.in_bucket;
    else
      ++w.outside;
  }
  return w;
}

std::vector<MeshProtrusion> MujocoPlant::capsule_protrusions() const {
  const Impl& s = *impl_;
  Chain::Data data;
  s.chain.forward_kinematics(q(), data);
  std::array<Vector3, Chain::num_capsules> a, b;
  for (int c = 0; c < Chain::num_capsules; ++c)
    s.chain.capsule_segment(data, c, a[static_cast<std::size_t>(c)], b[static_cast<std::size_t>(c)]);
  std::vector<MeshProtrusion> out;
  for (int g : s.left_geoms) {
    const int mesh = s.m->geom_dataid[g];
    if (s.m->geom_type[g] != mjGEOM_MESH || mesh < 0) continue;
    MeshProtrusion p;
    p.geom = geom_body(g);
    Matrix3 R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = s.d->geom_xmat[9 * g + 3 * r + c];
    const Vector3 t = Vector3(s.d->geom_xpos[3 * g], s.d->geom_xpos[3 * g + 1], s.d->geom_xpos[3 * g + 2]) - s.offset;
    const float* v = s.m->mesh_vert + 3 * s.m->mesh_vertadr[mesh];
    for (int i = 0; i < s.m->mesh_vertnum[mesh]; ++i) {
      const Vector3 x = t + R * Vector3(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
      double best = std::numeric_limits<double>::infinity();
      int which = -1;
      for (int c = 0; c < Chain::num_capsules; ++c) {
        const double dist = segment_point_distance(a[static_cast<std::size_t>(c)], b[static_cast<std::size_t>(c)], x) -
                            s.chain.capsule_radius(c);
        if (dist < best) {
          best = dist;
          which = c;
        }
      }
      if (best > p.protrusion) {
        p.protrusion = best;
        p.vertex = x;
        p.capsule = which;
      }
    }
    out.push_back(p);
  }
  return out;
}

}  // namespace pick_and_pour
