#pragma once
/// \file
/// The YuMi left arm as an Orocos KDL chain, built from the same DH rows, base and tool as
/// rlfd::YumiLeftArm: the peer the kinematics and control benchmarks measure in the same binary.
/// Segment 0 = fixed base, segments 1..7 = RotZ joints (DH offset as the joint offset) with tip
/// Rz(offset) Frame::DH(a, alpha, d, 0), segment 8 = fixed tool.
#ifdef RLFD_HAVE_KDL

#include "rlfd/robot/yumi.hpp"

#include <kdl/chain.hpp>
#include <kdl/frames.hpp>

namespace rlfd_bench {

template <typename Model = rlfd::YumiLeftArm>
KDL::Chain kdl_chain() {
  KDL::Chain chain;
  const auto& B = Model::base;
  const KDL::Rotation Rb(B.rotation[0], B.rotation[1], B.rotation[2], B.rotation[3], B.rotation[4], B.rotation[5],
                         B.rotation[6], B.rotation[7], B.rotation[8]);
  chain.addSegment(KDL::Segment(KDL::Joint(KDL::Joint::Fixed),
                                KDL::Frame(Rb, KDL::Vector(B.translation[0], B.translation[1], B.translation[2]))));
  // KDL's Segment takes the tip frame at q = 0 (it stores joint.pose(0)^-1 * f_tip), so the
  // offset rotation is part of the tip frame given here.
  for (const rlfd::DhRow& r : Model::dh)
    chain.addSegment(
        KDL::Segment(KDL::Joint(KDL::Joint::RotZ, 1.0, r.theta_offset),
                     KDL::Frame(KDL::Rotation::RotZ(r.theta_offset)) * KDL::Frame::DH(r.a, r.alpha, r.d, 0.0)));
  chain.addSegment(KDL::Segment(
      KDL::Joint(KDL::Joint::Fixed),
      KDL::Frame(KDL::Vector(Model::tool.translation[0], Model::tool.translation[1], Model::tool.translation[2]))));
  return chain;
}

}  // namespace rlfd_bench

#endif
