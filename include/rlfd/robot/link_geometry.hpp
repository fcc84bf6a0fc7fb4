#pragma once
/// \file
/// Link geometry for whole-arm collision avoidance: every link is enveloped by a capsule, a segment
/// p0–p1 fixed in one DH frame of the chain, swept by a sphere of a given radius. The gripper is the
/// last capsule. The safety field (safety/esf.hpp) measures distances to these capsules.

#include <array>
#include <cstddef>

namespace rlfd {

/// A capsule attached to one frame of a serial chain: the segment p0–p1 (coordinates in DH frame
/// `frame`, metres) swept by `radius`. Frame 0 is the frame after the base transform (no joint moves
/// it); frame k is the frame after joint k, so joints 1..k move the capsule.
struct CapsuleSpec {
  int frame;
  std::array<double, 3> p0;
  std::array<double, 3> p1;
  double radius;
};

/// A straight axis of a link in its DH frame: the six signed axis directions of the frame.
enum class LinkAxis { kPlusX, kMinusX, kPlusY, kMinusY, kPlusZ, kMinusZ };

/// The capsule that envelopes a cylinder fitted around a link: the cylinder's axis passes through
/// `line_point` (DH frame `frame`) along `axis`, spans [s_min, s_max] along it and has `radius`.
/// The capsule keeps the cylinder's segment and radius, so it contains the cylinder (its end caps
/// add up to `radius` beyond each end; a conservative envelope).
constexpr CapsuleSpec capsule_from_cylinder(int frame, LinkAxis axis, std::array<double, 3> line_point, double s_min,
                                            double s_max, double radius) noexcept {
  std::array<double, 3> u{0.0, 0.0, 0.0};
  switch (axis) {
    case LinkAxis::kPlusX: u[0] = 1.0; break;
    case LinkAxis::kMinusX: u[0] = -1.0; break;
    case LinkAxis::kPlusY: u[1] = 1.0; break;
    case LinkAxis::kMinusY: u[1] = -1.0; break;
    case LinkAxis::kPlusZ: u[2] = 1.0; break;
    case LinkAxis::kMinusZ: u[2] = -1.0; break;
  }
  CapsuleSpec c{frame, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, radius};
  for (std::size_t i = 0; i < 3; ++i) {
    c.p0[i] = line_point[i] + s_min * u[i];
    c.p1[i] = line_point[i] + s_max * u[i];
  }
  return c;
}

}  // namespace rlfd
