# timing module (issue 4, item 5): time parameterization under velocity, acceleration and jerk
# limits. Pure Eigen core, no robot dependency.
cell_cc_library(NAME motion_timing CORE
  SRCS
    ${CMAKE_CURRENT_LIST_DIR}/s_curve.cc
    ${CMAKE_CURRENT_LIST_DIR}/lower_bound.cc
    ${CMAKE_CURRENT_LIST_DIR}/interpolation_check.cc
    ${CMAKE_CURRENT_LIST_DIR}/superposition.cc
    ${CMAKE_CURRENT_LIST_DIR}/waypoint_timing.cc
    ${CMAKE_CURRENT_LIST_DIR}/bspline.cc
    ${CMAKE_CURRENT_LIST_DIR}/dense_timing.cc
    ${CMAKE_CURRENT_LIST_DIR}/time_parameterization.cc
  PUBLIC_DEPS Eigen3::Eigen absl::status absl::statusor
  DEPS absl::strings)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME motion_timing_test
    SRCS ${CMAKE_CURRENT_LIST_DIR}/test/timing_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/dense_timing_test.cc
         ${CMAKE_CURRENT_LIST_DIR}/test/s_curve_test.cc
    DEPS cell::motion_timing)
endif()
