safelane_add_test(test_dynamics LABEL unit
  SOURCES test_models.cpp test_jacobians.cpp test_integrators.cpp test_parameters.cpp test_rk4_stability.cpp
  DEPS safelane::dynamics)
if(TARGET safelane_cli)
  add_test(NAME cli:plant_config
    COMMAND ${CMAKE_COMMAND} -DSAFELANE=$<TARGET_FILE:safelane_cli> -DWORK_DIR=${PROJECT_BINARY_DIR}/plant-config
      -P ${CMAKE_CURRENT_SOURCE_DIR}/plant_config.cmake)
  set_tests_properties(cli:plant_config PROPERTIES LABELS integration TIMEOUT 120)
endif()
