# cell::supervisor_grpc: the cell.supervisor.v1.Supervisor service over the supervisor core,
# its conversions and metrics (see CMakeLists.txt).
cell_cc_library(NAME supervisor_grpc
  SRCS ${CMAKE_CURRENT_LIST_DIR}/convert.cc
       ${CMAKE_CURRENT_LIST_DIR}/supervisor_metrics.cc
       ${CMAKE_CURRENT_LIST_DIR}/supervisor_service.cc
  PUBLIC_DEPS cell::supervisor_core cell::supervisor_proto cell::common_proto cell::common_grpc
              prometheus-cpp::core
  DEPS absl::strings absl::str_format spdlog::spdlog)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME supervisor_grpc_test LABELS unit
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/supervisor_grpc_test.cc
    DEPS cell::supervisor_grpc cell::supervisor_scripted_port)
endif()
