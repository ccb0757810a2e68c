# The Python package `fmpc` (docs/python.md): the extension fmpc._core
# (pybind11, one translation unit) built for Debian's /usr/bin/python3, and the
# pure-Python modules of python/fmpc/, staged together in build/python/fmpc so
# that PYTHONPATH=build/python imports the build tree. Installed into the
# prefix's lib/python3/dist-packages/fmpc (Debian's layout for python3).
# NO_EXTRAS: no LTO (a slow link for nothing here; the libraries are not LTO).
pybind11_add_module(fmpc_python MODULE NO_EXTRAS src/fmpc_module.cpp)
set_target_properties(fmpc_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/fmpc)
target_link_libraries(fmpc_python PRIVATE fmpc::fmpc fmpc::nmpc fmpc_warnings)

file(GLOB FMPC_PY_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/*.pyi ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/py.typed)
set(staged)
foreach(file IN LISTS FMPC_PY_FILES)
  get_filename_component(name ${file} NAME)
  set(out ${CMAKE_BINARY_DIR}/python/fmpc/${name})
  add_custom_command(OUTPUT ${out} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${out}
                     DEPENDS ${file} COMMENT "staging python/fmpc/${name}" VERBATIM)
  list(APPEND staged ${out})
endforeach()
# The build tree's package reads the source tree's scenarios (fmpc/__init__.py;
# not installed: an installed package finds <prefix>/share/fmpc).
file(WRITE ${CMAKE_BINARY_DIR}/python/fmpc/_data_dir.txt "${FMPC_SOURCE_DATA_DIR}\n")
add_custom_target(fmpc_python_files ALL DEPENDS ${staged})
add_dependencies(fmpc_python fmpc_python_files)

set(FMPC_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE PATH
    "site-packages folder under the prefix for the fmpc package")
install(TARGETS fmpc_python LIBRARY DESTINATION ${FMPC_PYTHON_INSTALL_DIR}/fmpc)
install(FILES ${FMPC_PY_FILES} DESTINATION ${FMPC_PYTHON_INSTALL_DIR}/fmpc)

if(FMPC_BUILD_TESTS)
  # pytest via ctest; FMPC_BIN: the CLI the tests compare against.
  add_test(NAME python_tests
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FMPC_BIN=$<TARGET_FILE:fmpc_cli>;FMPC_DATA_DIR=${FMPC_SOURCE_DATA_DIR}"
    TIMEOUT 600)
endif()
