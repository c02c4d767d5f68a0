# Traffic: IDM car following, MOBIL lane changes, drivers and their distributions, the traffic
# world that moves them, and the scenarios (and randomised families) that place them.
file(GLOB traffic_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)

# Embed scenarios/*.json as the built-in scenarios, so the files and the defaults never differ.
set(traffic_scenario_dir ${PROJECT_SOURCE_DIR}/scenarios)
file(READ ${traffic_scenario_dir}/lane-change.json SAFELANE_LANE_CHANGE_JSON)
file(READ ${traffic_scenario_dir}/emergency-braking.json SAFELANE_EMERGENCY_BRAKING_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${traffic_scenario_dir}/lane-change.json ${traffic_scenario_dir}/emergency-braking.json)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_scenarios.inc
  CONTENT "// Generated from scenarios/*.json by src/traffic/CMakeLists.txt: do not edit.\nconst char* const kLaneChangeJson = R\"SAFELANE_JSON(@SAFELANE_LANE_CHANGE_JSON@)SAFELANE_JSON\";\nconst char* const kEmergencyBrakingJson = R\"SAFELANE_JSON(@SAFELANE_EMERGENCY_BRAKING_JSON@)SAFELANE_JSON\";\n"
  @ONLY)

# The collision test of two footprints is the safety module's (one touching rule for the
# simulation and the metrics); nlohmann/json reads the scenario files.
safelane_add_module(traffic
  SOURCES ${traffic_sources}
  DEPS safelane::dynamics safelane::safety
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
target_include_directories(safelane_traffic PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
