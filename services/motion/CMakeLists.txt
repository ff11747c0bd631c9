cell_cc_binary(NAME cell-motion SRCS main.cc DEPS cell::common_grpc cell::motion_proto)
