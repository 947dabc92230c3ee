iaplan_test(test_data SOURCES test_episode_csv.cpp test_run_inputs.cpp DEPS iaplan::data)
iaplan_test(test_ngsim SOURCES test_ngsim.cpp DEPS iaplan::data)
