# Helpers of the CMake scripts that drive the safelane program in tests (cmake -P, with
# -DSAFELANE=<binary> -DWORK_DIR=<folder>): a fresh work folder, and run(ARGS...) that fails the
# test with the program's output when it exits non-zero and leaves its stdout in run_output.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run)
  execute_process(COMMAND ${SAFELANE} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "safelane ${ARGN} failed (${rc}):\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()
