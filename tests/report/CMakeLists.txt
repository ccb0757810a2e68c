# Figures and report.html (python/fmpc_report.py), `fmpc plot` and the
# progress bar of the fmpc tool (docs/figures.md). The Python tests run
# Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy); the browser
# test needs chromium and reports "skipped" (status 77) without it.
set(FMPC_REPORT_PYTHON /usr/bin/python3)
set(report_src ${CMAKE_CURRENT_SOURCE_DIR})
set(report_env "PYTHONDONTWRITEBYTECODE=1")

# Pure Python (no fmpc code runs): not repeated in the sanitizer build.
if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize")
  add_test(NAME report_reader
           COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_report.py EnvelopeTest BestValueTest
                   ReportTextTest ReaderTest)
  add_test(NAME report_figures COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_report.py FiguresTest)
  add_test(NAME report_script COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_report.py ScriptTest)
  # The figure defects of issue 14 on synthetic data in memory (unwrapped yaw,
  # text overlaps in screen and paper style, visible lines, unsteered wheels).
  add_test(NAME report_figure_checks
           COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_report.py FigureChecksTest)
  set_tests_properties(report_reader report_figures report_script report_figure_checks
                       PROPERTIES ENVIRONMENT "${report_env}")
endif()

# The results folder of the real `paper` comparison (fmpc compare paper, with
# figures), which the browser test renders. Without the CLI: the synthetic
# fixture of make_fixture.py.
set(report_paper_dir ${CMAKE_CURRENT_BINARY_DIR}/paper)
if(TARGET fmpc_cli)
  add_test(NAME report_paper_results
           COMMAND $<TARGET_FILE:fmpc_cli> compare paper --quiet --out ${report_paper_dir})
else()
  add_test(NAME report_paper_results
           COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/make_fixture.py ${report_paper_dir} --plot)
endif()
add_test(NAME report_browser COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_browser.py ${report_paper_dir})
set_tests_properties(report_paper_results PROPERTIES FIXTURES_SETUP report_paper
                     ENVIRONMENT "${report_env};FMPC_DATA_DIR=${PROJECT_SOURCE_DIR}")
set_tests_properties(report_browser PROPERTIES FIXTURES_REQUIRED report_paper SKIP_RETURN_CODE 77
                     ENVIRONMENT "${report_env}" TIMEOUT 300)

if(TARGET fmpc_cli)
  add_test(NAME report_plot_cli COMMAND ${FMPC_REPORT_PYTHON} ${report_src}/test_cli.py $<TARGET_FILE:fmpc_cli>)
  set_tests_properties(report_plot_cli PROPERTIES ENVIRONMENT "${report_env}")
endif()

# The C++ helpers live in the fmpc executable's folder; compile them into the test.
set(report_app_dir ${PROJECT_SOURCE_DIR}/apps/fmpc)
fmpc_add_test(NAME report_cli_helpers_test
              SOURCES progress_test.cpp figures_test.cpp ${report_app_dir}/progress.cpp
                      ${report_app_dir}/figures.cpp
              DEPS fmpc::io)
target_include_directories(report_cli_helpers_test PRIVATE ${report_app_dir})
