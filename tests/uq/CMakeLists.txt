iaplan_test(test_uq SOURCES test_ellipse.cpp test_calibration.cpp DEPS iaplan::uq)
