cell_cc_binary(NAME cell-perception SRCS main.cc DEPS cell::common_grpc cell::perception_proto)
