fmpc_add_module(NAME io
  SOURCES options_yaml.cpp json.cpp files.cpp results.cpp scenario_file.cpp
  DEPS fmpc::common fmpc::sim yaml-cpp)
target_compile_definitions(fmpc_io PRIVATE FMPC_SOURCE_DATA_DIR="${FMPC_SOURCE_DATA_DIR}")
