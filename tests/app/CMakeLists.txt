iaplan_test(test_cli SOURCES test_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json LABELS sumo)
iaplan_test(test_config_files SOURCES test_config_files.cpp ${PROJECT_SOURCE_DIR}/src/app/app_config.cpp
  ${PROJECT_SOURCE_DIR}/src/app/experiment_config.cpp
  DEPS iaplan::sim iaplan::plan iaplan::control iaplan::predict iaplan::pipeline)
iaplan_test(test_experiment_cli SOURCES test_experiment_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json
  LABELS sumo TIMEOUT 600)
