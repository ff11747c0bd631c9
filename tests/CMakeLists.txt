# Tests that need more than one process, real peers or the whole tree. Unit tests live next to
# the code they test (services/*/core/test, services/common/*/test).
set(bin ${CMAKE_BINARY_DIR}/bin)
set(root ${PROJECT_SOURCE_DIR})

function(cell_script_test name)
  cmake_parse_arguments(A "SERIAL" "" "COMMAND;LABELS" ${ARGN})
  add_test(NAME ${name} COMMAND ${A_COMMAND})
  set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}" TIMEOUT 600
                       ENVIRONMENT "CELL_SOURCE_DIR=${root};CELL_BIN_DIR=${bin};CELL_TESTDATA_DIR=${CELL_TESTDATA_DIR}")
  if(A_SERIAL)
    set_tests_properties(${name} PROPERTIES RUN_SERIAL TRUE)
  endif()
endfunction()

cell_script_test(config_errors_test LABELS integration
  COMMAND bash ${root}/tests/integration/config_errors_test.sh ${root} ${bin})
cell_script_test(all_services_reflection_test LABELS integration
  COMMAND node ${root}/tests/integration/node/all_services_test.js
          --bin-dir ${bin} --config-dir ${root}/config)
cell_script_test(launcher_test LABELS integration SERIAL
  COMMAND bash ${root}/tests/integration/launcher_test.sh ${root} ${CMAKE_BINARY_DIR})
cell_script_test(compose_config_test LABELS integration
  COMMAND bash ${root}/tests/integration/compose_test.sh ${root})
cell_script_test(format_test LABELS unit
  COMMAND bash ${root}/tests/format_test.sh ${root})
cell_script_test(core_dependency_check_test LABELS unit
  COMMAND bash ${root}/tests/cmake/core_check_test.sh ${root})
cell_script_test(motion_bench_test LABELS integration
  COMMAND bash ${root}/tests/integration/motion_bench_test.sh ${root} ${bin})
cell_script_test(perception_bench_test LABELS integration
  COMMAND bash ${root}/tests/integration/perception_bench_test.sh ${root} ${bin})
cell_script_test(grasp_bench_test LABELS integration
  COMMAND bash ${root}/tests/integration/grasp_bench_test.sh ${root} ${bin})
cell_script_test(cellctl_detect_test LABELS integration
  COMMAND bash ${root}/tests/integration/cellctl_detect_test.sh ${root} ${bin})
cell_script_test(cellctl_supervisor_test LABELS integration
  COMMAND bash ${root}/tests/integration/cellctl_supervisor_test.sh ${root} ${bin})
cell_script_test(pose_bench_test LABELS integration
  COMMAND bash ${root}/tests/integration/pose_bench_test.sh ${root} ${bin})
