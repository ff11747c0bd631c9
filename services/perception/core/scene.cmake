# scene module: RGB-D frame -> organized cloud in the base frame, the bin as region of interest
# (pose refined from the cloud), background removal and the default geometric segmenter.
cell_cc_library(NAME perception_scene CORE
  SRCS scene.cc bin_fit.cc foreground.cc geometric_segmenter.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor
  DEPS absl::strings)

if(CELL_BUILD_TESTS)
  # Tests against the simulator in-process (fixed seeds; the renderer's object ids are the
  # ground truth of segmentation).
  add_library(cell_perception_scene_test_util STATIC test/scene_sim_util.cc)
  target_link_libraries(cell_perception_scene_test_util PUBLIC cell::perception_scene
                        cell::sim_core GTest::gtest PRIVATE cell_warnings)
  foreach(t scene bin_fit segmenter)
    cell_cc_test(NAME perception_${t}_test SRCS test/${t}_test.cc
      DEPS cell_perception_scene_test_util absl::strings)
  endforeach()
endif()
