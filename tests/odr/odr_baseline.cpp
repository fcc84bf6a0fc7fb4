// The two-instruction-set test's baseline unit (built with -march=x86-64: SSE2 lanes).
#include "odr_scenes.hpp"

#define RLFD_ODR_RUN run_baseline
#include "odr_unit.inc"
