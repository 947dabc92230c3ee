iaplan_test(test_uq SOURCES test_ellipse.cpp DEPS iaplan::uq)
