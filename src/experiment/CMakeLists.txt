# Experiments over the closed loop: the comparison of MPC variants on one episode and its
# metrics, Monte-Carlo sweeps (journal, resume, shards, merge, worker processes, MPI), the
# traffic data-set generator and the configuration files.
file(GLOB experiment_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
safelane_add_module(experiment
  SOURCES ${experiment_sources}
  DEPS safelane::sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
if(SAFELANE_WITH_MPI)
  target_link_libraries(safelane_experiment PRIVATE MPI::MPI_CXX)
  target_compile_definitions(safelane_experiment PRIVATE SAFELANE_WITH_MPI=1)
endif()
