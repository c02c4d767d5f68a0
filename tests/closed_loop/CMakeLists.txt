safelane_add_test(test_closed_loop LABEL integration
  SOURCES test_mpc_closed_loop.cpp
  DEPS safelane::experiment safelane::prediction nlohmann_json::nlohmann_json)
# The plausibility rules of docs/closed-loop.md, on the base scenarios and over seeded family
# members (the family cases take about a minute each in Release; the ASan preset leaves them out).
safelane_add_test(test_plausibility LABEL integration
  SOURCES test_plausibility.cpp
  DEPS safelane::experiment safelane::prediction)
# The registry of variants: specs (NAME, NAME=MODEL_FILE), predictors registered by code, the
# refusals, a model file beside the built-in network of the same file, a registered predictor
# in a sweep, and the public metric phase; simulate through the CLI.
safelane_add_test(test_variants LABEL integration
  SOURCES test_variants.cpp
  DEPS safelane::experiment safelane::prediction nlohmann_json::nlohmann_json)
add_dependencies(test_variants safelane_cli)
target_compile_definitions(test_variants PRIVATE SAFELANE_CLI="$<TARGET_FILE:safelane_cli>")
