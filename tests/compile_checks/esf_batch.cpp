// Compile-only check of safety/esf_batch.hpp: the link ESF of many pairs in SIMD lanes, for float and double.
#include "rlfd/safety/esf_batch.hpp"

template void rlfd::link_esf_batch<float>(const rlfd::CapsuleAxis<float>*, const rlfd::Obstacle<float>*, int,
                                          const float&, rlfd::LinkEsf<float>*) noexcept;
template void rlfd::link_esf_batch<double>(const rlfd::CapsuleAxis<double>*, const rlfd::Obstacle<double>*, int,
                                           const double&, rlfd::LinkEsf<double>*) noexcept;
