# gRPC adapter of the simulator: proto <-> core conversions and the Robot and SimControl
# services calling cell::sim::RobotSim.
cell_cc_library(NAME sim_grpc
  SRCS convert.cc convert_motion.cc convert_camera.cc convert_sim.cc
       robot_service.cc robot_service_io.cc sim_control_service.cc
  PUBLIC_DEPS cell::sim_core cell::common_grpc cell::robot_proto cell::sim_proto
  DEPS OpenSSL::Crypto absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME sim_grpc_test LABELS unit
    SRCS test/robot_service_test.cc test/payload_service_test.cc test/shake_service_test.cc
    DEPS cell::sim_grpc)
endif()
