# geometry module: the gripper model (from requests or the URDF), contacts of the pads on the
# part mesh, the slip-torque model, offline (CAD) and model-free (scene) antipodal sampling.
cell_cc_library(NAME grasp_geometry CORE
  SRCS ${CMAKE_CURRENT_LIST_DIR}/grasp_types.cc
       ${CMAKE_CURRENT_LIST_DIR}/gripper.cc
       ${CMAKE_CURRENT_LIST_DIR}/mesh_raycaster.cc
       ${CMAKE_CURRENT_LIST_DIR}/contact.cc
       ${CMAKE_CURRENT_LIST_DIR}/slip.cc
       ${CMAKE_CURRENT_LIST_DIR}/sampling.cc
       ${CMAKE_CURRENT_LIST_DIR}/sampling_cache.cc
       ${CMAKE_CURRENT_LIST_DIR}/sampling_roll.cc
       ${CMAKE_CURRENT_LIST_DIR}/sampling_scene.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor
  DEPS absl::strings absl::str_format)

if(CELL_BUILD_TESTS)
  set(_grasp_geometry_test_util ${CMAKE_CURRENT_LIST_DIR}/test/geometry_test_util.cc)
  foreach(_name gripper contact slip sampling)
    cell_cc_test(NAME grasp_${_name}_test
      SRCS ${CMAKE_CURRENT_LIST_DIR}/test/${_name}_test.cc ${_grasp_geometry_test_util}
      DEPS cell::grasp_geometry)
  endforeach()
endif()
