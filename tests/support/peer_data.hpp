#pragma once
// Peer reference data for the oracle tests (pbdlib results, RobotStudio/KDL poses), read from
// RLFD_PEER_DATA_DIR (a CMake cache variable, default ../shared/data). Where the data is missing, an
// oracle test either fails (RLFD_REQUIRE_PEER_DATA=ON, as in CI) or prints one line
//   RLFD_PEER_DATA_SKIPPED: <test>: <what> not found under '<dir>'
// and returns; ctest then lists the test as skipped (tests/CMakeLists.txt).

#include <catch2/catch.hpp>

#include <iostream>
#include <string>

#ifndef RLFD_REQUIRE_PEER_DATA
#define RLFD_REQUIRE_PEER_DATA 0
#endif

namespace rlfd::test {

/// The peer data folder ("" when none was configured).
inline std::string peer_data_dir() { return RLFD_PEER_DATA_DIR; }

/// Reports that the current test's peer data (`what`, e.g. "pbdlib-oracle/gmr01") is missing: a test failure
/// under RLFD_REQUIRE_PEER_DATA, otherwise the skip line above and a Catch2 warning. The caller returns.
inline void peer_data_missing(const std::string& what) {
  const std::string test = Catch::getResultCapture().getCurrentTestName();
  const std::string where = peer_data_dir().empty() ? std::string("RLFD_PEER_DATA_DIR (empty)") : peer_data_dir();
#if RLFD_REQUIRE_PEER_DATA
  FAIL(test << ": peer data required (RLFD_REQUIRE_PEER_DATA=ON): " << what << " not found under '" << where << "'");
#else
  std::cout << "RLFD_PEER_DATA_SKIPPED: " << test << ": " << what << " not found under '" << where << "'" << std::endl;
  WARN("SKIPPED: " << what << " not found under '" << where << "'");
#endif
}

}  // namespace rlfd::test
