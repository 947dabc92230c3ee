iaplan_test(test_pipeline SOURCES test_pipeline_policy.cpp DEPS iaplan::pipeline iaplan::uq)
iaplan_test(test_pipeline_sumo SOURCES test_pipeline_sumo.cpp DEPS iaplan::pipeline iaplan::sim LABELS sumo)
# Counterfactual branches in real SUMO: exact replay of the driven motion, and a cut-in what-if (teacher vs SUMO).
iaplan_test(test_counterfactual_sumo SOURCES test_counterfactual_sumo.cpp
  DEPS iaplan::pipeline iaplan::sim iaplan::data LABELS sumo TIMEOUT 120)
