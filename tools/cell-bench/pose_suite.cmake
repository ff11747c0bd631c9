# Sources and libraries of the pose suite (owned by the suite's author). PCL and OpenCV are in
# pose_io.cc and pose_baselines.cc only.
set(CELL_BENCH_POSE_SRCS pose_suite.cc pose_io.cc pose_baselines.cc)
set(CELL_BENCH_POSE_DEPS cell::perception_estimators cell::perception_cloud cell::model cell::pcl
    opencv_core opencv_surface_matching absl::strings)
# GCC 12's false -Warray-bounds inside PCL's TransformationEstimationSVD (ICP of pcl_ppf).
set_source_files_properties(pose_baselines.cc PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
