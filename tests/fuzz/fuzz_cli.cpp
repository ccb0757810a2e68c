// libFuzzer target: the fmpc command line (CLI11 app of apps/fmpc, every
// subcommand and option as `fmpc` builds it), one argument per line of the
// input, parsed but not run: a parse error must be a CLI::ParseError, never a
// crash, a hang or another exception. (What the run functions then do with
// the values is the other targets': --set lines, scenario, QP and path files.)
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "app.hpp"
#include "fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::string> args =
      fmpc::fuzz::Lines(std::string_view(reinterpret_cast<const char*>(data), size));
  args.insert(args.begin(), "fmpc");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  CLI::App app{"fmpc", "fmpc"};
  std::function<int()> selected;
  fmpc::cli::BuildApp(app, selected);
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError&) {
  }
  return 0;
}
