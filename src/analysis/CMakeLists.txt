# Planned lane changes against real drivers (docs/lane-change-analysis.md): detection of human
# lane changes in NGSIM tracks, their re-planning and closed-loop tracking, gap sweeps.
file(GLOB analysis_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
safelane_add_module(analysis
  SOURCES ${analysis_sources}
  DEPS safelane::prediction safelane::planning safelane::control safelane::sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
