// Linked into every benchmark binary (built with the binary's own flags): adds to Google Benchmark's
// context, printed above the results and stored in the JSON output's "context", what the kernels were
// compiled for — the compiler, the x86 instruction sets enabled at compile time, the vector widths this
// gives Eigen's packets and rlfd's own lanes — and which of those sets the CPU running it has.
#include "rlfd/safety/esf_batch.hpp"

#include <benchmark/benchmark.h>
#include <Eigen/Core>

#include <string>

namespace {

void append(std::string& list, bool present, const char* name) {
  if (!present) return;
  if (!list.empty()) list += ' ';
  list += name;
}

std::string compiler() {
#if defined(__clang__)
  return std::string("Clang ") + __clang_version__;
#elif defined(__GNUC__)
  return std::string("GCC ") + __VERSION__;
#else
  return "unknown";
#endif
}

// The instruction sets the compiler was allowed to use (-march), from its predefined macros.
std::string built_for() {
  std::string s;
#if defined(__x86_64__) || defined(__i386__)
  bool sse42 = false, avx = false, avx2 = false, fma = false, f = false, vl = false, dq = false, bw = false;
#if defined(__SSE4_2__)
  sse42 = true;
#endif
#if defined(__AVX__)
  avx = true;
#endif
#if defined(__AVX2__)
  avx2 = true;
#endif
#if defined(__FMA__)
  fma = true;
#endif
#if defined(__AVX512F__)
  f = true;
#endif
#if defined(__AVX512VL__)
  vl = true;
#endif
#if defined(__AVX512DQ__)
  dq = true;
#endif
#if defined(__AVX512BW__)
  bw = true;
#endif
  append(s, true, "sse2");
  append(s, sse42, "sse4.2");
  append(s, avx, "avx");
  append(s, avx2, "avx2");
  append(s, fma, "fma");
  append(s, f, "avx512f");
  append(s, vl, "avx512vl");
  append(s, dq, "avx512dq");
  append(s, bw, "avx512bw");
#else
  s = "not x86";
#endif
  return s;
}

// The same sets as the CPU running the binary reports them.
std::string cpu_has() {
  std::string s;
#if (defined(__x86_64__) || defined(__i386__)) && (defined(__GNUC__) || defined(__clang__))
  __builtin_cpu_init();
  append(s, __builtin_cpu_supports("sse2") != 0, "sse2");
  append(s, __builtin_cpu_supports("sse4.2") != 0, "sse4.2");
  append(s, __builtin_cpu_supports("avx") != 0, "avx");
  append(s, __builtin_cpu_supports("avx2") != 0, "avx2");
  append(s, __builtin_cpu_supports("fma") != 0, "fma");
  append(s, __builtin_cpu_supports("avx512f") != 0, "avx512f");
  append(s, __builtin_cpu_supports("avx512vl") != 0, "avx512vl");
  append(s, __builtin_cpu_supports("avx512dq") != 0, "avx512dq");
  append(s, __builtin_cpu_supports("avx512bw") != 0, "avx512bw");
#else
  s = "unknown";
#endif
  return s;
}

std::string lanes(int doubles, int floats) {
  return std::to_string(doubles) + " double / " + std::to_string(floats) + " float";
}

const bool kContextAdded = [] {
  benchmark::AddCustomContext("rlfd_compiler", compiler());
  benchmark::AddCustomContext("rlfd_built_for", built_for());
  benchmark::AddCustomContext("rlfd_cpu_has", cpu_has());
  benchmark::AddCustomContext("rlfd_eigen_simd", Eigen::SimdInstructionSetsInUse());
  // Dynamic-size Eigen expressions and the EM kernels (learn/detail/em_kernels.hpp) use these packets.
  benchmark::AddCustomContext("rlfd_eigen_packet", lanes(Eigen::internal::packet_traits<double>::size,
                                                         Eigen::internal::packet_traits<float>::size));
  // The batched ESF and the whole-arm avoidance passes (safety/esf_batch.hpp) use these lanes.
  benchmark::AddCustomContext("rlfd_esf_lanes",
                              lanes(rlfd::detail::EsfSimd<double>::kLanes, rlfd::detail::EsfSimd<float>::kLanes));
  return true;
}();

}  // namespace
