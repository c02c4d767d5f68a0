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
