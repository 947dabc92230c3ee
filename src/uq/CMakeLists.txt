iaplan_library(uq SOURCES ellipse.cpp DEPS iaplan::common)
