safelane_add_test(test_closed_loop LABEL integration
  SOURCES test_mpc_closed_loop.cpp
  DEPS safelane::experiment safelane::prediction nlohmann_json::nlohmann_json)
# The plausibility rules of docs/closed-loop.md, on the base scenarios and over seeded family
# members (the family cases take about a minute each in Release; the ASan preset leaves them out).
safelane_add_test(test_plausibility LABEL integration
  SOURCES test_plausibility.cpp
  DEPS safelane::experiment safelane::prediction)
