# planning module: the MotionPlanner (OMPL search, shortcutting, Cartesian segments, pick and
# place, trajectory validation).
cell_cc_library(NAME motion_core CORE
  SRCS motion_planner.cc problem_builder.cc scene_cache.cc state_checker.cc free_space_planner.cc
       trajectory_validation.cc segments.cc start_escape.cc cartesian.cc pick_place.cc check_trajectory.cc
  PUBLIC_DEPS cell::motion_kinematics cell::motion_collision cell::motion_timing cell::model
              cell::common_core Eigen3::Eigen absl::status absl::statusor
  DEPS cell::ompl absl::strings absl::str_format)

if(CELL_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_LIST_DIR}/test/planning_test.cc)
  cell_cc_test(NAME motion_planning_test
    SRCS test/planning_test.cc
    DEPS cell::motion_core)
endif()
