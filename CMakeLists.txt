# Robot cell: seven gRPC services for a humanoid machine-tending cell (see README.md).
cmake_minimum_required(VERSION 3.25)

# ccache when present and Release by default, set before project(). tools/cell configures with
# Ninja when it is installed (a generator cannot be chosen from inside CMakeLists.txt).
find_program(CELL_CCACHE ccache)
if(CELL_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CELL_CCACHE} CACHE STRING "compiler launcher")
  set(CMAKE_C_COMPILER_LAUNCHER ${CELL_CCACHE} CACHE STRING "compiler launcher")
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

project(robot_cell VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)

option(CELL_BUILD_TESTS "Build the tests" ON)

include(CellDependencies)
include(CellHelpers)

enable_testing()

add_subdirectory(protos)
add_subdirectory(services)
add_subdirectory(sim)
add_subdirectory(tools)
if(CELL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

cell_check_core_dependencies()
