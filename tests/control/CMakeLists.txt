iaplan_test(test_control SOURCES test_mpc.cpp DEPS iaplan::control iaplan::config)
