iaplan_test(test_vehicle SOURCES test_bicycle.cpp DEPS iaplan::vehicle)
