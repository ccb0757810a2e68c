# Reliability (docs/reliability.md): the input bounds and their messages, and
# the resource-limit test (hostile inputs under prlimit: exit 2, never a
# kill). The latter needs the tool and a build without sanitizers (ASan
# reserves more address space than the limit allows).
fmpc_add_test(NAME reliability_tests SOURCES reliability_test.cpp DEPS fmpc::fmpc)
if(FMPC_BUILD_APPS AND NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  find_program(FMPC_PRLIMIT prlimit)
  if(FMPC_PRLIMIT)
    add_test(NAME resource_limits
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/resource_limits.sh $<TARGET_FILE:fmpc_cli>
                     ${CMAKE_CURRENT_BINARY_DIR}/resource_limits_work)
    set_tests_properties(resource_limits PROPERTIES TIMEOUT 900
                         ENVIRONMENT "FMPC_DATA_DIR=${FMPC_SOURCE_DATA_DIR}")
  endif()
endif()
