find_package(CLI11 REQUIRED)
# The fmpc command-line tool (build/bin/fmpc). Each subcommand lives in its own
# apps/fmpc/cmd_<name>.cpp and registers itself (see commands.hpp). Everything
# but main() is the object library fmpc_cli_commands, which the command-line
# fuzz target (tests/fuzz/fuzz_cli.cpp) links too.
file(GLOB FMPC_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/*.cpp)
list(REMOVE_ITEM FMPC_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fmpc/main.cpp)
add_library(fmpc_cli_commands OBJECT ${FMPC_CLI_SOURCES})
target_include_directories(fmpc_cli_commands PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fmpc)
target_link_libraries(fmpc_cli_commands PUBLIC fmpc::fmpc CLI11::CLI11 PRIVATE fmpc_warnings)
add_executable(fmpc_cli fmpc/main.cpp)
set_target_properties(fmpc_cli PROPERTIES OUTPUT_NAME fmpc)
# The IPOPT reference `nmpc` (fmpc::nmpc) is linked into the tool only: main()
# registers it with the controller factory.
target_link_libraries(fmpc_cli PRIVATE fmpc_cli_commands fmpc::nmpc fmpc_warnings)
