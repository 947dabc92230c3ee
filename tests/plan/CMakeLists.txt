iaplan_test(test_plan SOURCES test_trajectory.cpp test_topsis.cpp test_planner.cpp DEPS iaplan::plan iaplan::config)
