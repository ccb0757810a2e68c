// fmpc: flatness-based MPC for autonomous vehicles (see README and docs/cli.md).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <functional>
#include <new>
#include <string>

#include "commands.hpp"
#include "fmpc/common/error.hpp"
#include "fmpc/nmpc/nmpc.hpp"

namespace fmpc::cli {
std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}
}  // namespace fmpc::cli

int main(int argc, char** argv) {
  using fmpc::cli::kExitBadInput;
  fmpc::nmpc::RegisterNmpc();  // `nmpc` in the controller table (fmpc::nmpc, IPOPT)
  CLI::App app{"fmpc: flatness-based model predictive control for autonomous vehicles", "fmpc"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "fmpc 0.1.0");

  auto commands = fmpc::cli::Registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.order < b.order; });
  std::function<int()> selected;
  for (auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.help);
    auto run = std::make_shared<std::function<int()>>();
    *run = command.setup(*sub);
    sub->callback([run, &selected] { selected = *run; });
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  }
  try {
    return selected ? selected() : kExitBadInput;
  } catch (const fmpc::InputError& e) {
    std::fprintf(stderr, "fmpc: %s\n", e.what());
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "fmpc: error: out of memory (the input is too large for this machine)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fmpc: error: %s\n", e.what());
    return 1;
  }
}
