# Fuzz targets, one per reader (docs/reliability.md). With FMPC_FUZZ=ON
# (clang; scripts/fuzz.sh) each is a libFuzzer binary build-fuzz/fuzz/fuzz_<reader>.
# In every other build with tests each is a replay binary
# (tests/fuzz_<reader>_replay) and ctest feeds it the committed seeds
# (corpus/<reader>/) and the regression inputs (regressions/<reader>/, every
# crash the fuzzers found), so those stay fixed in the g++ and sanitizer builds.
# scripts/fuzz.sh reads this list. cli needs the command-line app's objects
# (apps/, FMPC_BUILD_APPS).
set(FMPC_FUZZ_TARGETS scenario overrides vehicle track qp_file path_csv gpx lanelet cli)
if(NOT TARGET fmpc_cli_commands)
  list(REMOVE_ITEM FMPC_FUZZ_TARGETS cli)
endif()

add_library(fmpc_fuzz_input OBJECT fuzz_input.cpp)
target_link_libraries(fmpc_fuzz_input PRIVATE fmpc_warnings)

foreach(name IN LISTS FMPC_FUZZ_TARGETS)
  if(FMPC_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
    set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
    set(target fuzz_${name})
  else()
    set(target fuzz_${name}_replay)
    add_executable(${target} fuzz_${name}.cpp replay_main.cpp)
    set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
    set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
      list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    endif()
    add_test(NAME fuzz_replay_${name} COMMAND ${target} ${inputs})
    set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 300
                         ENVIRONMENT "FMPC_DATA_DIR=${FMPC_SOURCE_DATA_DIR}")
  endif()
  # The path-file readers need the geometry layer only (so they build first).
  if(name MATCHES "^(path_csv|gpx|lanelet)$")
    target_link_libraries(${target} PRIVATE fmpc::geometry fmpc_fuzz_input fmpc_warnings)
  else()
    target_link_libraries(${target} PRIVATE fmpc::fmpc fmpc_fuzz_input fmpc_warnings)
  endif()
  if(name STREQUAL "cli")
    target_link_libraries(${target} PRIVATE fmpc_cli_commands)
  endif()
endforeach()
if(FMPC_FUZZ)
  list(TRANSFORM FMPC_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE fmpc_fuzz_binaries)
  add_custom_target(fuzz_targets DEPENDS ${fmpc_fuzz_binaries})
endif()
