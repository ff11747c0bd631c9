cell_cc_binary(NAME cell-gateway SRCS main.cc DEPS cell::common_grpc cell::gateway_proto)
