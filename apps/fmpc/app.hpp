// The fmpc command line as a CLI11 app (main.cpp runs it; the fuzz target
// tests/fuzz/fuzz_cli.cpp parses with it).
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace fmpc::cli {

/// Adds every registered subcommand (commands.hpp), in --help order, to
/// `app`. Parsing then sets `selected` to the chosen subcommand's run function.
void BuildApp(CLI::App& app, std::function<int()>& selected);

}  // namespace fmpc::cli
