# Every third-party dependency of the cell, found once here. All of them are Debian 12
# packages installed by tools/bootstrap.
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

# gRPC and protobuf. Debian ships gRPC's CMake config; protoc and the C++ plugin are binaries.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(CELL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(absl CONFIG REQUIRED)

find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(prometheus-cpp CONFIG REQUIRED)

if(CELL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
