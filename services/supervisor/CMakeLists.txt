cell_cc_binary(NAME cell-supervisor SRCS main.cc DEPS cell::common_grpc cell::supervisor_proto)
