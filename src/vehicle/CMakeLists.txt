iaplan_library(vehicle SOURCES bicycle.cpp DEPS Eigen3::Eigen iaplan::config)
