# Bullet (double precision) world: robot multibody, workstation solids, parts. Pure core.
cell_cc_library(NAME sim_physics CORE
  SRCS world.cc dynamics_world.cc multibody_builder.cc robot_constraints.cc shapes_to_bullet.cc
       workstation.cc parts.cc fill_bin.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor
  DEPS PkgConfig::BULLET absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME sim_physics_test
    SRCS test/robot_test.cc test/world_test.cc test/grasp_test.cc test/fill_bin_test.cc
    DEPS cell::sim_physics)
endif()
