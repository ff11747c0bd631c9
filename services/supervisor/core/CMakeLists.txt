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
  foreach(_name packml event_log part_ledger cycle supervisor)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test/${_name}_test.cc)
      cell_cc_test(NAME supervisor_${_name}_test
        SRCS test/${_name}_test.cc $<$<NOT:$<STREQUAL:${_name},packml>>:${CMAKE_CURRENT_SOURCE_DIR}/test/scripted_port.cc>
        DEPS cell::supervisor_core)
    endif()
  endforeach()
endif()
