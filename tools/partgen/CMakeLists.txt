# cell-partgen: procedural part types of the part library (sim/assets/parts). Pure core.
cell_cc_library(NAME partgen CORE
  SRCS polygon.cc prism_mesh.cc bracket.cc flange.cc grasp_check.cc part_writer.cc
  PUBLIC_DEPS cell::model Eigen3::Eigen absl::status absl::statusor absl::strings)
cell_cc_binary(NAME cell-partgen SRCS main.cc DEPS cell::partgen CLI11::CLI11)

if(CELL_BUILD_TESTS)
  cell_cc_test(NAME partgen_test SRCS test/partgen_test.cc DEPS cell::partgen)
  # The committed sim/assets/parts are exactly what the generator writes.
  add_test(NAME partgen_reproducible_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/reproducible_test.sh
            $<TARGET_FILE:cell-partgen> ${PROJECT_SOURCE_DIR}/sim/assets/parts)
  set_tests_properties(partgen_reproducible_test PROPERTIES LABELS unit TIMEOUT 300)
endif()
