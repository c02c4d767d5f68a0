# The worked example of docs/extending.md ("a new vehicle model").
safelane_add_example(custom_vehicle_model SOURCES custom_vehicle_model.cpp DEPS safelane::dynamics)
