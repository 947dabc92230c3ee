iaplan_library(common SOURCES prediction.cpp files.cpp)
