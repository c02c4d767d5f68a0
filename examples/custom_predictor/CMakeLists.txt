# The worked example of docs/extending.md ("a new predictor"); the smoke run drives 5 s.
safelane_add_example(custom_predictor SOURCES custom_predictor.cpp DEPS safelane::experiment ARGS 5)
