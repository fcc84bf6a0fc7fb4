#pragma once
// Names shared by the robot and control parts of the module.
#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/esf.hpp"

#include <string>

namespace rlfd_python {

/// 'left' or 'right' (ValueError naming the argument `arm` of `fn` otherwise).
rlfd::YumiSide yumi_side(const std::string& side, const char* fn);
/// "ok", "penetration", "coincident" or "invalid_input".
const char* esf_status_name(rlfd::EsfStatus s);

}  // namespace rlfd_python
