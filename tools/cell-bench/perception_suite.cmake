# Sources and libraries of the perception suite: the DetectParts pipeline on simulated bins.
set(CELL_BENCH_PERCEPTION_SRCS perception_suite.cc perception_scenes.cc perception_score.cc)
set(CELL_BENCH_PERCEPTION_DEPS cell::perception_core cell::perception_model
    cell::perception_scene cell::perception_overlay cell::model absl::strings)

# The harness (simulated scenes, truth, visibility, scoring) is tested without the detector.
if(CELL_BUILD_TESTS)
  cell_cc_test(NAME cell_bench_perception_harness_test
    SRCS perception_harness_test.cc perception_scenes.cc perception_score.cc
    DEPS cell::sim_core cell::perception_overlay cell::model absl::strings)
endif()
