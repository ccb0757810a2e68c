# Scenario files (sim::Scenario from YAML) and the results folder (CSV, npz,
# summary.json): the file formats of the simulator, above fmpc::sim.
fmpc_add_module(NAME scenario
  SOURCES scenario_file.cpp results.cpp npz.cpp
  DEPS fmpc::common fmpc::io fmpc::sim)
# npz entries are deflated with zlib (Debian zlib1g-dev) when found, else stored.
find_package(ZLIB QUIET)
if(ZLIB_FOUND)
  set(FMPC_HAVE_ZLIB ON CACHE INTERNAL "npz deflated with zlib (cmake/fmpcConfig.cmake.in)")
  target_link_libraries(fmpc_scenario PRIVATE ZLIB::ZLIB)
  set_source_files_properties(npz.cpp PROPERTIES COMPILE_DEFINITIONS FMPC_HAVE_ZLIB=1)
else()
  set(FMPC_HAVE_ZLIB OFF CACHE INTERNAL "npz deflated with zlib (cmake/fmpcConfig.cmake.in)")
  message(STATUS "zlib not found: npz logs are stored uncompressed (install zlib1g-dev)")
  set_source_files_properties(npz.cpp PROPERTIES COMPILE_DEFINITIONS FMPC_HAVE_ZLIB=0)
endif()
