# overlay module: detections drawn on the camera image (silhouette outlines, axes, labels) and
# written as PNG ("a way to look", issue 5). It reads PartModel's mesh and diameter only, so it
# links the model library when that exists and otherwise its header's own dependencies.
set(_overlay_model_deps cell::model Eigen3::Eigen absl::status absl::statusor)
if(TARGET cell::perception_model)
  list(PREPEND _overlay_model_deps cell::perception_model)
endif()
cell_cc_library(NAME perception_overlay CORE
  SRCS overlay.cc
  PUBLIC_DEPS ${_overlay_model_deps}
  DEPS opencv_core opencv_imgproc opencv_imgcodecs absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_overlay_test
    SRCS test/overlay_test.cc
    DEPS cell::perception_overlay cell::model opencv_core opencv_imgcodecs)
endif()
