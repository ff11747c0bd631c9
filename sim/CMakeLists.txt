cell_cc_binary(NAME cell-robot-sim SRCS main.cc
  DEPS cell::common_grpc cell::robot_proto cell::sim_proto)
