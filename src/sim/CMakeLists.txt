iaplan_library(sim
  SOURCES frame.cpp sim_config.cpp scripted_policy.cpp episode.cpp sumo_session.cpp
  DEPS iaplan::common iaplan::config iaplan::vehicle
  PRIVATE_DEPS SUMO::libsumocpp)
