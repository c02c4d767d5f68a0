safelane_add_test(test_sim LABEL unit
  SOURCES test_models.cpp test_traffic.cpp test_plant.cpp test_scenario.cpp test_observer.cpp test_dataset.cpp
    test_summaries.cpp test_strict_json.cpp
  DEPS safelane::experiment safelane::prediction safelane_nmpc_problems nlohmann_json::nlohmann_json)
target_compile_definitions(test_sim PRIVATE SAFELANE_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
safelane_add_test(test_sim_integration LABEL integration
  SOURCES test_closed_loop.cpp
  DEPS safelane::experiment)

# The configuration layer (docs/configuration.md): round trips and error messages, and an
# end-to-end rerun from a result file's recorded configuration.
safelane_add_test(test_config LABEL unit
  SOURCES test_config.cpp test_config_fields.cpp
  DEPS safelane::experiment nlohmann_json::nlohmann_json)
if(TARGET safelane_cli)
  add_test(NAME cli:config_roundtrip
    COMMAND ${CMAKE_COMMAND} -DSAFELANE=$<TARGET_FILE:safelane_cli> -DWORK_DIR=${PROJECT_BINARY_DIR}/config-roundtrip
      -P ${CMAKE_CURRENT_SOURCE_DIR}/config_roundtrip.cmake)
  set_tests_properties(cli:config_roundtrip PROPERTIES LABELS integration TIMEOUT 120)
endif()
