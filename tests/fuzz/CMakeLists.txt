# libFuzzer harnesses (scripts/run_fuzzers.sh builds and runs them). Each parses one input class from memory
# through the same entry point the file readers use; any exception other than iaplan::InputError, any
# sanitizer report, a malloc above libFuzzer's -malloc_limit_mb and a time-out are crashes.
# The harnesses are not part of `all`: build the target iaplan_fuzzers.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IAPLAN_BUILD_FUZZERS needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++-14")
endif()

add_custom_target(iaplan_fuzzers)

# iaplan_fuzzer(<name> SOURCES ... DEPS ...): tests/fuzz/<name>.cpp linked with -fsanitize=fuzzer.
function(iaplan_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} EXCLUDE_FROM_ALL ${name}.cpp ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(iaplan_fuzzers ${name})
endfunction()

# The predictor's torch-free sources the harnesses need, compiled once (the predict library is not built here).
add_library(fuzz_predict_sources OBJECT EXCLUDE_FROM_ALL ${PROJECT_SOURCE_DIR}/src/predict/config.cpp
                                                         ${PROJECT_SOURCE_DIR}/src/predict/dataset.cpp)
target_include_directories(fuzz_predict_sources PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(fuzz_predict_sources PRIVATE nlohmann_json::nlohmann_json)

# The application's config loader: every section of every stage. Its sources outside the libraries linked
# here are compiled in, so the harness needs neither libsumo (sim/) nor libtorch (predict/).
iaplan_fuzzer(fuzz_config
  SOURCES ${PROJECT_SOURCE_DIR}/src/experiment/app_config.cpp
          ${PROJECT_SOURCE_DIR}/src/experiment/experiment_config.cpp
          ${PROJECT_SOURCE_DIR}/src/pipeline/pipeline_config.cpp ${PROJECT_SOURCE_DIR}/src/sim/sim_config.cpp
          $<TARGET_OBJECTS:fuzz_predict_sources>
  DEPS iaplan::config iaplan::vehicle iaplan::plan iaplan::control iaplan::data)
iaplan_fuzzer(fuzz_ngsim DEPS iaplan::data)
iaplan_fuzzer(fuzz_episode_log DEPS iaplan::data)
iaplan_fuzzer(fuzz_run_files DEPS iaplan::data)
iaplan_fuzzer(fuzz_dataset SOURCES $<TARGET_OBJECTS:fuzz_predict_sources> DEPS iaplan::config iaplan::data)
# The model file loader: our zip container check, then libtorch's archive reader, then the architecture
# and weight checks. model.cpp is the one source here that includes torch.
iaplan_fuzzer(fuzz_model_file
  SOURCES ${PROJECT_SOURCE_DIR}/src/predict/model.cpp ${PROJECT_SOURCE_DIR}/src/predict/model_archive.cpp
          $<TARGET_OBJECTS:fuzz_predict_sources>
  DEPS iaplan::config iaplan::data ${TORCH_LIBRARIES} ZLIB::ZLIB ${CMAKE_DL_LIBS})
