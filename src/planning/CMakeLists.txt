file(GLOB planning_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
safelane_add_module(planning
  SOURCES ${planning_sources}
  DEPS safelane::safety safelane::prediction
  PRIVATE_DEPS ${SAFELANE_NLOPT_TARGET} nlohmann_json::nlohmann_json)
