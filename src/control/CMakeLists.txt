file(GLOB control_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM control_sources ${CMAKE_CURRENT_SOURCE_DIR}/nmpc_problems.cpp)
# Ipopt stays private: its headers are only included by src/control/*.
safelane_add_module(control
  SOURCES ${control_sources}
  DEPS safelane::planning
  PRIVATE_DEPS PkgConfig::IPOPT)

# The NMPC benchmark's problems (docs/NMPC benchmark, `safelane benchmark nmpc`) and their
# closed-loop runner: fixtures of the benchmark, its tests and the mpc_solve example, not part
# of the installed library.
add_library(safelane_nmpc_problems STATIC nmpc_problems.cpp)
set_target_properties(safelane_nmpc_problems PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(safelane_nmpc_problems PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(safelane_nmpc_problems PUBLIC safelane::control
  PRIVATE safelane_warnings safelane_build_flags)
