fmpc_add_test(NAME qp_tests
  SOURCES
    closed_form_test.cpp
    dual_cache_test.cpp
    factored_hessian_test.cpp
    maros_meszaros_test.cpp
    mpc_sequence_test.cpp
    problem_file_test.cpp
    qp_api_test.cpp
  DEPS fmpc::qp)

# `fmpc qp` end to end: text and JSON output, exit status 2 on a bad file.
if(TARGET fmpc_cli)
  add_test(NAME qp_cli COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_qp_cli.py
                               $<TARGET_FILE:fmpc_cli> ${FMPC_SHARED_DIR}/data)
endif()
