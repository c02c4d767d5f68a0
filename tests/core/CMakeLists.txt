safelane_add_test(test_core LABEL unit
  SOURCES test_highway.cpp test_trajectory.cpp test_validation.cpp test_statistics.cpp test_provenance.cpp test_checksum.cpp
  DEPS safelane::core nlohmann_json::nlohmann_json)
