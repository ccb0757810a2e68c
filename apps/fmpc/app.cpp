#include "app.hpp"

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include "commands.hpp"

namespace fmpc::cli {

std::vector<Command>& Registry() {
  static std::vector<Command> commands;
  return commands;
}

void BuildApp(CLI::App& app, std::function<int()>& selected) {
  app.require_subcommand(1);
  app.set_version_flag("--version", "fmpc 0.1.0");
  auto commands = Registry();
  std::sort(commands.begin(), commands.end(),
            [](const auto& a, const auto& b) { return a.order < b.order; });
  for (auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.help);
    auto run = std::make_shared<std::function<int()>>();
    *run = command.setup(*sub);
    sub->callback([run, &selected] { selected = *run; });
  }
}

}  // namespace fmpc::cli
