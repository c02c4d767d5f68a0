# examples/python/torch_lstm.py: a PyTorch LSTM trained on the toolkit's NGSIM windows, converted
# to a model file and run as a closed-loop variant. A smoke test that skips (exit code 77)
# without PyTorch (python3-torch is optional) or without $SAFELANE_SHARED_DATA.
if(SAFELANE_BUILD_TESTS)
  add_test(NAME example:torch_lstm
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/torch_lstm.py --cli $<TARGET_FILE:safelane_cli>
      --bench ${PROJECT_BINARY_DIR}/bin/bench_model_windows
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(example:torch_lstm PROPERTIES LABELS "example;integration" TIMEOUT 600 SKIP_RETURN_CODE 77
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# The Python examples (docs/python.md): run as smoke tests with short episodes when the compiled
# module is built (SAFELANE_PYTHON).
if(TARGET safelane_python AND SAFELANE_BUILD_TESTS)
  foreach(example paper_comparison custom_predictor)
    set(args --duration 3)
    if(example STREQUAL custom_predictor)
      list(APPEND args --episodes 2 --jobs 2)
    endif()
    add_test(NAME example:python_${example}
      COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/${example}.py ${args} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set_tests_properties(example:python_${example} PROPERTIES LABELS "example;integration" TIMEOUT 300
      ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
