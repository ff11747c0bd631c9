# planner module: the GraspPlanner (candidates, checks in cost order, reachability, ranking).
cell_cc_library(NAME grasp_core CORE
  SRCS ${CMAKE_CURRENT_LIST_DIR}/planner.cc
       ${CMAKE_CURRENT_LIST_DIR}/planner_checks.cc
       ${CMAKE_CURRENT_LIST_DIR}/planner_rank.cc
       ${CMAKE_CURRENT_LIST_DIR}/planner_place_slip.cc
  PUBLIC_DEPS cell::grasp_collision cell::grasp_geometry cell::model
  DEPS absl::strings absl::str_format Threads::Threads)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME grasp_planner_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/planner_test.cc
    DEPS cell::grasp_core cell::model)
endif()
