# estimators module: the factory over the PPF and FPFH + RANSAC estimators.
if(TARGET cell_perception_ppf AND TARGET cell_perception_fpfh)
  cell_cc_library(NAME perception_estimators CORE
    SRCS estimators.cc
    PUBLIC_DEPS cell::perception_cloud absl::statusor
    DEPS cell::perception_ppf cell::perception_fpfh)
endif()
