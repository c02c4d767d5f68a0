safelane_add_test(test_analysis LABEL unit
  SOURCES test_detection.cpp test_comparison.cpp test_gap_sweep.cpp test_lane_change_report.cpp
    test_training_data.cpp test_learned_planner_comparison.cpp
  DEPS safelane::analysis)

# Runs `safelane analyze lane-changes` on the first tracks of the NGSIM subset
# ($SAFELANE_SHARED_DATA/ngsim-us101-subset, which .ci/run sets) and checks the result file.
if(TARGET safelane_cli)
  set(analysis_cli $<TARGET_FILE:safelane_cli>)
else()
  set(analysis_cli ${PROJECT_BINARY_DIR}/bin/safelane)
endif()
safelane_add_test(test_analysis_ngsim LABEL integration
  SOURCES test_ngsim_cli.cpp
  DEPS safelane::core nlohmann_json::nlohmann_json)
target_compile_definitions(test_analysis_ngsim PRIVATE SAFELANE_ANALYSIS_CLI="${analysis_cli}")
