# `safelane benchmark nmpc` and the wall clock (docs/mpc.md, "What is reproducible"):
#   1. by default no solve has a wall-clock limit: the file says the figures do not depend on
#      the machine's speed, records no limit, and counts the solves over the controller's
#      limit and the period instead;
#   2. with --time-limit-s the limit is applied (here far below any solve's time, as on a very
#      slow machine): the solves stop with time_limit and the file says it depends on the clock.
# Run with -DSAFELANE=<binary> -DWORK_DIR=<folder>.
include(${CMAKE_CURRENT_LIST_DIR}/../support/cli_script.cmake)  # WORK_DIR afresh, run()

function(expect what got want)
  if(NOT "${got}" STREQUAL "${want}")
    message(FATAL_ERROR "${what}: got '${got}', expected '${want}'")
  endif()
endfunction()

# Numbers come back as CMake prints them (17 significant digits, 0.08 -> 0.080000000000000002):
# compared by a pattern of their leading digits.
function(expect_match what got pattern)
  if(NOT "${got}" MATCHES "${pattern}")
    message(FATAL_ERROR "${what}: got '${got}', expected a match of '${pattern}'")
  endif()
endfunction()

set(common benchmark nmpc --only default --steps 2 --cold-repeats 1 --quiet)
run(${common} --json ${WORK_DIR}/free.json)
file(READ ${WORK_DIR}/free.json free)
string(JSON dep GET "${free}" reproducibility depends_on_wall_clock)
expect("no limit: reproducibility.depends_on_wall_clock" "${dep}" "OFF")
string(JSON limit TYPE "${free}" default wall_clock_limit_s)
expect("no limit: default.wall_clock_limit_s" "${limit}" "NULL")
string(JSON ran_with GET "${free}" default closed_loop_mpc_settings ipopt max_wall_time_s)
expect_match("no limit: the settings the solves ran with" "${ran_with}" "^1000000(\\.0*)?$")
string(JSON controller GET "${free}" default deadlines controller_limit_s)
expect_match("no limit: the controller's limit counted against" "${controller}" "^0\\.080000000")
string(JSON solved GET "${free}" default cold solved)
expect("no limit: the cold t0 solve" "${solved}" "1")
string(JSON over TYPE "${free}" default closed_loop_warm over_period)
expect("no limit: closed_loop_warm.over_period" "${over}" "NUMBER")

run(${common} --time-limit-s 1e-6 --json ${WORK_DIR}/limited.json)
file(READ ${WORK_DIR}/limited.json limited)
string(JSON dep GET "${limited}" reproducibility depends_on_wall_clock)
expect("--time-limit-s: reproducibility.depends_on_wall_clock" "${dep}" "ON")
string(JSON limit GET "${limited}" default wall_clock_limit_s)
expect_match("--time-limit-s: default.wall_clock_limit_s" "${limit}" "^(1(\\.0*)?e-0?6|9\\.99999999)")
string(JSON n GET "${limited}" default cold statuses time_limit)
expect("--time-limit-s: cold solves stopped by the limit" "${n}" "1")
