iaplan_test(test_cli SOURCES test_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json LABELS sumo)
iaplan_test(test_config_files SOURCES test_config_files.cpp ${PROJECT_SOURCE_DIR}/src/app/app_config.cpp
  DEPS iaplan::sim iaplan::plan iaplan::control iaplan::predict)
iaplan_test(test_cli_errors SOURCES test_cli_errors.cpp DEPS iaplan::common)
iaplan_test(test_bad_input SOURCES test_bad_input.cpp DEPS iaplan::data nlohmann_json::nlohmann_json LABELS sumo)
