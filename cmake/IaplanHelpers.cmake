# iaplan_library(<stage> SOURCES ... DEPS ...): the library target iaplan_<stage> with public headers in
# include/iaplan/<stage>/ and an alias iaplan::<stage>.
function(iaplan_library stage)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(iaplan_${stage} STATIC ${ARG_SOURCES})
  add_library(iaplan::${stage} ALIAS iaplan_${stage})
  target_include_directories(iaplan_${stage} PUBLIC ${PROJECT_SOURCE_DIR}/include
                                             PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(iaplan_${stage} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  target_compile_options(iaplan_${stage} PRIVATE -Wall -Wextra -Wpedantic)
  set_target_properties(iaplan_${stage} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endfunction()

# iaplan_test(<name> SOURCES ... DEPS ... [LABELS ...]): a GoogleTest executable registered with CTest.
# Tests get IAPLAN_SOURCE_DIR, IAPLAN_BINARY (the CLI) and IAPLAN_SCENARIO_DIR as compile definitions.
function(iaplan_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    IAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    IAPLAN_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/sumo_scenarios"
    IAPLAN_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
  if(TARGET iaplan)  # absent without torch (IAPLAN_WITH_TORCH=OFF): tests of the CLI are not built then
    target_compile_definitions(${name} PRIVATE IAPLAN_BINARY="$<TARGET_FILE:iaplan>")
    add_dependencies(${name} iaplan)
  endif()
  include(GoogleTest)
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  if(IAPLAN_TEST_PER_EXECUTABLE)
    # One CTest entry per executable: one process start each, not one per test case (the sanitizer build,
    # where a process start costs ASan's shadow memory set-up), and no discovery run at build time.
    add_test(NAME ${name} COMMAND ${name})
    set_tests_properties(${name} PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT} LABELS "${ARG_LABELS}")
  endif()
endfunction()
