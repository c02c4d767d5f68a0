# `safelane plant --config`: the vehicle section of a configuration file reaches the model.
#   1. the default run and a run with a 1600 kg instead of a 1093 kg car (from `config --defaults vehicle`);
#   2. the heavier car's summary records its mass, and its lateral response to the same steering
#      pulse differs (more mass, same tyres: more understeer);
#   3. a negative mass is exit code 3, names vehicle.mass_kg, and writes no output folder.
# Run with -DSAFELANE=<binary> -DWORK_DIR=<folder>.
include(${CMAKE_CURRENT_LIST_DIR}/../support/cli_script.cmake)  # WORK_DIR afresh, run()

run(config --defaults vehicle)
set(car "${run_output}")
set(heavy 1600)  # the default BMW 320i has 1093 kg (CommonRoad vehicle 2)
string(JSON car SET "${car}" vehicle mass_kg ${heavy})
file(WRITE ${WORK_DIR}/heavy.json "${car}")

run(plant --out ${WORK_DIR}/default --quiet)
run(plant --config ${WORK_DIR}/heavy.json --out ${WORK_DIR}/heavy --quiet)
file(READ ${WORK_DIR}/default/summary.json s0)
file(READ ${WORK_DIR}/heavy/summary.json s1)
string(JSON recorded GET "${s1}" config vehicle mass_kg)
if(NOT recorded EQUAL heavy)
  message(FATAL_ERROR "recorded mass ${recorded}, expected ${heavy}")
endif()
string(JSON y0 GET "${s0}" results lateral_offset_m)
string(JSON y1 GET "${s1}" results lateral_offset_m)
if(y0 STREQUAL y1)
  message(FATAL_ERROR "the heavier car's lateral offset equals the default's (${y0}): the config did not reach the model")
endif()

string(JSON car SET "${car}" vehicle mass_kg -5)
file(WRITE ${WORK_DIR}/bad.json "${car}")
execute_process(COMMAND ${SAFELANE} plant --config ${WORK_DIR}/bad.json --out ${WORK_DIR}/bad
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 3 OR NOT err MATCHES "vehicle.mass_kg" OR EXISTS ${WORK_DIR}/bad)
  message(FATAL_ERROR "negative mass: exit ${rc}, stderr '${err}', output folder exists: ${WORK_DIR}/bad")
endif()
message(STATUS "plant --config: lateral offset ${y0} m (default) vs ${y1} m (mass ${heavy} kg)")
