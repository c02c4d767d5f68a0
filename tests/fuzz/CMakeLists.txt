# libFuzzer harnesses for every parser (docs/reliability.md). Built only with
# -DSAFELANE_FUZZ=ON and clang (the whole tree is then compiled with
# -fsanitize=fuzzer-no-link,address,undefined, cmake/SafelaneModule.cmake). Each harness is
# an executable fuzz_<name> with a committed seed corpus in corpus/<name>/; run one with
#   build-fuzz/bin/fuzz_<name> -max_total_time=60 <work dir> tests/fuzz/corpus/<name>
# (.ci/run does so for each; see scripts/fuzz.sh).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SAFELANE_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(SAFELANE_FUZZ_TARGETS "")
foreach(spec ngsim_official:prediction ngsim_subset:prediction scenario:traffic model:prediction config:experiment)
  string(REPLACE ":" ";" parts ${spec})
  list(GET parts 0 name)
  list(GET parts 1 module)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE safelane::${module} nlohmann_json::nlohmann_json)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  safelane_executable_flags(fuzz_${name})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND SAFELANE_FUZZ_TARGETS fuzz_${name})
endforeach()
add_custom_target(fuzz_targets DEPENDS ${SAFELANE_FUZZ_TARGETS})
