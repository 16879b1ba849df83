cmake_minimum_required(VERSION 3.25)
project(vantage VERSION 0.1.0 LANGUAGES C CXX)

# Autonomous 3D object modelling with a 6-DOF eye-in-hand range scanner:
# a distributed pipeline of services over Fast DDS. See README.md and docs/.

set(CMAKE_CXX_STANDARD 23)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VANTAGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VANTAGE_BUILD_TESTS "Build the tests" ON)
option(VANTAGE_BUILD_BENCHMARKS "Build the benchmarks" ON)
# The libFuzzer targets of tests/fuzz (clang only; deploy/fuzz.sh configures such a build). Without
# it the same targets' entry functions still replay their corpus and regressions (ctest label fuzz).
option(VANTAGE_FUZZ "Build the libFuzzer targets (tests/fuzz) with ASan and UBSan" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(VantageWarnings)
include(VantageDependencies)
include(VantageRequire)
include(VantageIdl)

# Every executable lands in <build>/bin, so the launcher and the tests find each other.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Where the runtime finds config/ and data when run from the build tree.
set(VANTAGE_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

if(VANTAGE_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
endif()

add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(deploy)
if(VANTAGE_BUILD_TESTS)
  add_subdirectory(tests)
endif()
