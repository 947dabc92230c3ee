iaplan_library(config SOURCES reader.cpp DEPS iaplan::common PRIVATE_DEPS yaml-cpp::yaml-cpp)
