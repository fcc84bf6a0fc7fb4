#pragma once
// The scenes of the two-instruction-set test (odr.test.cpp): each of odr_baseline.cpp and
// odr_wide.cpp includes this header and compiles it with its own -march; nothing here is inline
// outside the rlfd headers themselves, so every function below has one definition per unit.

#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/avoidance.hpp"

#include <cstddef>
#include <string>
#include <vector>

namespace rlfd_odr {

using Avoidance = rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, double>;
using Evaluate = rlfd::AvoidanceStatus (Avoidance::*)(const Avoidance::Chain&, const Avoidance::Data&,
                                                      const rlfd::Obstacle<double>*, int) noexcept;

/// What one unit reports: its lanes, the sizes of the public types, the address of its
/// instantiation of WholeArmAvoidance::evaluate, and per scene the status, ESF_min, the closest
/// pair, the active pairs and q̇0.
struct UnitReport {
  std::string isa;
  int lanes_double = 0;
  std::size_t sizeof_avoidance = 0, sizeof_result = 0, sizeof_link_esf = 0;
  Evaluate evaluate = nullptr;
  std::vector<int> status, closest_capsule, closest_obstacle, active;
  std::vector<double> esf_min, qdot0;  // qdot0: 7 per scene
};

/// The scenes evaluated by the unit built with the x86-64 baseline (SSE2) ...
UnitReport run_baseline(int scenes);
/// ... and by the unit built with x86-64-v3 (AVX2, FMA); call it only where the CPU has both.
UnitReport run_wide(int scenes);
/// One evaluation by the wide unit of an object constructed elsewhere (its layout must agree).
rlfd::AvoidanceStatus evaluate_wide(Avoidance& avoidance, const Avoidance::Chain& chain,
                                    const Avoidance::JointVector& q, const Avoidance::JointVector& qdot,
                                    const std::vector<rlfd::Obstacle<double>>& obstacles);

}  // namespace rlfd_odr
