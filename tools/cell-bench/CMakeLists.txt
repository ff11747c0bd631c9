cell_cc_binary(NAME cell-bench SRCS main.cc report.cc rpc_suite.cc sim_suite.cc
  DEPS cell::common_grpc cell::sim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME cell_bench_report_test SRCS report_test.cc report.cc
    DEPS cell::common_core nlohmann_json::nlohmann_json absl::status)
endif()
