// fmpc sweep STUDY.yaml [--out DIR] [--dask ADDRESS] [--workers N] (docs/sweeps.md).
//
// The driver is Python (python/fmpc/study.py, on the bindings): this command
// replaces itself (execv) with `<python> -m fmpc.study ARGS...`, where
// <python> is /usr/bin/python3 unless $FMPC_PYTHON names another, and
// PYTHONPATH gains the folder holding the package fmpc: an installed
// <prefix>/lib/python3/dist-packages (the tool in <prefix>/bin) or the build
// tree's build/python (the tool in build/bin). Signals and the exit status are
// then the driver's own.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "commands.hpp"

namespace fmpc::cli {
namespace {

namespace fs = std::filesystem;

struct SweepArgs {
  std::string study;
  std::string out;
  std::string dask;
  int workers = 0;
  double timeout = 0;
  bool no_figures = false;
  bool quiet = false;
};

// The folder holding fmpc/__init__.py for this executable, or "".
std::string PackageRoot() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path bin = exe.parent_path();
  for (const fs::path& root :
       {bin / ".." / "lib" / "python3" / "dist-packages", bin / ".." / "python"}) {
    if (fs::is_regular_file(root / "fmpc" / "__init__.py", ec))
      return root.lexically_normal().string();
  }
  return {};
}

int Execute(const SweepArgs& args) {
  const std::string root = PackageRoot();
  if (root.empty()) {
    std::fprintf(stderr,
                 "fmpc: sweep needs the Python package fmpc: not found beside this fmpc "
                 "(build it with FMPC_BUILD_PYTHON=ON: pybind11-dev, python3-pybind11)\n");
    return 1;
  }
  const char* old_path = std::getenv("PYTHONPATH");
  const std::string path =
      root + (old_path != nullptr && *old_path ? ":" + std::string(old_path) : "");
  ::setenv("PYTHONPATH", path.c_str(), 1);
  const char* env_python = std::getenv("FMPC_PYTHON");
  const std::string python = env_python != nullptr && *env_python ? env_python : "/usr/bin/python3";
  std::vector<std::string> argv = {python, "-m", "fmpc.study", args.study};
  if (!args.out.empty()) argv.insert(argv.end(), {"--out", args.out});
  if (!args.dask.empty()) argv.insert(argv.end(), {"--dask", args.dask});
  if (args.workers > 0) argv.insert(argv.end(), {"--workers", std::to_string(args.workers)});
  if (args.timeout > 0) argv.insert(argv.end(), {"--timeout", std::to_string(args.timeout)});
  if (args.no_figures) argv.emplace_back("--no-figures");
  if (args.quiet) argv.emplace_back("--quiet");
  std::vector<char*> c_argv;
  c_argv.reserve(argv.size() + 1);
  for (std::string& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  std::fflush(stdout);
  ::execv(python.c_str(), c_argv.data());
  std::fprintf(stderr, "fmpc: sweep: cannot start %s: %s\n", python.c_str(), std::strerror(errno));
  return 1;
}

const CommandRegistrar kSweep({
    .name = "sweep",
    .setup =
        [](CLI::App& sub) {
          auto args = std::make_shared<SweepArgs>();
          sub.add_option("study", args->study, "study YAML file (docs/sweeps.md)")->required();
          sub.add_option("--out", args->out, "results folder (default out/<study name>)");
          sub.add_option("--dask", args->dask, "run on the Dask scheduler at this address");
          sub.add_option("--workers", args->workers,
                         "local worker processes (default: one per core)")
              ->check(CLI::PositiveNumber);
          sub.add_option("--timeout", args->timeout, "seconds a run may take (local pool)")
              ->check(CLI::PositiveNumber);
          sub.add_flag("--no-figures", args->no_figures, "results.csv and results.sqlite only");
          sub.add_flag("--quiet", args->quiet, "no progress lines");
          return std::function<int()>([args] { return Execute(*args); });
        },
    .help = "run a parameter sweep or Monte Carlo study (results.csv, results.sqlite, figures)",
    .order = 25,
});

}  // namespace
}  // namespace fmpc::cli
