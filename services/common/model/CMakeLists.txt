# Models shared by the simulator, motion, grasp and calibration: shapes and meshes, the robot
# (URDF + limits file), the cell description (cell.yaml), the part library. Pure core.
cell_cc_library(NAME model CORE
  SRCS shapes.cc mesh_properties.cc robot_model.cc robot_limits.cc cell_description.cc
       part_library.cc yaml_util.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor absl::strings yaml-cpp
  DEPS PkgConfig::URDFDOM assimp::assimp)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME model_test
    SRCS test/shapes_test.cc test/mesh_properties_test.cc test/yaml_util_test.cc
         test/robot_model_test.cc test/humanoid_test.cc test/reach_test.cc
         test/cell_description_test.cc test/part_library_test.cc
    DEPS cell::model)
endif()
