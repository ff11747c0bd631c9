# Supervisor gRPC side, one fragment per library:
#   port.cmake     cell::supervisor_port: GrpcCellPort, the cycle's steps over the robot,
#                  perception, grasp and motion services (core/cell_port.h), and the heartbeat
#   service.cmake  cell::supervisor_grpc: the cell.supervisor.v1.Supervisor service
include(${CMAKE_CURRENT_LIST_DIR}/port.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/service.cmake)
