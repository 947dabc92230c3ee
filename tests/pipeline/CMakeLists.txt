iaplan_test(test_pipeline SOURCES test_pipeline_policy.cpp DEPS iaplan::pipeline iaplan::uq)
