iaplan_test(test_cli SOURCES test_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json LABELS sumo)
