# localization module: LocateFixture / LocateStation from AprilTags (AprilTag 3 + OpenCV PnP) or
# from the fixture's geometry (own point-to-plane ICP) and the bin's (RefineBin).
cell_cc_library(NAME perception_localization CORE
  SRCS localization.cc localization_fiducials.cc localization_geometry.cc
  PUBLIC_DEPS cell::model cell::perception_scene absl::statusor
  DEPS PkgConfig::APRILTAG opencv_core opencv_calib3d opencv_imgproc absl::strings)

if(CELL_BUILD_TESTS)
  # Synthetic tag images drawn by the test (no simulator).
  cell_cc_test(NAME perception_localization_fiducial_test SRCS test/localization_fiducial_test.cc
    DEPS cell::perception_localization opencv_core opencv_imgproc absl::strings)
  # The simulated cell in-process: both methods at both stations, against the ground truth.
  cell_cc_test(NAME perception_localization_test SRCS test/localization_test.cc
    DEPS cell::perception_localization cell_perception_scene_test_util absl::strings)
endif()
