safelane_add_test(test_core LABEL unit
  SOURCES test_highway.cpp test_trajectory.cpp test_validation.cpp test_statistics.cpp
  DEPS safelane::core)
