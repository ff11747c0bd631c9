# Sources and libraries of the perception suite (owned by the suite's author). The suite runs
# the DetectParts pipeline (cell::perception_core) on simulated bins; until every perception
# library it needs exists, cell-bench builds a stand-in that refuses to run (exit 1, naming
# what is missing), so the rest of the tree keeps configuring.
set(_perception_bench_needs cell::perception_core cell::perception_model cell::perception_scene
    cell::perception_overlay)
set(_perception_bench_missing)
foreach(_t IN LISTS _perception_bench_needs)
  if(NOT TARGET ${_t})
    list(APPEND _perception_bench_missing ${_t})
  endif()
endforeach()
if(_perception_bench_missing)
  message(STATUS "cell-bench perception: not built until ${_perception_bench_missing} exist")
  string(REPLACE ";" ", " _perception_bench_missing_text "${_perception_bench_missing}")
  set(CELL_BENCH_PERCEPTION_SRCS perception_suite_unavailable.cc)
  set(CELL_BENCH_PERCEPTION_DEPS)
  set_source_files_properties(perception_suite_unavailable.cc PROPERTIES COMPILE_DEFINITIONS
    "CELL_BENCH_PERCEPTION_MISSING=\"${_perception_bench_missing_text}\"")
else()
  set(CELL_BENCH_PERCEPTION_SRCS perception_suite.cc perception_scenes.cc perception_score.cc)
  set(CELL_BENCH_PERCEPTION_DEPS cell::perception_core cell::perception_model
      cell::perception_scene cell::perception_overlay cell::model absl::strings)
endif()

# The harness (simulated scenes, truth, visibility, scoring) is tested without the detector.
if(CELL_BUILD_TESTS AND TARGET cell::perception_overlay)
  cell_cc_test(NAME cell_bench_perception_harness_test
    SRCS perception_harness_test.cc perception_scenes.cc perception_score.cc
    DEPS cell::sim_core cell::perception_overlay cell::model absl::strings)
endif()
