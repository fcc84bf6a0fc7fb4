#pragma once
/// \file
/// Umbrella header: includes every public header of rlfd. No logic lives here.

#include "rlfd/version.hpp"
