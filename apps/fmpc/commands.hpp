// Subcommand registry of the fmpc tool. Each apps/fmpc/cmd_<name>.cpp defines
// one static CommandRegistrar; main() builds the CLI11 app from all of them.
//
// A subcommand's run function returns the process exit status: 0 success,
// 2 bad input (main also maps fmpc::InputError and CLI11 parse errors to 2).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace fmpc::cli {

struct Command {
  std::string name;
  /// Adds the subcommand's options to `sub`; returns the function run when it
  /// is selected (called after parsing, once).
  std::function<std::function<int()>(CLI::App& sub)> setup;
  std::string help;
  int order = 100;  ///< position in --help
};

std::vector<Command>& Registry();

struct CommandRegistrar {
  explicit CommandRegistrar(Command command) { Registry().push_back(std::move(command)); }
};

constexpr int kExitBadInput = 2;

}  // namespace fmpc::cli
