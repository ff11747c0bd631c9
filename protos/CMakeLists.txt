# One library per proto package (cell_<area>_proto, alias cell::<area>_proto). Generated code is
# written to build/gen and never committed.

# cell_proto_area(<area> [DEPS ...]): every .proto in cell/<area>/v1.
function(cell_proto_area area)
  file(GLOB protos CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cell/${area}/v1/*.proto)
  cell_proto_library(NAME ${area}_proto PROTOS ${protos} DEPS ${ARGN})
endfunction()

cell_proto_library(NAME health_proto PROTOS ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
cell_proto_area(admin)
cell_proto_area(common)
cell_proto_area(robot cell::common_proto)
cell_proto_area(sim cell::robot_proto cell::common_proto)
cell_proto_area(perception cell::common_proto)
cell_proto_area(grasp cell::perception_proto cell::motion_proto cell::common_proto)
cell_proto_area(motion cell::common_proto)
cell_proto_area(calibration cell::common_proto)
cell_proto_area(supervisor cell::common_proto)
cell_proto_area(gateway cell::supervisor_proto cell::common_proto)
