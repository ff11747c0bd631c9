add_subdirectory(render)
add_subdirectory(physics)

# The simulated robot: control, safety, watchdog, machine IO, randomization, the engine.
cell_cc_library(NAME sim_core CORE
  SRCS trajectory.cc safety.cc watchdog.cc thermal.cc machine.cc randomization.cc
       controller.cc robot_sim.cc robot_sim_step.cc robot_sim_motion.cc robot_sim_api.cc
       robot_sim_io.cc robot_sim_scene.cc robot_sim_shaker.cc shaker.cc
  PUBLIC_DEPS cell::model cell::sim_render cell::sim_physics Eigen3::Eigen absl::status
              absl::statusor absl::strings Threads::Threads
  DEPS yaml-cpp)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME sim_core_test
    SRCS test/trajectory_test.cc test/safety_test.cc test/machine_test.cc test/thermal_test.cc
         test/controller_test.cc test/shaker_test.cc
    DEPS cell::sim_core)
  cell_cc_test(NAME robot_sim_test LABELS unit
    SRCS test/robot_sim_test.cc test/scripted_pick_test.cc test/held_payload_test.cc
         test/shake_bin_test.cc test/self_contact_test.cc test/sim_test_util.cc
    DEPS cell::sim_core)
endif()
