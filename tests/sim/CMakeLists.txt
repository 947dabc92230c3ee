iaplan_test(test_sim_frame SOURCES test_frame.cpp DEPS iaplan::sim)
iaplan_test(test_sim_cosim SOURCES test_cosim.cpp DEPS iaplan::sim iaplan::config iaplan::data LABELS sumo)
iaplan_test(test_sim_encounters SOURCES test_encounters.cpp DEPS iaplan::sim LABELS sumo)
