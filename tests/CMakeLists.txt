find_package(Catch2 2 REQUIRED CONFIG)
include(Catch)

# safelane_add_test(NAME LABEL unit|integration SOURCES ... [DEPS ...])
# One Catch2 executable per module and label; every TEST_CASE becomes a ctest test.
function(safelane_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE Catch2::Catch2WithMain ${ARG_DEPS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
  safelane_executable_flags(${name})
  # --warn NoTests: a test whose filter matches no test case fails instead of passing silently
  # (a name with an unbalanced bracket once merged nine test cases into one that ran none).
  catch_discover_tests(${name}
    TEST_PREFIX "${name}:"
    EXTRA_ARGS --warn NoTests
    PROPERTIES LABELS ${ARG_LABEL}
    ENVIRONMENT "SAFELANE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

foreach(module core dynamics prediction safety planning control sim analysis closed_loop cli reliability scale cluster)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()

if(SAFELANE_FUZZ)
  add_subdirectory(fuzz)
endif()

# scripts/compare_results.py, the behaviour-unchanged checker of refactorings (standard library
# only, so it runs with Debian's python3).
find_package(Python3 QUIET COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME compare_results_script
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/scripts/test_compare_results.py)
  set_tests_properties(compare_results_script PROPERTIES LABELS unit)
endif()

# safelane.report's statistics (python/safelane/report) against published worked examples and
# seeded samples of known distributions: pytest with Debian's /usr/bin/python3 (scipy,
# statsmodels; scripts/install-deps.sh installs them).
add_test(NAME report_statistics
  COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python
    --ignore=${CMAKE_CURRENT_SOURCE_DIR}/python/test_torch_interop.py)
# test_model_file.py also runs the safelane program on a model file written from Python.
set_tests_properties(report_statistics PROPERTIES LABELS unit
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1;SAFELANE_CLI=$<TARGET_FILE:safelane_cli>")

# The PyTorch twins of the predictors (python/safelane/models/torch_modules.py, docs/pytorch.md)
# against the C++ forecasts; skipped without PyTorch (python3-torch is optional), the NGSIM cases
# without $SAFELANE_SHARED_DATA.
add_test(NAME python_torch_interop
  COMMAND /usr/bin/python3 -m pytest -q -rs -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/test_torch_interop.py)
set_tests_properties(python_torch_interop PROPERTIES LABELS integration TIMEOUT 600
  SKIP_REGULAR_EXPRESSION "needs PyTorch"
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python;PYTHONDONTWRITEBYTECODE=1;SAFELANE_CLI=$<TARGET_FILE:safelane_cli>")

# The results pages of docs/results/ are what `safelane report` makes of the result files
# committed there: the report is made again and its tables and report.md compared, file by file.
add_test(NAME report_docs_tables
  COMMAND ${CMAKE_COMMAND} -DSAFELANE=$<TARGET_FILE:safelane_cli> -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${PROJECT_BINARY_DIR}/report-docs-test -P ${CMAKE_CURRENT_SOURCE_DIR}/report/docs_tables.cmake)
set_tests_properties(report_docs_tables PROPERTIES LABELS integration TIMEOUT 600)

# Install the package into the build tree and build a consumer project against it: the
# example of examples/use_installed/project.
add_test(NAME install_consumer
  COMMAND ${CMAKE_COMMAND}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DCONSUMER_DIR=${PROJECT_SOURCE_DIR}/examples/use_installed/project
    -DWORK_DIR=${PROJECT_BINARY_DIR}/install-test
    -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
    -DPYTHON_PACKAGE_DIR=$<$<TARGET_EXISTS:safelane_python>:${SAFELANE_PYTHON_INSTALL_DIR}>
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run_consumer.cmake)
set_tests_properties(install_consumer PROPERTIES LABELS integration TIMEOUT 600 RUN_SERIAL TRUE)

# The compiled package safelane._core (python/bindings, docs/python.md) against the library and
# the command line: pytest with Debian's /usr/bin/python3, the package from the source tree and
# the module from the build tree.
if(TARGET safelane_python)
  add_test(NAME python_package
    COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python_package)
  set_tests_properties(python_package PROPERTIES LABELS integration TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;SAFELANE_EXPECT_CORE=1;SAFELANE_CLI=$<TARGET_FILE:safelane_cli>")
endif()
