# Installs safelane from BUILD_DIR into WORK_DIR/prefix, then configures, builds and runs the
# consumer project in CONSUMER_DIR against it with find_package(safelane).
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(LAST_OUTPUT "${out}" PARENT_SCOPE)
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} -S ${CONSUMER_DIR} -B ${WORK_DIR}/build -DCMAKE_BUILD_TYPE=${BUILD_TYPE}
    -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build -j2)
run(${WORK_DIR}/build/consumer)
message(STATUS "consumer output:\n${LAST_OUTPUT}")
if(NOT LAST_OUTPUT MATCHES "consumer ok")
  message(FATAL_ERROR "consumer did not report success")
endif()
# The Python package as installed (PYTHON_PACKAGE_DIR: SAFELANE_PYTHON_INSTALL_DIR, when built):
# the compiled module and the pure-Python report in one folder, importable by Debian's python3.
if(PYTHON_PACKAGE_DIR)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${WORK_DIR}/prefix/${PYTHON_PACKAGE_DIR} PYTHONDONTWRITEBYTECODE=1
      /usr/bin/python3 -c "import safelane, safelane.report; s = safelane.Scenario('lane-change'); print('python ok', safelane._core.__file__, len(s.agents))"
    WORKING_DIRECTORY ${WORK_DIR} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR NOT out MATCHES "python ok ${WORK_DIR}/prefix/${PYTHON_PACKAGE_DIR}/safelane/_core")
    message(FATAL_ERROR "the installed Python package did not import from the prefix (${rc}):\n${out}\n${err}")
  endif()
  message(STATUS "python package: ${out}")
endif()
