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

# Geometry, simulation and rendering.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(assimp CONFIG REQUIRED)
find_package(embree 3 CONFIG REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
# Double-precision Bullet (BT_USE_DOUBLE_PRECISION comes with its flags), for determinism and
# millimetre-scale contacts far from the origin.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

# Motion planning: OMPL (sampling planners), FCL (exact collision), octomap (occupancy).
find_package(fcl 0.7 CONFIG REQUIRED)
find_package(octomap CONFIG REQUIRED)
find_package(ompl CONFIG REQUIRED)
find_package(Boost REQUIRED COMPONENTS serialization filesystem system)
if(NOT TARGET cell_ompl)
  # Debian's omplConfig.cmake defines variables only; wrap them in one imported target.
  add_library(cell_ompl INTERFACE IMPORTED GLOBAL)
  target_include_directories(cell_ompl SYSTEM INTERFACE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(cell_ompl INTERFACE ${OMPL_LIBRARIES} Boost::serialization
                                            Boost::filesystem Boost::system)
  add_library(cell::ompl ALIAS cell_ompl)
endif()

# Perception: PCL (only the components used: asking for all of them pulls VTK and its MPI
# targets), OpenCV's DNN, surface_matching (a baseline) and calib3d, AprilTag, OpenSSL's
# SHA-256 for model cache keys.
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features registration
             sample_consensus filters io)
if(NOT TARGET cell_pcl)
  add_library(cell_pcl INTERFACE IMPORTED GLOBAL)
  target_include_directories(cell_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(cell_pcl INTERFACE ${PCL_DEFINITIONS})
  target_link_libraries(cell_pcl INTERFACE ${PCL_LIBRARIES})
  add_library(cell::pcl ALIAS cell_pcl)
endif()
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs dnn calib3d surface_matching)
pkg_check_modules(APRILTAG REQUIRED IMPORTED_TARGET apriltag)
find_package(OpenSSL REQUIRED)
