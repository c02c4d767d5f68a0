# The compiled part of the Python package `safelane` (docs/python.md): python/bindings/*.cpp
# built with pybind11 as safelane._core, beside the pure-Python package python/safelane/
# (`safelane report`). In the build tree the module goes to <build>/python/safelane/ and the
# package finds it there with PYTHONPATH=<source>/python:<build>/python (its __init__ extends
# the package path); `cmake --install` puts both into one folder Debian's /usr/bin/python3
# reads (SAFELANE_PYTHON_INSTALL_DIR under the prefix).
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The interpreter the Python package is built for (Debian's)")
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "SAFELANE_PYTHON is ON but pybind11 was not found: install Debian's pybind11-dev and "
                      "python3-dev (scripts/install-deps.sh does), or configure with -DSAFELANE_PYTHON=OFF")
endif()

file(GLOB binding_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bindings/*.cpp)
# NO_EXTRAS: no link-time optimisation of the whole library into the module (minutes of linking
# for no measured gain: the time is in the library, compiled with -O2 already).
pybind11_add_module(safelane_python MODULE NO_EXTRAS ${binding_sources})
target_link_libraries(safelane_python PRIVATE safelane::all)
target_include_directories(safelane_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(safelane_python PRIVATE safelane_warnings safelane_build_flags)
set_target_properties(safelane_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/safelane)

set(SAFELANE_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where `cmake --install` puts the package `safelane`, relative to the prefix")
install(TARGETS safelane_python LIBRARY DESTINATION ${SAFELANE_PYTHON_INSTALL_DIR}/safelane)
install(DIRECTORY safelane/ DESTINATION ${SAFELANE_PYTHON_INSTALL_DIR}/safelane
  FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
