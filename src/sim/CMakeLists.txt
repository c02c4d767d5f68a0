# The closed loop: the ego's plant (dynamic bicycle on CVODE), the observer that turns the
# traffic into the controller's view, the controllers (IDM baseline, the MPC with its
# predictor), the oracle predictor and the episode that runs them together.
file(GLOB sim_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
safelane_add_module(sim
  SOURCES ${sim_sources}
  DEPS safelane::traffic safelane::prediction safelane::planning safelane::control
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
