iaplan_test(test_control SOURCES test_mpc.cpp test_weight_search.cpp DEPS iaplan::control iaplan::plan iaplan::config)
iaplan_test(test_tune_mpc_cli SOURCES test_tune_mpc_cli.cpp DEPS)
iaplan_test(test_closed_loop SOURCES test_closed_loop.cpp DEPS iaplan::control iaplan::plan)
