# ctest install_consumer: install the build tree into a fresh prefix, then
# configure, build and run tests/consumer against it, and check where
# io::DataDir() finds the shipped data:
# - installed in <prefix>/bin: <prefix>/share/fmpc (not the source tree);
# - anywhere else outside the build tree: the configured install location
#   (INSTALL_DATA_DIR, <CMAKE_INSTALL_PREFIX>/share/fmpc);
# - with FMPC_DATA_DIR set: that folder.
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --prefix ${WORK}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/build -G Ninja
                        -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH=${WORK}/prefix
                        -DCMAKE_CXX_FLAGS=${CXX_FLAGS} -DCMAKE_EXE_LINKER_FLAGS=${LINKER_FLAGS}
                RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configure of the consumer failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "build of the consumer failed: ${rc}")
endif()

# run(<executable> <expected data folder> [args...]): runs it without
# FMPC_DATA_DIR (unless `env` says otherwise) and checks its "data:" line.
function(run exe expected)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=FMPC_DATA_DIR ${env} ${exe} ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message(STATUS "${exe} ${ARGN}:\n${out}${err}")
  if(rc)
    message(FATAL_ERROR "the consumer failed: ${rc}")
  endif()
  if(NOT out MATCHES "^data: ([^\n]*)\n")
    message(FATAL_ERROR "no data: line")
  endif()
  set(got ${CMAKE_MATCH_1})
  set(want ${expected})
  foreach(var got want)
    if(EXISTS ${${var}})
      file(REAL_PATH ${${var}} ${var})
    endif()
  endforeach()
  if(NOT got STREQUAL want)
    message(FATAL_ERROR "io::DataDir() is ${got}, expected ${want}")
  endif()
endfunction()

file(COPY ${WORK}/build/consumer DESTINATION ${WORK}/prefix/bin)
run(${WORK}/prefix/bin/consumer ${WORK}/prefix/share/fmpc)

string(RANDOM LENGTH 8 tag)
set(outside /tmp/fmpc-consumer-${tag})
file(COPY ${WORK}/build/consumer DESTINATION ${outside})
run(${outside}/consumer ${INSTALL_DATA_DIR} --data-dir)
file(REMOVE_RECURSE ${outside})

set(env FMPC_DATA_DIR=${WORK}/elsewhere)
run(${WORK}/build/consumer ${WORK}/elsewhere --data-dir)
