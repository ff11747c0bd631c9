# Grasp core, one library per module (each module's targets are in its own fragment):
#   geometry.cmake   cell::grasp_geometry (gripper model, contacts on the CAD, slip, sampling)
#   collision.cmake  cell::grasp_collision (gripper against bin, neighbours, scene; placement)
#   planner.cmake    cell::grasp_core (candidates, checks, reachability, ranking)
include(${CMAKE_CURRENT_LIST_DIR}/geometry.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/collision.cmake)
include(${CMAKE_CURRENT_LIST_DIR}/planner.cmake)
