iaplan_test(test_data SOURCES test_episode_csv.cpp DEPS iaplan::data)
