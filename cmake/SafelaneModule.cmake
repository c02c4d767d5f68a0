# safelane_add_module(NAME SOURCES ... [DEPS ...] [PRIVATE_DEPS ...])
# One library per module (core -> dynamics -> prediction -> safety -> planning -> control -> sim),
# exported as safelane::NAME; public headers live in include/safelane/NAME/.
set(SAFELANE_MODULES "" CACHE INTERNAL "")

add_library(safelane_warnings INTERFACE)
target_compile_options(safelane_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor>)
add_library(safelane_build_flags INTERFACE)
if(SAFELANE_SANITIZE)
  target_compile_options(safelane_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(safelane_build_flags INTERFACE -fsanitize=address,undefined)
endif()
if(SAFELANE_FUZZ)
  # Coverage feedback for libFuzzer in every library; the harnesses link -fsanitize=fuzzer.
  target_compile_options(safelane_build_flags INTERFACE -fsanitize=fuzzer-no-link)
  target_link_options(safelane_build_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(SAFELANE_NATIVE)
  target_compile_options(safelane_build_flags INTERFACE -march=native)
endif()

function(safelane_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(safelane_${name} ${ARG_SOURCES})
  add_library(safelane::${name} ALIAS safelane_${name})
  set_target_properties(safelane_${name} PROPERTIES
    EXPORT_NAME ${name} OUTPUT_NAME safelane_${name} POSITION_INDEPENDENT_CODE ON)
  target_include_directories(safelane_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_features(safelane_${name} PUBLIC cxx_std_17)
  target_link_libraries(safelane_${name} PUBLIC ${ARG_DEPS}
    PRIVATE ${ARG_PRIVATE_DEPS} $<BUILD_INTERFACE:safelane_warnings> $<BUILD_INTERFACE:safelane_build_flags>)
  set(SAFELANE_MODULES ${SAFELANE_MODULES} safelane_${name} CACHE INTERNAL "")
endfunction()

# Executables (CLI, tests, examples, benchmarks) share the warning and sanitizer flags.
function(safelane_executable_flags target)
  target_link_libraries(${target} PRIVATE safelane_warnings safelane_build_flags)
endfunction()
