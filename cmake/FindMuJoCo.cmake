# FindMuJoCo: MuJoCo's C API (Debian 12: libmujoco-dev 2.2.2), as the imported target MuJoCo::MuJoCo.
# Debian's own mujocoConfig.cmake names /usr/include/libqhull_r/ among its include directories, which only
# libqhull-dev provides, and MuJoCo's public headers do not need; this module asks for the header and the
# library alone.
#   MuJoCo_FOUND, MuJoCo_VERSION, MuJoCo_INCLUDE_DIR, MuJoCo_LIBRARY
find_path(MuJoCo_INCLUDE_DIR NAMES mujoco/mujoco.h)
find_library(MuJoCo_LIBRARY NAMES mujoco)
if(MuJoCo_INCLUDE_DIR AND EXISTS "${MuJoCo_INCLUDE_DIR}/mujoco/mujoco.h")
  file(STRINGS "${MuJoCo_INCLUDE_DIR}/mujoco/mujoco.h" mujoco_version_line REGEX "^#define mjVERSION_HEADER [0-9]+")
  string(REGEX REPLACE "^#define mjVERSION_HEADER ([0-9]+).*" "\\1" mujoco_version_number "${mujoco_version_line}")
  if(mujoco_version_number)
    math(EXPR mujoco_major "${mujoco_version_number} / 100")
    math(EXPR mujoco_minor "(${mujoco_version_number} % 100) / 10")
    math(EXPR mujoco_patch "${mujoco_version_number} % 10")
    set(MuJoCo_VERSION "${mujoco_major}.${mujoco_minor}.${mujoco_patch}")
  endif()
endif()
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(MuJoCo REQUIRED_VARS MuJoCo_LIBRARY MuJoCo_INCLUDE_DIR VERSION_VAR MuJoCo_VERSION)
if(MuJoCo_FOUND AND NOT TARGET MuJoCo::MuJoCo)
  add_library(MuJoCo::MuJoCo UNKNOWN IMPORTED)
  set_target_properties(MuJoCo::MuJoCo PROPERTIES IMPORTED_LOCATION "${MuJoCo_LIBRARY}"
                        INTERFACE_INCLUDE_DIRECTORIES "${MuJoCo_INCLUDE_DIR}")
endif()
mark_as_advanced(MuJoCo_INCLUDE_DIR MuJoCo_LIBRARY)
