# The smoke run drives only the first 6 s of the scenario (the full run is `example_closed_loop_variants`
# without arguments, about a minute).
safelane_add_example(closed_loop_variants SOURCES closed_loop_variants.cpp DEPS safelane::experiment ARGS 6)
