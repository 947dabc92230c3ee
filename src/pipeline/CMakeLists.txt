# The closed-loop AV policy: predictors + planner + MPC behind sim's AvPolicy interface. Links predict
# (torch), never SUMO.
iaplan_library(pipeline
  SOURCES pipeline_config.cpp pipeline_policy.cpp predictors.cpp calibration_data.cpp counterfactual.cpp
  DEPS iaplan::common iaplan::plan iaplan::control iaplan::uq iaplan::predict iaplan::sim iaplan::data
  PRIVATE_DEPS iaplan::config nlohmann_json::nlohmann_json)
