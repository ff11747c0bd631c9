# collision module: robot collision model (FCL geometry + conservative sphere covers), the
# culled exact collision checker, the plain FCL baseline checker, and scene sources (cell.yaml,
# MoveIt planning-scene YAML). Pure core.
cell_cc_library(NAME motion_collision CORE
  SRCS ${CMAKE_CURRENT_LIST_DIR}/surface_elements.cc
       ${CMAKE_CURRENT_LIST_DIR}/min_ball.cc
       ${CMAKE_CURRENT_LIST_DIR}/sphere_cover.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_geometry.cc
       ${CMAKE_CURRENT_LIST_DIR}/robot_collision_model.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_checker_build.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_checker.cc
       ${CMAKE_CURRENT_LIST_DIR}/collision_clearance.cc
       ${CMAKE_CURRENT_LIST_DIR}/fcl_baseline_checker.cc
       ${CMAKE_CURRENT_LIST_DIR}/scene_sources.cc
       ${CMAKE_CURRENT_LIST_DIR}/moveit_scene.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor fcl
  DEPS absl::strings absl::synchronization yaml-cpp)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME motion_collision_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/sphere_cover_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/collision_checker_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/checker_errors_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/fcl_agreement_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/displacement_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/fence_post_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/scene_sources_test.cc
    DEPS cell::motion_collision)
  # Every static solid of the simulator's Bullet world is in the planner's collision world.
  cell_cc_test(NAME motion_completeness_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/completeness_test.cc
    DEPS cell::motion_collision cell::sim_physics PkgConfig::BULLET)
endif()
