// Compile-only check of safety/avoidance.hpp: whole-arm avoidance on the YuMi left arm (every member,
// the lane passes of evaluate() included), for float and double.
#include "rlfd/safety/avoidance.hpp"
#include "rlfd/robot/yumi.hpp"

template class rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, float>;
template class rlfd::WholeArmAvoidance<rlfd::YumiLeftArm, double>;
