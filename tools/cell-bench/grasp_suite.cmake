# Sources and libraries of the grasp suite: perception, grasp planning, reachability through the
# motion core and PlanPick on simulated bins, each best grasp executed in the simulator.
set(CELL_BENCH_GRASP_SRCS grasp_suite.cc grasp_summary.cc grasp_exec.cc grasp_reach.cc)
set(CELL_BENCH_GRASP_DEPS cell::grasp_core cell::grasp_geometry)

# The harness (plan, execute, judge; reachability) is tested without the grasp planner.
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME grasp_harness_test
    SRCS grasp_harness_test.cc grasp_exec.cc grasp_reach.cc perception_scenes.cc
    DEPS cell::sim_core cell::motion_core cell::grasp_geometry cell::perception_overlay
         cell::model absl::strings)
endif()
