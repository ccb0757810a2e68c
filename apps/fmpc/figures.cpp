#include "figures.hpp"

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <system_error>
#include <vector>

#include "fmpc/io/files.hpp"

extern char** environ;

namespace fmpc::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kScript = "python/fmpc_report.py";
constexpr int kScriptWriteFailed = 4;  // fmpc_report.py EXIT_WRITE_FAILED
constexpr const char* kDefaultPython = "/usr/bin/python3";
constexpr const char* kInstallHint =
    "install it with `sudo apt-get install python3 python3-matplotlib python3-numpy` (or `make "
    "deps` in the fmpc source tree), then regenerate with `fmpc plot DIR`";

fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

bool IsFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

}  // namespace

std::string FindReportScript() {
  std::vector<fs::path> roots;
  if (const char* dir = std::getenv("FMPC_DATA_DIR"); dir != nullptr && *dir != '\0') {
    roots.emplace_back(dir);
  }
  if (const fs::path exe_dir = ExecutableDir(); !exe_dir.empty()) {
    roots.push_back(exe_dir / ".." / "share" / "fmpc");
    roots.push_back(exe_dir / ".." / "..");
  }
  roots.emplace_back(io::DataDir());  // the source tree the build came from (any build folder)
  for (const fs::path& root : roots) {
    const fs::path candidate = (root / kScript).lexically_normal();
    if (IsFile(candidate)) return candidate.string();
  }
  return {};
}

int WriteFigures(const std::string& results_dir, const FigureOptions& options, bool print_report,
                 const std::atomic<bool>* stop) {
  const std::string script = FindReportScript();
  if (script.empty()) {
    std::fprintf(stderr,
                 "fmpc: figures not written: %s not found under $FMPC_DATA_DIR, "
                 "<exe dir>/../share/fmpc or <exe dir>/../..; set FMPC_DATA_DIR to the fmpc "
                 "source tree or share/fmpc\n",
                 kScript);
    return kFiguresFailed;
  }
  const char* env_python = std::getenv("FMPC_PYTHON");
  const std::string python =
      env_python != nullptr && *env_python != '\0' ? env_python : kDefaultPython;
  if (::access(python.c_str(), X_OK) != 0) {
    std::fprintf(stderr, "fmpc: figures not written: no Python interpreter at %s; %s\n",
                 python.c_str(), kInstallHint);
    return kFiguresMissingDeps;
  }

  std::vector<std::string> args = {python, script, results_dir, "--quiet"};
  if (options.verbose) args.emplace_back("--verbose");
  if (options.svg) args.insert(args.end(), {"--formats", "png,svg"});
  if (options.style != "screen") args.insert(args.end(), {"--style", options.style});
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::cout.flush();  // keep our output and the child's in order
  std::fflush(stdout);
  std::fflush(stderr);
  pid_t pid = 0;
  const int spawn_error =
      ::posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (spawn_error != 0) {
    std::fprintf(stderr, "fmpc: figures not written: cannot start %s: %s\n", python.c_str(),
                 std::strerror(spawn_error));
    return kFiguresFailed;
  }
  int status = 0;
  bool forwarded = false;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno == EINTR && stop != nullptr && stop->load() && !forwarded) {
      ::kill(pid, SIGINT);  // the script removes its temporaries on KeyboardInterrupt
      forwarded = true;
      continue;
    }
    if (errno != EINTR) {
      std::fprintf(stderr, "fmpc: figures: waiting for %s failed: %s\n", python.c_str(),
                   std::strerror(errno));
      return kFiguresFailed;
    }
  }
  if (forwarded) return kFiguresFailed;  // interrupted: the script said so itself
  if (!WIFEXITED(status)) {
    std::fprintf(stderr, "fmpc: figures not written: %s %s was killed by signal %d\n",
                 python.c_str(), script.c_str(), WIFSIGNALED(status) ? WTERMSIG(status) : 0);
    return kFiguresFailed;
  }
  const int code = WEXITSTATUS(status);
  switch (code) {
    case kFiguresOk: {
      std::error_code ec;
      const bool paper = options.style == "paper";
      const fs::path written = paper ? fs::path("figures") / "paper" : fs::path("report.html");
      fs::path report = fs::absolute(fs::path(results_dir) / written, ec).lexically_normal();
      if (print_report) {
        std::printf("%s: %s\n", paper ? "figures" : "report", report.string().c_str());
        std::fflush(stdout);
      }
      return kFiguresOk;
    }
    case kFiguresBadInput:
    case kFiguresMissingDeps:
      return code;  // the script printed the file/line or the install hint
    case kScriptWriteFailed:
      return kFiguresFailed;  // the script named the cause (e.g. no space left) in one line
    default:
      std::fprintf(stderr, "fmpc: figures not written: %s exited with status %d\n", script.c_str(),
                   code);
      return kFiguresFailed;
  }
}

}  // namespace fmpc::cli
