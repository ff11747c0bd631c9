# cell-supervisor: the PackML state machine, the cycle and its recovery. core/ is pure C++;
# grpc/ adapts it (the Supervisor service, and the cycle's steps over the other services);
# main.cc wires.
add_subdirectory(core)
add_subdirectory(grpc)
cell_cc_binary(NAME cell-supervisor SRCS main.cc
  DEPS cell::supervisor_grpc cell::supervisor_port cell::common_grpc spdlog::spdlog)
