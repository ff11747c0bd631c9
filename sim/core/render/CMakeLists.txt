# Embree RGB-D renderer with the sensor model. Pure core.
cell_cc_library(NAME sim_render CORE
  SRCS camera_model.cc renderer.cc embree_scene.cc frame.cc shadows.cc shading.cc
       sensor_model.cc perlin.cc png.cc worker_pool.cc fiducial.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor
  DEPS embree PkgConfig::APRILTAG opencv_core opencv_imgproc opencv_imgcodecs absl::strings Threads::Threads)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME sim_render_test
    SRCS test/camera_model_test.cc test/renderer_test.cc test/sensor_model_test.cc
         test/appearance_test.cc test/fiducial_test.cc
    DEPS cell::sim_render PkgConfig::APRILTAG opencv_core opencv_imgcodecs)
endif()
