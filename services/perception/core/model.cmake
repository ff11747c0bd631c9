# model module: the part model library (mesh loading, sampling, diameter, symmetries, the
# content-keyed disk cache, pose-error metrics) and the learned (ONNX) segmenter.
# The model library builds each part's estimator through the factory.
cell_cc_library(NAME perception_model CORE
  SRCS part_model.cc model_sampling.cc symmetry.cc model_cache.cc pose_error.cc
  PUBLIC_DEPS cell::perception_cloud cell::model Eigen3::Eigen absl::status absl::statusor
  DEPS cell::perception_estimators OpenSSL::Crypto absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_model_test
    SRCS test/part_model_test.cc
    DEPS cell::perception_model cell::model absl::strings)
  cell_cc_test(NAME perception_pose_error_test
    SRCS test/pose_error_test.cc
    DEPS cell::perception_model cell::model)
endif()

cell_cc_library(NAME perception_dnn CORE
  SRCS dnn_segmenter.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor
  DEPS opencv_core opencv_dnn opencv_imgproc cell::perception_scene absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_dnn_segmenter_test
    SRCS test/dnn_segmenter_test.cc
    DEPS cell::perception_dnn cell::perception_scene)
endif()
