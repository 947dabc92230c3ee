iaplan_library(uq SOURCES ellipse.cpp calibration.cpp DEPS iaplan::common PRIVATE_DEPS nlohmann_json::nlohmann_json)
