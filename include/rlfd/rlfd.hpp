#pragma once
/// \file
/// Umbrella header: includes every public header of rlfd. No logic lives here.

#include "rlfd/version.hpp"
#include "rlfd/core/assert.hpp"
#include "rlfd/core/quaternion.hpp"
#include "rlfd/core/gaussian.hpp"
#include "rlfd/core/task_frame.hpp"
#include "rlfd/core/demonstration.hpp"
#include "rlfd/learn/kmeans.hpp"
#include "rlfd/learn/gmm.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/learn/dtw.hpp"
#include "rlfd/learn/tpgmm.hpp"
#include "rlfd/learn/model_selection.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/link_geometry.hpp"
#include "rlfd/robot/yumi.hpp"
#include "rlfd/safety/esf.hpp"
#include "rlfd/safety/esf_batch.hpp"
#include "rlfd/safety/avoidance.hpp"
