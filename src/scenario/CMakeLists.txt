# Scenario files (sim::Scenario from YAML) and the results folder (CSV,
# summary.json): the file formats of the simulator, above fmpc::sim.
fmpc_add_module(NAME scenario
  SOURCES scenario_file.cpp results.cpp
  DEPS fmpc::common fmpc::io fmpc::sim)
