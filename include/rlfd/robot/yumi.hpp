#pragma once
/// \file
/// The ABB YuMi (IRB 14000) arms as compile-time models for SerialChain.
///
/// !!! JOINT ORDER IS PHYSICAL (base to flange), NOT URDF NUMERICAL ORDER !!!
///     q = (joint_1, joint_2, joint_7, joint_3, joint_4, joint_5, joint_6)   [URDF names]
///     i.e. ABB axes 1, 2, 7, 3, 4, 5, 6. URDF joint_7 is the arm-angle axis and is the THIRD joint
///     of the chain. Reorder your ROS joint_states before calling SerialChain with a YuMi model.
///
/// Base frame: yumi_body of the public URDF (yumi_description/urdf/yumi.urdf). For the `world`
/// frame of yumi.urdf.xacro add z + 0.1 m. Units: metres, radians, rad/s.
///
/// Variants (pick with YumiArm<side, geometry, tool>, or the aliases at the bottom):
/// - YumiGeometry::kUrdf: the numbers of the public URDF (elbow a_3 = 41.88 mm, d_3 = 251.56 mm).
/// - YumiGeometry::kAbb: ABB-nominal elbow (a_3 = 40.5 mm, d_3 = 251.5 mm), which reproduces ten
///   RobotStudio flange poses to 0.008 mm (the URDF values miss them by 1.4 mm).
/// - YumiTool::kTool0: the ABB flange tool0 (= URDF gripper_<side>_base) = DH frame 7.
/// - YumiTool::kTcp: the Smart Gripper tool point, tool0 + 0.1142 m along tool0's z.
/// Defaults: YumiLeftArm / YumiRightArm = URDF geometry with the TCP.
///
/// Provenance (all in the project's reference data, /work/shared/data/yumi): DH table, base
/// transforms and limits from dh_tables.md / dh_params.csv / joints_{left,right}.csv (URDF commit
/// fb7f57df of OrebroUniversity/yumi); capsules from the cylinders fitted to the URDF collision
/// meshes (cylinders_left.txt). Verified against Orocos KDL on the URDF (tests/robot/yumi.test.cpp).

#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/link_geometry.hpp"

#include <array>

namespace rlfd {

/// Which arm.
enum class YumiSide { kLeft, kRight };
/// Which elbow geometry: the public URDF's or ABB's nominal one.
enum class YumiGeometry { kUrdf, kAbb };
/// Which tool point: the flange (tool0) or the Smart Gripper TCP (tool0 + 0.1142 m z).
enum class YumiTool { kTool0, kTcp };

namespace detail {

constexpr double kYumiHalfPi = 1.5707963267948966;

/// Standard DH rows of a YuMi arm in physical joint order (identical for both arms).
constexpr std::array<DhRow, 7> yumi_dh(YumiGeometry g) noexcept {
  return {{
      {-0.03, -kYumiHalfPi, 0.1, 0.0},                             // joint_1
      {0.03, kYumiHalfPi, 0.0, 0.0},                               // joint_2
      {g == YumiGeometry::kUrdf ? 0.04188 : 0.0405, -kYumiHalfPi,  // joint_7
       g == YumiGeometry::kUrdf ? 0.25156 : 0.2515, 0.0},
      {-0.0405, kYumiHalfPi, 0.0, kYumiHalfPi},  // joint_3
      {0.027, -kYumiHalfPi, 0.265, 0.0},         // joint_4
      {-0.027, kYumiHalfPi, 0.0, 0.0},           // joint_5
      {0.0, 0.0, 0.036, 0.0},                    // joint_6
  }};
}

/// yumi_body -> DH frame 0 = URDF joint_1 origin (xyz, rpy) · Rz(pi), evaluated in double.
/// Left: xyz (0.05355, 0.0725, 0.41492), rpy (0.9781, -0.5716, 2.318).
/// Right: xyz (0.05355, -0.0725, 0.41492), rpy (-0.9795, -0.5682, -2.3155).
constexpr FixedTransform yumi_base(YumiSide s) noexcept {
  return s == YumiSide::kLeft ? FixedTransform{{0.5715600334470412, 0.10484681413680653, 0.81383430360938858,    //
                                                -0.61697771433947779, 0.70878713901555546, 0.34199311626782281,  //
                                                -0.54097839899061606, -0.697587225464676, 0.46980254862446713},
                                               {0.05355, 0.0725, 0.41492}}
                              : FixedTransform{{0.57125911840099164, -0.10708855182999326, 0.81375368614260446,  //
                                                0.61975354406280936, 0.70629866925240947, -0.34212239686092261,  //
                                                -0.53811575359332198, 0.69976726979705905, 0.46984806465011741},
                                               {0.05355, -0.0725, 0.41492}};
}

/// Capsules in DH frames, from the cylinders fitted to the URDF collision meshes (cylinders_left.txt,
/// the tightest line "r_min" of each link, its span along the link axis; links 1 and 2 rounded up by 0.1 mm,
/// to 0.0826 and 0.0794, because their meshes have vertices 0.006 and 0.020 mm outside the fitted radii
/// 0.0825 and 0.0793: with these radii every vertex of every left-arm mesh is inside). The right arm has the same
/// DH table and the same link meshes, so the same capsules in its DH frames.
/// The gripper (base + closed fingers) is one capsule on frame 7 = tool0: radius 0.042 about the line
/// through (0, 0.0039, 0); its segment ends at 0.0971 m, where the end cap still covers the
/// finger cylinder (radius 0.0121 about the z axis, up to 0.1359 m): sqrt(0.042² − 0.016²) = 0.0388.
constexpr std::array<CapsuleSpec, 8> yumi_capsules() noexcept {
  return {{
      capsule_from_cylinder(1, LinkAxis::kMinusY, {0.0161, 0.0, 0.0158}, -0.1000, 0.0489, 0.0826),
      capsule_from_cylinder(2, LinkAxis::kPlusZ, {-0.0154, -0.0190, 0.0}, -0.0483, 0.1728, 0.0794),
      capsule_from_cylinder(3, LinkAxis::kMinusY, {-0.0228, 0.0, 0.0210}, -0.0787, 0.0482, 0.0759),
      capsule_from_cylinder(4, LinkAxis::kPlusZ, {0.0195, -0.0201, 0.0}, -0.0482, 0.1646, 0.0747),
      capsule_from_cylinder(5, LinkAxis::kMinusY, {-0.0139, 0.0, 0.0172}, -0.1004, 0.0320, 0.0631),
      capsule_from_cylinder(6, LinkAxis::kPlusZ, {0.0124, -0.0170, 0.0}, -0.0663, 0.0328, 0.0584),
      capsule_from_cylinder(7, LinkAxis::kPlusZ, {0.0, 0.0, 0.0}, -0.0180, 0.0055, 0.0315),
      capsule_from_cylinder(7, LinkAxis::kPlusZ, {0.0, 0.0039, 0.0}, 0.0, 0.0971, 0.0420),  // gripper
  }};
}

}  // namespace detail

/// Distance from tool0 to the Smart Gripper tool point along tool0's z axis [m].
constexpr double kYumiTcpOffset = 0.1142;

/// A YuMi arm model for SerialChain<YumiArm<...>, Scalar>. Joint order is PHYSICAL (see the file
/// comment): joint_1, joint_2, joint_7, joint_3, joint_4, joint_5, joint_6.
template <YumiSide Side, YumiGeometry Geometry = YumiGeometry::kUrdf, YumiTool Tool = YumiTool::kTcp>
struct YumiArm {
  static constexpr YumiSide side = Side;
  static constexpr YumiGeometry geometry = Geometry;
  static constexpr YumiTool tool_kind = Tool;
  static constexpr int dof = 7;
  /// Standard DH table, A_i = Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha).
  static constexpr std::array<DhRow, 7> dh = detail::yumi_dh(Geometry);
  /// yumi_body -> DH frame 0.
  static constexpr FixedTransform base = detail::yumi_base(Side);
  /// DH frame 7 (= tool0) -> tool point.
  static constexpr FixedTransform tool =
      Tool == YumiTool::kTcp ? translation_transform(0.0, 0.0, kYumiTcpOffset) : kIdentityTransform;
  /// Position limits [rad] from the URDF, physical order.
  static constexpr std::array<double, 7> q_min{-2.9408797896, -2.5045474766, -2.9408797896, -2.1554816262,
                                               -5.0614548308, -1.5358897418, -3.9968039871};
  static constexpr std::array<double, 7> q_max{2.9408797896, 0.75921822462, 2.9408797896, 1.3962634016,
                                               5.0614548308, 2.4085543677,  3.9968039871};
  /// Speed limits [rad/s] from the URDF (180 deg/s for axes 1, 2, 7, 3; 400 deg/s for 4, 5, 6).
  static constexpr std::array<double, 7> qd_max{3.1415926536, 3.1415926536, 3.1415926536, 3.1415926536,
                                                6.981317008,  6.981317008,  6.981317008};
  /// Link capsules 1..7 (on DH frames 1..7) and the gripper (on frame 7), in that order.
  static constexpr std::array<CapsuleSpec, 8> capsules = detail::yumi_capsules();
};

/// Left arm, URDF geometry, Smart Gripper TCP (the default).
using YumiLeftArm = YumiArm<YumiSide::kLeft, YumiGeometry::kUrdf, YumiTool::kTcp>;
/// Right arm, URDF geometry, Smart Gripper TCP (the default).
using YumiRightArm = YumiArm<YumiSide::kRight, YumiGeometry::kUrdf, YumiTool::kTcp>;
/// ABB-nominal elbow, Smart Gripper TCP.
using YumiLeftArmAbb = YumiArm<YumiSide::kLeft, YumiGeometry::kAbb, YumiTool::kTcp>;
using YumiRightArmAbb = YumiArm<YumiSide::kRight, YumiGeometry::kAbb, YumiTool::kTcp>;
/// URDF geometry, tool point = flange tool0.
using YumiLeftArmTool0 = YumiArm<YumiSide::kLeft, YumiGeometry::kUrdf, YumiTool::kTool0>;
using YumiRightArmTool0 = YumiArm<YumiSide::kRight, YumiGeometry::kUrdf, YumiTool::kTool0>;

}  // namespace rlfd
