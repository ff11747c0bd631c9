cell_cc_binary(NAME cell-grasp SRCS main.cc DEPS cell::common_grpc cell::grasp_proto)
