// Compile-only check of robot/dh_chain.hpp: the compile-time chain on the YuMi left arm and the run-time
// chain (every member: FK, Jacobians, frame velocities, limits), for float and double.
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"

template class rlfd::SerialChain<rlfd::YumiLeftArm, float>;
template class rlfd::SerialChain<rlfd::YumiLeftArm, double>;
template class rlfd::DynamicSerialChain<float>;
template class rlfd::DynamicSerialChain<double>;
