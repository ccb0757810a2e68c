// Runs the fmpc command-line tool from a test and captures what it printed.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace fmpc::testing {

struct CliResult {
  int status = -1;  ///< exit status; -1 when the tool did not exit normally
  std::string out, err;
};

/// The whole text of the file at p ("" if it cannot be read).
inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `[prefix] cli ARGS` in a shell, stdout and stderr captured into
/// log_dir/stdout and log_dir/stderr. `prefix` is shell text put before the
/// command (environment assignments, `cd DIR &&`).
inline CliResult RunCli(const std::string& cli, const std::string& args,
                        const std::filesystem::path& log_dir, const std::string& prefix = "") {
  std::filesystem::create_directories(log_dir);
  const std::filesystem::path out = log_dir / "stdout", err = log_dir / "stderr";
  const std::string cmd =
      prefix + " " + cli + " " + args + " >" + out.string() + " 2>" + err.string();
  const int raw = std::system(cmd.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

}  // namespace fmpc::testing
