iaplan_library(sim
  SOURCES frame.cpp sim_config.cpp scripted_policy.cpp sumo_session.cpp road_network.cpp encounter.cpp
          sumo_world.cpp observers.cpp metrics.cpp scenario_control.cpp observation.cpp episode.cpp
  DEPS iaplan::common iaplan::config iaplan::vehicle
  PRIVATE_DEPS SUMO::libsumocpp)
