# kinematics module: kinematic tree on Eigen (FK, Jacobians, groups), numerical IK, SRDF reader.
# tinyxml2 comes with libtinyxml2-dev (Debian; also pulled in by libkdl-parser-dev). Found here
# and made global because consumers of the static library link it too.
if(NOT TARGET tinyxml2::tinyxml2)
  find_package(tinyxml2 CONFIG REQUIRED)
  set_target_properties(tinyxml2::tinyxml2 PROPERTIES IMPORTED_GLOBAL TRUE)
endif()

cell_cc_library(NAME motion_kinematics CORE
  SRCS kinematics.cc ik.cc srdf.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor
  DEPS absl::strings tinyxml2::tinyxml2)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME motion_kinematics_test
    SRCS test/kinematics_test.cc
    DEPS cell::motion_kinematics)
endif()
