# detect module: the DetectParts pipeline (detector*.cc, verification, ranking).
cell_cc_library(NAME perception_core CORE
  SRCS detector.cc detector_stages.cc detector_cloud.cc verify.cc
  PUBLIC_DEPS cell::perception_model cell::perception_scene cell::perception_cloud
              absl::statusor
  DEPS absl::strings absl::str_format)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_detector_test
    SRCS test/detector_test.cc
    DEPS cell::perception_core cell_perception_scene_test_util cell::model)
endif()
