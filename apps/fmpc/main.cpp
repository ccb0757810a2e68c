// fmpc: flatness-based MPC for autonomous vehicles (see README and docs/cli.md).
#include <cstdio>
#include <exception>
#include <functional>
#include <new>
#include <string>

#include "app.hpp"
#include "commands.hpp"
#include "fmpc/common/error.hpp"
#include "fmpc/nmpc/nmpc.hpp"

int main(int argc, char** argv) {
  using fmpc::cli::kExitBadInput;
  fmpc::nmpc::RegisterNmpc();  // `nmpc` in the controller table (fmpc::nmpc, IPOPT)
  CLI::App app{"fmpc: flatness-based model predictive control for autonomous vehicles", "fmpc"};
  std::function<int()> selected;
  fmpc::cli::BuildApp(app, selected);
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
