# Supervisor core: the PackML state machine, the machine-tending cycle, recovery, part
# accounting, events and alarms. Pure C++ (no gRPC or protobuf).
cell_cc_library(NAME supervisor_core CORE
  SRCS packml.cc
  PUBLIC_DEPS absl::status absl::statusor
  DEPS absl::strings)

if(CELL_BUILD_TESTS)
  foreach(_name packml)
    cell_cc_test(NAME supervisor_${_name}_test SRCS test/${_name}_test.cc DEPS cell::supervisor_core)
  endforeach()
endif()
