# collision module: the gripper against the bin, the neighbouring parts and the scene cloud
# (FCL, octomap), and placement into the fixture or onto the conveyor.
cell_cc_library(NAME grasp_collision CORE
  SRCS ${CMAKE_CURRENT_LIST_DIR}/collision_shapes.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_world.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_checks.cc
       ${CMAKE_CURRENT_LIST_DIR}/placement.cc
  PUBLIC_DEPS cell::grasp_geometry cell::model Eigen3::Eigen absl::status absl::statusor fcl
              octomap octomath
  DEPS absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME grasp_collision_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/collision_test.cc
    DEPS cell::grasp_collision)
  cell_cc_test(NAME grasp_placement_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/placement_test.cc
    DEPS cell::grasp_collision)
endif()
