# Supervisor core: the PackML state machine, the machine-tending cycle, recovery, part
# accounting, events and alarms. Pure C++ (no gRPC or protobuf).
cell_cc_library(NAME supervisor_core CORE
  SRCS packml.cc
       supervisor_types.cc
       event_log.cc
       alarms.cc
       part_ledger.cc
       cycle.cc
       cycle_pick.cc
       cycle_machine.cc
       supervisor.cc
       supervisor_worker.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor absl::synchronization absl::time
              Threads::Threads
  DEPS absl::strings absl::str_format)

if(CELL_BUILD_TESTS)
  # A scripted cell behind the CellPort, for the core's and the adapter's tests.
  cell_cc_library(NAME supervisor_scripted_port SRCS test/scripted_port.cc
    PUBLIC_DEPS cell::supervisor_core DEPS absl::strings)
  foreach(_name packml event_log part_ledger supervisor)
    cell_cc_test(NAME supervisor_${_name}_test SRCS test/${_name}_test.cc
      DEPS cell::supervisor_core cell::supervisor_scripted_port)
  endforeach()
endif()
