# overlay module: detections drawn on the camera image (silhouette outlines, axes, labels) and
# written as PNG ("a way to look"). It reads PartModel's mesh and diameter.
cell_cc_library(NAME perception_overlay CORE
  SRCS overlay.cc
  PUBLIC_DEPS cell::perception_model cell::perception_scene cell::model Eigen3::Eigen absl::status
              absl::statusor
  DEPS opencv_core opencv_imgproc opencv_imgcodecs absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_overlay_test
    SRCS test/overlay_test.cc
    DEPS cell::perception_overlay cell::model opencv_core opencv_imgcodecs)
endif()
