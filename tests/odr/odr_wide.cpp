// The two-instruction-set test's wide unit (built with -march=x86-64-v3: AVX2 and FMA lanes).
#include "odr_scenes.hpp"

#define RLFD_ODR_RUN run_wide
#include "odr_unit.inc"

namespace rlfd_odr {

rlfd::AvoidanceStatus evaluate_wide(Avoidance& avoidance, const Avoidance::Chain& chain,
                                    const Avoidance::JointVector& q, const Avoidance::JointVector& qdot,
                                    const std::vector<rlfd::Obstacle<double>>& obstacles) {
  return avoidance.evaluate(chain, q, qdot, obstacles);
}

}  // namespace rlfd_odr
