# Sweep bookkeeping (shards, journal, merge, aggregation): unit tests of the library part.
safelane_add_test(test_scale LABEL unit
  SOURCES test_sweep.cpp
  DEPS safelane::experiment nlohmann_json::nlohmann_json)

# Sweeps end to end with short episodes, from the library (test_monte_carlo.cpp) and through the
# CLI: determinism across runs and --jobs, resume after an interruption, shards + merge, MPI with
# 2 ranks (when built with SAFELANE_WITH_MPI); and training resumed from a checkpoint (needs
# $SAFELANE_SHARED_DATA).
safelane_add_test(test_scale_cli LABEL integration
  SOURCES test_monte_carlo.cpp test_scale_cli.cpp test_train_resume.cpp test_evaluate_shards.cpp
  DEPS safelane::experiment safelane::prediction nlohmann_json::nlohmann_json)
add_dependencies(test_scale_cli safelane_cli)
target_compile_definitions(test_scale_cli PRIVATE SAFELANE_CLI="$<TARGET_FILE:safelane_cli>")
if(SAFELANE_WITH_MPI AND MPIEXEC_EXECUTABLE)
  target_compile_definitions(test_scale_cli PRIVATE SAFELANE_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()
