# The pose and perception suites list their sources and libraries in their own fragments.
include(${CMAKE_CURRENT_LIST_DIR}/pose_suite.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/perception_suite.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/grasp_suite.cmake)
cell_cc_binary(NAME cell-bench
  SRCS main.cc report.cc rpc_suite.cc sim_suite.cc mbm_suite.cc mbm_problems.cc motion_suite.cc
       motion_problems.cc cycle_suite.cc cycle_report.cc ${CELL_BENCH_POSE_SRCS} ${CELL_BENCH_PERCEPTION_SRCS} ${CELL_BENCH_GRASP_SRCS}
  DEPS cell::common_grpc cell::sim_proto cell::supervisor_proto cell::sim_core cell::motion_core cell::ompl CLI11::CLI11
       ${CELL_BENCH_POSE_DEPS} ${CELL_BENCH_PERCEPTION_DEPS} ${CELL_BENCH_GRASP_DEPS}
       nlohmann_json::nlohmann_json)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME cell_bench_report_test SRCS report_test.cc report.cc
    DEPS cell::common_core nlohmann_json::nlohmann_json absl::status)
endif()
