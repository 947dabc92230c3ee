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

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(IaplanDependencies)
include(IaplanHelpers)

# One library per pipeline stage (STYLE.md). A stage is added when its directory exists, so the layout
# grows one issue at a time without editing this list.
set(IAPLAN_STAGES common config vehicle uq plan control predict sim data pipeline)
foreach(stage IN LISTS IAPLAN_STAGES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/src/${stage}/CMakeLists.txt")
    add_subdirectory(src/${stage})
  endif()
endforeach()
add_subdirectory(src/app)

if(IAPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(IAPLAN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
