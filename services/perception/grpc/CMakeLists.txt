# gRPC adapter of perception: proto <-> core conversions with the request validation, the
# service-specific metrics, and cell.perception.v1.Perception calling the core's Detector,
# ModelLibrary and Localizer. The conversions use the core's value types only (headers), so
# they build and test on their own.
cell_cc_library(NAME perception_grpc_convert
  SRCS convert_frame.cc convert_detect.cc convert_models.cc convert_localization.cc
       perception_metrics.cc
  PUBLIC_DEPS cell::perception_proto cell::common_proto cell::common_core cell::model
              Eigen3::Eigen absl::status absl::statusor absl::strings prometheus-cpp::core)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_grpc_convert_test LABELS unit
    SRCS test/convert_test.cc test/convert_models_test.cc test/convert_results_test.cc
    DEPS cell::perception_grpc_convert)
endif()

# The service over the whole core.
cell_cc_library(NAME perception_grpc
  SRCS perception_service.cc
  PUBLIC_DEPS cell::perception_grpc_convert cell::perception_core cell::perception_model
              cell::perception_scene cell::perception_localization cell::common_grpc
              spdlog::spdlog)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_grpc_test LABELS unit
    SRCS test/perception_grpc_test.cc test/perception_grpc_errors_test.cc
    DEPS cell::perception_grpc)
  # End to end on simulator frames (RobotSim in-process).
  cell_cc_test(NAME perception_grpc_detect_test LABELS unit
    SRCS test/perception_detect_test.cc
    DEPS cell::perception_grpc cell::sim_grpc cell::sim_core)
endif()
