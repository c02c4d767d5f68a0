# Unit: the NLP and its derivatives without Ipopt. Integration: everything that runs Ipopt
# (closed loops, the reference problem, Ipopt's derivative checker), kept out of the ASan
# unit run because MUMPS' Fortran runtime is not ours to instrument.
safelane_add_test(test_control LABEL unit
  SOURCES test_mpc_derivatives.cpp
  DEPS safelane::control safelane_nmpc_problems)
safelane_add_test(test_ipopt_clock LABEL integration
  SOURCES test_ipopt_clock.cpp
  DEPS safelane::control safelane_nmpc_problems)
safelane_add_test(test_control_ipopt LABEL integration
  SOURCES test_mpc_ipopt.cpp test_mpc_real_time.cpp
  DEPS safelane::control safelane_nmpc_problems PkgConfig::IPOPT)

# `safelane benchmark nmpc` runs and writes its JSON (a few solves only: a smoke test).
if(TARGET safelane_cli)
  add_test(NAME cli:benchmark_nmpc
    COMMAND safelane_cli benchmark nmpc --steps 3 --cold-repeats 2 --quiet --json ${PROJECT_BINARY_DIR}/nmpc-smoke.json
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(cli:benchmark_nmpc PROPERTIES LABELS integration TIMEOUT 300)
  # Its figures are the problem's, not the machine's: no wall-clock limit unless asked for.
  add_test(NAME cli:benchmark_nmpc_wall_clock
    COMMAND ${CMAKE_COMMAND} -DSAFELANE=$<TARGET_FILE:safelane_cli> -DWORK_DIR=${PROJECT_BINARY_DIR}/nmpc-wall-clock
            -P ${CMAKE_CURRENT_SOURCE_DIR}/nmpc_wall_clock.cmake)
  set_tests_properties(cli:benchmark_nmpc_wall_clock PROPERTIES LABELS integration TIMEOUT 300)
  # The real-time example configuration (docs/mpc.md, "Real-time mode") is one the closed loop accepts.
  add_test(NAME cli:real_time_example_config
    COMMAND safelane_cli config --check ${PROJECT_SOURCE_DIR}/examples/configs/real-time.json)
  set_tests_properties(cli:real_time_example_config PROPERTIES LABELS unit TIMEOUT 60)
endif()
