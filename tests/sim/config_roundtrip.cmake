# End-to-end reproducibility check of the configuration layer (docs/configuration.md):
#   1. a configuration file that changes two MPC values;
#   2. `simulate` a short scenario with it;
#   3. `simulate` again with --config <the first run's summary.json> (its recorded configuration);
#   4. the recorded configurations and the episode metrics (everything but wall-clock timings)
#      must be identical, and the changed values must be in the record;
#   5. a flag given on the command line overrides the file (--models).
# Run with -DSAFELANE=<binary> -DWORK_DIR=<folder>.
include(${CMAKE_CURRENT_LIST_DIR}/../support/cli_script.cmake)  # WORK_DIR afresh, run()

# A 5 s version of the lane-change scenario (its later braking event removed).
run(config --defaults scenario)
set(sc "${run_output}")
string(JSON sc SET "${sc}" name "\"roundtrip\"")
string(JSON sc SET "${sc}" duration_s 5.0)
string(JSON sc REMOVE "${sc}" events 1)
file(WRITE ${WORK_DIR}/short.json "${sc}")

file(WRITE ${WORK_DIR}/cfg.json [[{
  "closed_loop": {
    "models": "ngsim",
    "controller": {"mpc": {"weights": {"speed": 0.8}, "max_accel_mps2": 1.5}}
  }
}]])

run(simulate --scenario ${WORK_DIR}/short.json --variant cv --config ${WORK_DIR}/cfg.json --models sim --out ${WORK_DIR}/run1 --quiet)
run(simulate --scenario ${WORK_DIR}/short.json --variant cv --config ${WORK_DIR}/run1/summary.json --out ${WORK_DIR}/run2 --quiet)

file(READ ${WORK_DIR}/run1/summary.json s1)
file(READ ${WORK_DIR}/run2/summary.json s2)
string(JSON w GET "${s1}" config closed_loop controller mpc weights speed)
string(JSON a GET "${s1}" config closed_loop controller mpc max_accel_mps2)
string(JSON models GET "${s1}" config closed_loop models)
if(NOT models STREQUAL "sim")
  message(FATAL_ERROR "--models sim did not override the file's \"ngsim\" (recorded: ${models})")
endif()
if(NOT w EQUAL 0.8 OR NOT a EQUAL 1.5)
  message(FATAL_ERROR "the recorded configuration lacks the file's values (weights.speed ${w}, max_accel_mps2 ${a})")
endif()
string(JSON c1 GET "${s1}" config)
string(JSON c2 GET "${s2}" config)
string(JSON same EQUAL "${c1}" "${c2}")
if(NOT same)
  message(FATAL_ERROR "the rerun's recorded configuration differs:\n${c1}\n---\n${c2}")
endif()
foreach(metric collision max_rai_gap mean_rai_gap min_gap_m min_ttc_s max_decel_mps2 rms_jerk_mps3 mean_speed_mps
        iterations_median fallbacks unsolved)
  string(JSON m1 GET "${s1}" scenarios roundtrip cv ${metric})
  string(JSON m2 GET "${s2}" scenarios roundtrip cv ${metric})
  if(NOT "${m1}" STREQUAL "${m2}")
    message(FATAL_ERROR "metric ${metric} differs on the rerun: ${m1} vs ${m2}")
  endif()
endforeach()
message(STATUS "rerun with the recorded configuration reproduced the metrics")
