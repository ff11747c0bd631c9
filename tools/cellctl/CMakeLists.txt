cell_cc_binary(NAME cellctl SRCS main.cc health.cc services.cc
  DEPS cell::common_grpc CLI11::CLI11 nlohmann_json::nlohmann_json)
