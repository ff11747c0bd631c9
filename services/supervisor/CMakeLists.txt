# cell-supervisor: the PackML state machine, the cycle and its recovery. core/ is pure C++;
# main.cc wires.
add_subdirectory(core)
cell_cc_binary(NAME cell-supervisor SRCS main.cc DEPS cell::common_grpc cell::supervisor_proto)
