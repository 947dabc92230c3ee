iaplan_test(test_pipeline SOURCES test_pipeline_policy.cpp DEPS iaplan::pipeline iaplan::uq)
iaplan_test(test_pipeline_sumo SOURCES test_pipeline_sumo.cpp DEPS iaplan::pipeline iaplan::sim LABELS sumo)
