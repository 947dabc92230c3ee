iaplan_test(test_common SOURCES test_statistics.cpp DEPS iaplan::common)
