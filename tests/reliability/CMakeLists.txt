# Reliability (docs/reliability.md): bad input at every entry point of the real safelane
# program, and faults forced during closed-loop runs. Integration: they run the program and
# short closed loops (each test case a few seconds at most).
safelane_add_test(test_reliability LABEL integration
  SOURCES test_bad_input.cpp test_faults.cpp
  DEPS safelane::experiment nlohmann_json::nlohmann_json)
target_compile_definitions(test_reliability PRIVATE SAFELANE_CLI_PATH="$<TARGET_FILE:safelane_cli>"
  SAFELANE_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_reliability safelane_cli)
