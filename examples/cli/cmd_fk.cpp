// rlfd fk: forward kinematics and the geometric Jacobian of a YuMi arm.
#include "args.hpp"
#include "commands.hpp"
#include "summary.hpp"

#include "rlfd/core/quaternion.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"

#include <vector>

namespace rlfd_cli {
namespace {

template <typename Model>
void forward_kinematics(const std::vector<double>& joints, bool with_jacobian, Summary& summary) {
  const rlfd::SerialChain<Model, double> chain;
  typename rlfd::SerialChain<Model, double>::Data data;
  typename rlfd::SerialChain<Model, double>::JointVector q;
  for (int i = 0; i < 7; ++i) q(i) = joints[static_cast<std::size_t>(i)];
  chain.forward_kinematics(q, data);
  const Eigen::Vector4d quat = rlfd::rotation_to_quat(data.R_tool);
  summary.add_list("position", {data.p_tool.x(), data.p_tool.y(), data.p_tool.z()});
  summary.add_list("quaternion", {quat(0), quat(1), quat(2), quat(3)});
  summary.add("within_limits", chain.within_limits(q) ? "yes" : "no");
  if (!with_jacobian) return;
  typename rlfd::SerialChain<Model, double>::Jacobian J;
  chain.tool_jacobian(data, J);
  for (int r = 0; r < 6; ++r) {
    std::vector<double> row(7);
    for (int c = 0; c < 7; ++c) row[static_cast<std::size_t>(c)] = J(r, c);
    summary.add_list("jacobian_row_" + std::to_string(r + 1), row);
  }
}

template <rlfd::YumiSide Side, rlfd::YumiGeometry Geometry>
void by_frame(const std::string& frame, const std::vector<double>& q, bool jac, Summary& s) {
  if (frame == "tcp") {
    forward_kinematics<rlfd::YumiArm<Side, Geometry, rlfd::YumiTool::kTcp>>(q, jac, s);
  } else {
    forward_kinematics<rlfd::YumiArm<Side, Geometry, rlfd::YumiTool::kTool0>>(q, jac, s);
  }
}

template <rlfd::YumiSide Side>
void by_geometry(const std::string& geometry, const std::string& frame, const std::vector<double>& q, bool jac,
                 Summary& s) {
  if (geometry == "urdf") {
    by_frame<Side, rlfd::YumiGeometry::kUrdf>(frame, q, jac, s);
  } else {
    by_frame<Side, rlfd::YumiGeometry::kAbb>(frame, q, jac, s);
  }
}

}  // namespace

int run_fk(const std::vector<std::string>& tokens, std::ostream& out) {
  const Args args("fk", tokens, {"arm", "geometry", "frame"}, {"jacobian", "json"});
  const std::string arm = args.required("arm");
  const std::string geometry = args.value("geometry", "urdf");
  const std::string frame = args.value("frame", "tcp");
  if (arm != "yumi-left" && arm != "yumi-right")
    throw UsageError("--arm must be yumi-left or yumi-right, got '" + arm + "'");
  if (geometry != "urdf" && geometry != "abb")
    throw UsageError("--geometry must be urdf or abb, got '" + geometry + "'");
  if (frame != "tcp" && frame != "tool0") throw UsageError("--frame must be tcp or tool0, got '" + frame + "'");
  if (args.positionals().size() != 7) {
    throw UsageError("expected 7 joint angles Q1 .. Q7 (rad, physical order), got " +
                     std::to_string(args.positionals().size()));
  }
  std::vector<double> q;
  for (std::size_t i = 0; i < 7; ++i) {
    q.push_back(Args::parse_number(args.positionals()[i], "joint angle Q" + std::to_string(i + 1)));
  }
  Summary summary;
  summary.add("arm", arm);
  summary.add("geometry", geometry);
  summary.add("frame", frame);
  if (arm == "yumi-left") {
    by_geometry<rlfd::YumiSide::kLeft>(geometry, frame, q, args.flag("jacobian"), summary);
  } else {
    by_geometry<rlfd::YumiSide::kRight>(geometry, frame, q, args.flag("jacobian"), summary);
  }
  summary.print(out, args.flag("json"));
  return 0;
}

}  // namespace rlfd_cli
