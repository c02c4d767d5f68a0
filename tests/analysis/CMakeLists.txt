safelane_add_test(test_analysis LABEL unit
  SOURCES test_detection.cpp test_comparison.cpp test_gap_sweep.cpp test_report.cpp
  DEPS safelane::analysis)
