add_subdirectory(core)
add_subdirectory(grpc)
cell_cc_binary(NAME cell-robot-sim SRCS main.cc
  DEPS cell::sim_grpc cell::common_grpc cell::robot_proto cell::sim_proto)
