iaplan_test(test_pipeline SOURCES test_pipeline_policy.cpp DEPS iaplan::pipeline iaplan::uq)
# The closed loop with the shipped configuration, loaded by the application's own config loader.
iaplan_test(test_pipeline_sumo SOURCES test_pipeline_sumo.cpp
  DEPS iaplan::experiment iaplan::pipeline iaplan::sim iaplan::control iaplan::predict nlohmann_json::nlohmann_json
  LABELS sumo)
# Counterfactual branches in real SUMO: exact replay of the driven motion, and a cut-in what-if (teacher vs SUMO).
iaplan_test(test_counterfactual_sumo SOURCES test_counterfactual_sumo.cpp
  DEPS iaplan::pipeline iaplan::sim iaplan::data LABELS sumo TIMEOUT 120)
