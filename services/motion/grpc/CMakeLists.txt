# gRPC adapter of the motion planner: proto <-> core conversions with the request validation,
# the service-specific metrics, and cell.motion.v1.MotionPlanner calling cell::motion::MotionPlanner.
# The conversions use the core's value types only (header), so they build and test on their own.
cell_cc_library(NAME motion_grpc_convert
  SRCS convert_geometry.cc convert_scene.cc convert_requests.cc convert_results.cc
       motion_metrics.cc
  PUBLIC_DEPS cell::motion_proto cell::common_proto cell::model Eigen3::Eigen absl::status
              absl::statusor absl::strings prometheus-cpp::core)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME motion_grpc_convert_test LABELS unit
    SRCS test/convert_test.cc test/results_test.cc
    DEPS cell::motion_grpc_convert)
endif()

cell_cc_library(NAME motion_grpc
  SRCS motion_service.cc
  PUBLIC_DEPS cell::motion_grpc_convert cell::motion_core cell::common_grpc)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME motion_grpc_test LABELS unit
    SRCS test/motion_grpc_test.cc test/motion_grpc_errors_test.cc
    DEPS cell::motion_grpc)
endif()
