# gRPC adapter of the grasp planner: proto <-> core conversions with the request validation,
# the service-specific metrics, the reachability check through the motion service, and
# cell.grasp.v1.GraspPlanner calling cell::grasp::GraspPlanner. The conversions use the core's
# value types (headers) and its gripper validation only, so they build and test on their own.
cell_cc_library(NAME grasp_grpc_convert
  SRCS convert_geometry.cc convert_models.cc convert_requests.cc convert_results.cc
       grasp_metrics.cc
  PUBLIC_DEPS cell::grasp_proto cell::common_proto cell::grasp_geometry cell::model
              Eigen3::Eigen absl::status absl::statusor absl::strings prometheus-cpp::core)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME grasp_grpc_convert_test LABELS unit
    SRCS test/convert_test.cc test/convert_results_test.cc
    DEPS cell::grasp_grpc_convert)
endif()

# The service over the whole core.
cell_cc_library(NAME grasp_grpc
  SRCS grasp_service.cc motion_reachability.cc gripper_file.cc
  PUBLIC_DEPS cell::grasp_grpc_convert cell::grasp_core cell::common_grpc spdlog::spdlog)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME grasp_grpc_test LABELS unit
    SRCS test/grasp_grpc_test.cc test/motion_reachability_test.cc test/gripper_file_test.cc
    DEPS cell::grasp_grpc cell::motion_grpc)
endif()
