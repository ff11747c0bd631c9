# Helpers that keep every target of the cell built the same way.
#
#   cell_cc_library(NAME <name> [CORE] SRCS ... [DEPS ...] [PUBLIC_DEPS ...])
#       library cell_<name> with alias cell::<name>. CORE marks a pure core library: it must
#       not link gRPC or protobuf (checked at configure time by cell_check_core_dependencies).
#   cell_cc_binary(NAME <binary> SRCS ... DEPS ...)        executable in build/bin
#   cell_cc_test(NAME <test> SRCS ... DEPS ... [LABELS ...]) GoogleTest executable, in ctest
#   cell_proto_library(NAME <name> PROTOS ... [DEPS ...])  one library per proto package

# The shared test data (../shared/testdata next to the repository). A clone made elsewhere
# (CI's temporary checkout) finds it next to the repository it was cloned from.
if(NOT CELL_TESTDATA_DIR)
  set(_candidates ${PROJECT_SOURCE_DIR}/../shared/testdata)
  find_package(Git QUIET)
  if(GIT_EXECUTABLE)
    execute_process(COMMAND ${GIT_EXECUTABLE} -C ${PROJECT_SOURCE_DIR} config --get remote.origin.url
                    OUTPUT_VARIABLE _origin OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_origin AND IS_DIRECTORY "${_origin}")
      list(APPEND _candidates ${_origin}/../shared/testdata)
    endif()
  endif()
  foreach(_dir IN LISTS _candidates)
    if(IS_DIRECTORY ${_dir})
      get_filename_component(CELL_TESTDATA_DIR ${_dir} REALPATH)
      break()
    endif()
  endforeach()
  if(NOT CELL_TESTDATA_DIR)
    message(WARNING "shared test data not found (tried: ${_candidates}); set CELL_TESTDATA_DIR. "
                    "The tests that read it will fail.")
    set(CELL_TESTDATA_DIR ${PROJECT_SOURCE_DIR}/../shared/testdata)
  endif()
  set(CELL_TESTDATA_DIR ${CELL_TESTDATA_DIR} CACHE PATH "shared test data (MotionBenchMaker, PCL)")
endif()

# One warnings target for project code (third-party headers are included as SYSTEM).
add_library(cell_warnings INTERFACE)
target_compile_options(cell_warnings INTERFACE -Wall -Wextra -Werror)

set_property(GLOBAL PROPERTY CELL_CORE_TARGETS "")

function(cell_cc_library)
  cmake_parse_arguments(A "CORE;INTERFACE" "NAME" "SRCS;DEPS;PUBLIC_DEPS" ${ARGN})
  set(target cell_${A_NAME})
  if(A_INTERFACE)
    add_library(${target} INTERFACE)
    target_link_libraries(${target} INTERFACE ${A_PUBLIC_DEPS} ${A_DEPS})
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR})
  else()
    add_library(${target} STATIC ${A_SRCS})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} PUBLIC ${A_PUBLIC_DEPS} PRIVATE ${A_DEPS} cell_warnings)
  endif()
  add_library(cell::${A_NAME} ALIAS ${target})
  if(A_CORE)
    set_property(GLOBAL APPEND PROPERTY CELL_CORE_TARGETS ${target})
  endif()
endfunction()

function(cell_cc_binary)
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} cell_warnings)
endfunction()

function(cell_cc_test)
  cmake_parse_arguments(A "" "NAME" "SRCS;DEPS;LABELS" ${ARGN})
  add_executable(${A_NAME} ${A_SRCS})
  target_link_libraries(${A_NAME} PRIVATE ${A_DEPS} GTest::gtest GTest::gmock GTest::gtest_main
                                          cell_warnings)
  set_target_properties(${A_NAME} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  if(NOT A_LABELS)
    set(A_LABELS unit)
  endif()
  add_test(NAME ${A_NAME} COMMAND ${A_NAME})
  set_tests_properties(${A_NAME} PROPERTIES LABELS "${A_LABELS}" TIMEOUT 300
                       ENVIRONMENT
                       "CELL_SOURCE_DIR=${PROJECT_SOURCE_DIR};CELL_TESTDATA_DIR=${CELL_TESTDATA_DIR}")
endfunction()

# One library per proto package. Generated code lives in the build tree only.
function(cell_proto_library)
  cmake_parse_arguments(A "" "NAME" "PROTOS;DEPS" ${ARGN})
  set(target cell_${A_NAME})
  add_library(${target} STATIC ${A_PROTOS})
  set(out ${CMAKE_BINARY_DIR}/gen)
  file(MAKE_DIRECTORY ${out})
  protobuf_generate(TARGET ${target} LANGUAGE cpp IMPORT_DIRS ${PROJECT_SOURCE_DIR}/protos
                    PROTOC_OUT_DIR ${out})
  protobuf_generate(TARGET ${target} LANGUAGE grpc GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
                    PLUGIN "protoc-gen-grpc=${CELL_GRPC_CPP_PLUGIN}"
                    IMPORT_DIRS ${PROJECT_SOURCE_DIR}/protos PROTOC_OUT_DIR ${out})
  target_include_directories(${target} SYSTEM PUBLIC ${out})
  target_link_libraries(${target} PUBLIC protobuf::libprotobuf gRPC::grpc++ ${A_DEPS})
  add_library(cell::${A_NAME} ALIAS ${target})
endfunction()

# Walks the link graph of every CORE library and stops the configure step if gRPC or
# protobuf is reachable from it (style.md: the core never includes gRPC or protobuf).
function(_cell_collect_links target out_var)
  set(seen ${${out_var}})
  if(NOT TARGET ${target})
    list(APPEND seen ${target})
    set(${out_var} ${seen} PARENT_SCOPE)
    return()
  endif()
  get_target_property(real ${target} ALIASED_TARGET)
  if(real)
    set(target ${real})
  endif()
  if(target IN_LIST seen)
    return()
  endif()
  list(APPEND seen ${target})
  set(links "")
  get_target_property(type ${target} TYPE)
  if(NOT type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(l ${target} LINK_LIBRARIES)
    if(l)
      list(APPEND links ${l})
    endif()
  endif()
  get_target_property(il ${target} INTERFACE_LINK_LIBRARIES)
  if(il)
    list(APPEND links ${il})
  endif()
  foreach(dep IN LISTS links)
    string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" dep "${dep}")
    if(dep MATCHES "^\\$<")
      continue()
    endif()
    _cell_collect_links(${dep} seen)
  endforeach()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()

function(cell_check_core_dependencies)
  get_property(cores GLOBAL PROPERTY CELL_CORE_TARGETS)
  foreach(core IN LISTS cores)
    set(reach "")
    _cell_collect_links(${core} reach)
    foreach(dep IN LISTS reach)
      string(TOLOWER "${dep}" low)
      if(low MATCHES "grpc|protobuf|_proto$|cell_.*_grpc")
        message(FATAL_ERROR "core library ${core} links ${dep}: a core must not depend on gRPC "
                            "or protobuf (style.md). Move that code to the grpc/ adapter.")
      endif()
    endforeach()
  endforeach()
  list(LENGTH cores n)
  message(STATUS "core dependency check: ${n} core libraries free of gRPC and protobuf")
endfunction()
