iaplan_library(plan
  SOURCES trajectory.cpp topsis.cpp constant_velocity_predictor.cpp planner.cpp braking.cpp candidate.cpp evaluation.cpp
  DEPS iaplan::common iaplan::vehicle iaplan::uq
  PRIVATE_DEPS iaplan::config)
