iaplan_library(common SOURCES prediction.cpp files.cpp road.cpp reference_line.cpp box.cpp json_read.cpp statistics.cpp DEPS nlohmann_json::nlohmann_json)
