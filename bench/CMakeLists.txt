# One benchmark binary, iaplan_bench; each stage contributes bm_<stage>*.cpp files. Benchmark names start
# with the stage (BM_CoSim..., BM_Mpc..., BM_Planner..., BM_Predictor..., BM_ClosedLoop...).
file(GLOB IAPLAN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bm_*.cpp)
if(NOT IAPLAN_BENCH_SOURCES)
  return()
endif()
add_executable(iaplan_bench ${IAPLAN_BENCH_SOURCES})
target_include_directories(iaplan_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
set(IAPLAN_BENCH_DEPS)
foreach(stage IN LISTS IAPLAN_STAGES)
  if(TARGET iaplan_${stage})
    list(APPEND IAPLAN_BENCH_DEPS iaplan::${stage})
  endif()
endforeach()
target_link_libraries(iaplan_bench PRIVATE ${IAPLAN_BENCH_DEPS} benchmark::benchmark benchmark::benchmark_main)
target_compile_definitions(iaplan_bench PRIVATE
  IAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}" IAPLAN_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/sumo_scenarios")
