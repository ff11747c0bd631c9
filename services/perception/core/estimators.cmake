# estimators module: the factory over the PPF and FPFH + RANSAC estimators.
cell_cc_library(NAME perception_estimators CORE
  SRCS estimators.cc
  PUBLIC_DEPS cell::perception_cloud absl::statusor
  DEPS cell::perception_ppf cell::perception_fpfh)
