cell_cc_binary(NAME cell-calibration SRCS main.cc DEPS cell::common_grpc cell::calibration_proto)
