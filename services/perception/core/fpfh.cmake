# fpfh module: the patent-free FPFH + RANSAC estimator (PCL only in fpfh_pcl.cc).
cell_cc_library(NAME perception_fpfh CORE
  SRCS fpfh_ransac.cc fpfh_pcl.cc
  PUBLIC_DEPS cell::perception_cloud absl::statusor
  DEPS cell::pcl absl::strings)
# GCC 12 reports a false -Warray-bounds inside PCL's TransformationEstimationSVD (an Eigen
# 4-vector head(3) read through SSE), instantiated here by SampleConsensusPrerejective.
set_source_files_properties(fpfh_pcl.cc PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME perception_fpfh_test SRCS test/fpfh_test.cc
    DEPS cell::perception_fpfh cell::model absl::random_random)
endif()
