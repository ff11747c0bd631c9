# Motion core, one library per module (each module's targets are in its own fragment).
include(${CMAKE_CURRENT_LIST_DIR}/kinematics.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/collision.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/timing.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/planning.cmake)
