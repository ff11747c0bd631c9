# pose module: point-cloud primitives, the prepared scene and ICP (cell::perception_cloud), and
# the point-pair-feature estimator (cell::perception_ppf). No PCL.
cell_cc_library(NAME perception_cloud CORE
  SRCS cloud.cc prepare_scene.cc refine.cc recognize.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor)

cell_cc_library(NAME perception_ppf CORE
  SRCS ppf_model.cc ppf_match.cc ppf_estimator.cc
  PUBLIC_DEPS cell::perception_cloud
  DEPS absl::strings Threads::Threads)

if(CELL_BUILD_TESTS)
  # Test helpers: a PCD reader (LZF) and synthetic scenes of a mesh seen from a camera.
  add_library(cell_perception_pose_testutil STATIC
    test/pcd_reader.cc test/synthetic_scene.cc)
  target_include_directories(cell_perception_pose_testutil PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(cell_perception_pose_testutil
    PUBLIC cell::perception_cloud cell::model absl::statusor
    PRIVATE absl::strings cell_warnings)

  cell_cc_test(NAME perception_cloud_test
    SRCS test/cloud_test.cc test/refine_test.cc
    DEPS cell::perception_cloud cell_perception_pose_testutil)
  cell_cc_test(NAME perception_ppf_test
    SRCS test/ppf_test.cc
    DEPS cell::perception_ppf cell_perception_pose_testutil)
  # Needs $CELL_TESTDATA_DIR/pcl; about 100 s on the loaded 2-core machine.
  cell_cc_test(NAME perception_ppf_real_data_test
    SRCS test/ppf_real_data_test.cc
    DEPS cell::perception_ppf cell_perception_pose_testutil
    LABELS slow)
endif()
