cell_cc_binary(NAME cellctl SRCS main.cc health.cc services.cc detect.cc supervisor_commands.cc
  DEPS cell::common_grpc cell::robot_proto cell::supervisor_proto cell::perception_proto cell::perception_grpc_convert
       cell::perception_overlay cell::model CLI11::CLI11 nlohmann_json::nlohmann_json)
