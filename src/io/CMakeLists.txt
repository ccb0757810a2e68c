# Generic readers and writers: options from YAML, options docs, JSON, data
# files. Knows no simulator (that is fmpc::scenario, above fmpc::sim).
fmpc_add_module(NAME io
  SOURCES options_yaml.cpp json.cpp files.cpp
  DEPS fmpc::common yaml-cpp
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
# io::DataDir(): a binary built in this build tree reads the source tree's
# data; any other binary reads the installed data (<prefix>/share/fmpc).
target_compile_definitions(fmpc_io PRIVATE
  FMPC_SOURCE_DATA_DIR="${FMPC_SOURCE_DATA_DIR}"
  FMPC_BUILD_DIR="${PROJECT_BINARY_DIR}"
  FMPC_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/fmpc")
