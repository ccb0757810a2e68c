// WriteFigures / FindReportScript (apps/fmpc/figures.hpp): where the script is
// looked for and the statuses of the failure paths (the success path and the
// script's messages are covered end to end by test_cli.py).
#include "figures.hpp"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "support/test_paths.hpp"

namespace fmpc::cli {
namespace {

namespace fs = std::filesystem;

// Sets an environment variable for the test's scope, restoring it afterwards.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) {
      old_ = old;
      had_ = true;
    }
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (had_) {
      ::setenv(name_, old_.c_str(), 1);
    } else {
      ::unsetenv(name_);
    }
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

 private:
  const char* name_;
  std::string old_;
  bool had_ = false;
};

fs::path TempDir(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("fmpc_figures_test_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(FindReportScript, DataDirComesFirst) {
  const fs::path root = TempDir("data_dir");
  fs::create_directories(root / "python");
  std::ofstream(root / "python" / "fmpc_report.py") << "# stand-in\n";
  ScopedEnv env("FMPC_DATA_DIR", root.string());
  EXPECT_EQ(FindReportScript(), (root / "python" / "fmpc_report.py").string());
  fs::remove_all(root);
}

TEST(FindReportScript, FallsBackToTheTreeAroundTheExecutable) {
  // build*/tests/<this test> -> <exe dir>/../.. is the source tree only for a
  // build folder inside it; compare with the real script there.
  ScopedEnv env("FMPC_DATA_DIR", TempDir("empty").string());
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  const fs::path expected =
      (exe_dir / ".." / ".." / "python" / "fmpc_report.py").lexically_normal();
  if (!fs::exists(expected)) GTEST_SKIP() << "build folder is not inside the source tree";
  EXPECT_EQ(FindReportScript(), expected.string());
  EXPECT_TRUE(
      fs::equivalent(FindReportScript(), fmpc::testing::SourceFile("python/fmpc_report.py")));
}

TEST(WriteFigures, MissingInterpreterIsAMissingDependency) {
  ScopedEnv env("FMPC_PYTHON", "/nonexistent/python3");
  EXPECT_EQ(WriteFigures(TempDir("any").string(), FigureOptions{}), kFiguresMissingDeps);
}

TEST(WriteFigures, NotAResultsFolderIsBadInput) {
  ScopedEnv env("FMPC_DATA_DIR", fmpc::testing::SourceFile(""));
  EXPECT_EQ(WriteFigures((TempDir("missing") / "nothing_here").string(), FigureOptions{}),
            kFiguresBadInput);
}

TEST(WriteFigures, InterpreterFailureIsReported) {
  ScopedEnv env("FMPC_PYTHON", "/bin/false");  // runs, exits 1
  ScopedEnv data("FMPC_DATA_DIR", fmpc::testing::SourceFile(""));
  EXPECT_EQ(WriteFigures(TempDir("false").string(), FigureOptions{}), kFiguresFailed);
}

}  // namespace
}  // namespace fmpc::cli
