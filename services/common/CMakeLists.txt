# Pure core: configuration, command line, logging, status macros (no gRPC, no protobuf).
cell_cc_library(NAME common_core CORE
  SRCS core/config.cc core/command_line.cc core/logging.cc
  PUBLIC_DEPS absl::status absl::statusor absl::strings spdlog::spdlog fmt::fmt
  DEPS yaml-cpp CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(cell_common_core PRIVATE CELL_VERSION="${PROJECT_VERSION}")

# gRPC side of every service: server bootstrap, metrics, admin service, client helpers.
cell_cc_library(NAME common_grpc
  SRCS grpc/server.cc grpc/metrics.cc grpc/admin_service.cc grpc/status.cc grpc/client.cc
  PUBLIC_DEPS cell::common_core cell::admin_proto cell::health_proto gRPC::grpc++
              prometheus-cpp::core prometheus-cpp::pull
  DEPS gRPC::grpc++_reflection nlohmann_json::nlohmann_json)
target_compile_definitions(cell_common_grpc PRIVATE
  CELL_VERSION="${PROJECT_VERSION}" CELL_BUILD_TYPE="${CMAKE_BUILD_TYPE}"
  CELL_COMPILER="${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME common_core_test
    SRCS core/test/config_test.cc core/test/logging_test.cc
    DEPS cell::common_core)
  cell_cc_test(NAME common_grpc_test
    SRCS grpc/test/server_test.cc grpc/test/metrics_test.cc
    DEPS cell::common_grpc)
endif()

add_subdirectory(model)
