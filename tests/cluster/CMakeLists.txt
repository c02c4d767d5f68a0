# scripts/slurm/ on a one-node Slurm cluster started for the test (tests/cluster/local_cluster.sh):
# a 4-task job array and its dependent merge, one task requeued at its time-limit signal and
# resumed from its journal, MPI inside an allocation; every result against a single process.
# Skips (exit 77) when Slurm or MUNGE is not installed or the daemons do not start, except
# with CI set, where scripts/install-deps.sh has installed them. RUN_SERIAL: its jobs use every
# core of the node the cluster declares.
set(_slurm_test_mpiexec "")
if(SAFELANE_WITH_MPI AND MPIEXEC_EXECUTABLE)
  set(_slurm_test_mpiexec "${MPIEXEC_EXECUTABLE}")
endif()
add_test(NAME slurm_job_array
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.sh $<TARGET_FILE:safelane_cli> ${PROJECT_SOURCE_DIR}
    ${_slurm_test_mpiexec})
set_tests_properties(slurm_job_array PROPERTIES LABELS cluster SKIP_RETURN_CODE 77 RUN_SERIAL TRUE TIMEOUT 600)
