# The MuJoCo backend's test where MuJoCo was not found at configure time: skipped with this message, or a
# failure where RLFD_REQUIRE_MUJOCO=1.
if("$ENV{RLFD_REQUIRE_MUJOCO}" STREQUAL "1")
  message(FATAL_ERROR "MuJoCo was not found when rlfd was configured (Debian: apt-get install libmujoco-dev), "
                      "and RLFD_REQUIRE_MUJOCO=1")
endif()
message("RLFD_MUJOCO_SKIPPED: MuJoCo was not found when rlfd was configured (Debian: apt-get install libmujoco-dev); "
        "the pick-and-pour MuJoCo test did not run")
