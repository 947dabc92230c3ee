# The closed-loop AV policy: predictors + planner + MPC behind sim's AvPolicy interface. Links predict
# (torch), never SUMO.
iaplan_library(pipeline
  SOURCES pipeline_policy.cpp predictors.cpp
  DEPS iaplan::common iaplan::plan iaplan::control iaplan::uq iaplan::predict iaplan::sim
  PRIVATE_DEPS iaplan::config)
