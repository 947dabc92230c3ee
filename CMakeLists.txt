cmake_minimum_required(VERSION 3.20)
project(iaplan VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(IAPLAN_BUILD_TESTS "Build the test suite" ON)
option(IAPLAN_BUILD_BENCH "Build the iaplan_bench benchmark binary" ON)
# OFF: the stages that do not link libtorch and their tests only (no predict/, no CLI, no benchmarks) — the
# sanitizer build of scripts/check_sanitizers.sh.
option(IAPLAN_WITH_TORCH "Build the predictor stage (libtorch), the CLI and the benchmarks" ON)
# The libFuzzer harnesses of tests/fuzz (clang only; scripts/run_fuzzers.sh), excluded from `all`.
option(IAPLAN_BUILD_FUZZERS "Build the libFuzzer harnesses (target iaplan_fuzzers)" OFF)
option(IAPLAN_TEST_PER_EXECUTABLE "One CTest entry per test executable instead of one per test case" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(IaplanDependencies)
include(IaplanHelpers)

# One library per pipeline stage (STYLE.md). A stage is added when its directory exists, so the layout
# grows one issue at a time without editing this list.
set(IAPLAN_STAGES common config vehicle uq plan control predict sim data runs pipeline experiment)
if(NOT IAPLAN_WITH_TORCH)
  list(REMOVE_ITEM IAPLAN_STAGES predict pipeline experiment)
  set(IAPLAN_BUILD_BENCH OFF)
endif()
foreach(stage IN LISTS IAPLAN_STAGES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/${stage}/CMakeLists.txt")
    add_subdirectory(src/${stage})
  endif()
endforeach()
if(IAPLAN_WITH_TORCH)
  add_subdirectory(src/app)
endif()

if(IAPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IAPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(IAPLAN_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
