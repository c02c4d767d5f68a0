cmake_minimum_required(VERSION 3.25)
project(safelane
  VERSION 0.1.0
  DESCRIPTION "Safety-aware lane changes: LSTM prediction, Gipps safety, nonlinear MPC on Ipopt"
  LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SAFELANE_BUILD_TESTS "Build the test suite" ON)
option(SAFELANE_BUILD_EXAMPLES "Build the examples" ON)
option(SAFELANE_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(SAFELANE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SAFELANE_FUZZ "Build the libFuzzer harnesses (clang only; instruments the whole tree, tests/fuzz)" OFF)
option(SAFELANE_PYTHON "Build the Python package's compiled module safelane._core (pybind11, docs/python.md)" ON)
option(SAFELANE_NATIVE "Compile for the build machine's CPU (-march=native)" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib)

include(GNUInstallDirs)
include(cmake/SafelaneDependencies.cmake)
include(cmake/SafelaneModule.cmake)

add_subdirectory(src)
# Not in the sanitizer and fuzzing builds: an instrumented module would need the sanitizer
# runtime preloaded into the interpreter.
if(SAFELANE_PYTHON AND NOT SAFELANE_SANITIZE AND NOT SAFELANE_FUZZ)
  add_subdirectory(python)
endif()

if(SAFELANE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SAFELANE_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(SAFELANE_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

include(cmake/SafelaneInstall.cmake)
include(cmake/SafelaneDocs.cmake)  # `docs` target (API reference) when Doxygen is installed
