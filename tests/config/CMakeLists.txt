iaplan_test(test_config SOURCES test_reader.cpp DEPS iaplan::config)
