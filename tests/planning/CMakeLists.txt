safelane_add_test(test_planning LABEL unit
  SOURCES test_path.cpp test_reference.cpp test_planner.cpp test_following.cpp
    test_lstm_planner.cpp test_learned_plan_correction.cpp
  DEPS safelane::planning)
