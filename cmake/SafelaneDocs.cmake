# API reference from the public headers with Doxygen (Debian's `doxygen` package), only when it
# is installed: `cmake --build build --target docs` writes build/docs/api/html/index.html.
# Never required by the build, the tests or CI.
find_package(Doxygen QUIET)
find_package(Python3 QUIET COMPONENTS Interpreter)
if(DOXYGEN_FOUND AND Python3_Interpreter_FOUND)
  set(SAFELANE_DOXYGEN_INPUT "${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/docs/api-mainpage.md")
  set(SAFELANE_DOXYGEN_OUTPUT ${PROJECT_BINARY_DIR}/docs/api)
  configure_file(${PROJECT_SOURCE_DIR}/docs/Doxyfile.in ${PROJECT_BINARY_DIR}/docs/Doxyfile @ONLY)
  add_custom_target(docs
    COMMAND ${DOXYGEN_EXECUTABLE} ${PROJECT_BINARY_DIR}/docs/Doxyfile
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    COMMENT "API reference (Doxygen) -> ${SAFELANE_DOXYGEN_OUTPUT}/html/index.html"
    VERBATIM)
endif()
