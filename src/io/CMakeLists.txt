# Generic readers and writers: options from YAML, options docs, JSON, data
# files. Knows no simulator (that is fmpc::scenario, above fmpc::sim).
fmpc_add_module(NAME io
  SOURCES options_yaml.cpp json.cpp files.cpp
  DEPS fmpc::common yaml-cpp)
target_compile_definitions(fmpc_io PRIVATE FMPC_SOURCE_DATA_DIR="${FMPC_SOURCE_DATA_DIR}")
