find_package(CLI11 REQUIRED)
# The fmpc command-line tool (build/bin/fmpc). Each subcommand lives in its own
# apps/fmpc/cmd_<name>.cpp and registers itself (see commands.hpp).
file(GLOB FMPC_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/*.cpp)
add_executable(fmpc_cli ${FMPC_CLI_SOURCES})
set_target_properties(fmpc_cli PROPERTIES OUTPUT_NAME fmpc)
target_link_libraries(fmpc_cli PRIVATE fmpc::fmpc fmpc::nmpc CLI11::CLI11 fmpc_warnings)
