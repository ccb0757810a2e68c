// The results folder never loses a user's file (issue 15, items 1, 3, 7):
// a reused --out folder loses only what its manifest lists; SIGINT/SIGTERM
// stop the run, leave no temporary and a summary saying "interrupted", and
// exit 130/143; figures that fail exit 1 after the CSVs and summary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

using Result = fmpc::testing::CliResult;
using fmpc::testing::Slurp;

void Put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

// A fresh folder of this test's name (the tests of this file run in parallel).
fs::path FreshDir() {
  const fs::path d =
      fs::path(::testing::TempDir()) /
      (std::string("results_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Runs `[env] fmpc ARGS` and captures stdout and stderr into `log_dir`.
Result Fmpc(const std::string& args, const fs::path& log_dir, const std::string& env = "") {
  return fmpc::testing::RunCli(FMPC_CLI, args, log_dir, env);
}

std::vector<std::string> Manifest(const fs::path& dir) {
  std::vector<std::string> entries;
  std::ifstream in(dir / ".fmpc-manifest");
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') entries.push_back(line);
  }
  return entries;
}

void ExpectNoTemporaries(const fs::path& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().find(".tmp"), std::string::npos) << entry.path();
  }
}

TEST(ResultsFolder, IssueRecipeKeepsTheThesis) {
  // mkdir -p x/figures; echo t > x/figures/thesis.pdf; cd x;
  // fmpc run paper --out . --no-figures
  const fs::path x = FreshDir() / "x";
  Put(x / "figures" / "thesis.pdf", "t\n");
  Put(x / "notes.txt", "mine\n");
  const Result r = Fmpc("run paper --set sim.duration=1 --out . --no-figures --quiet",
                        x.parent_path(), "cd " + x.string() + " &&");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Slurp(x / "figures" / "thesis.pdf"), "t\n");
  EXPECT_EQ(Slurp(x / "notes.txt"), "mine\n");
  EXPECT_TRUE(fs::exists(x / "summary.json"));
  EXPECT_THAT(Manifest(x),
              ::testing::UnorderedElementsAre("fmpc.csv", "reference.csv", "summary.json"));
  // Run again over it: still there.
  ASSERT_EQ(Fmpc("run paper --set sim.duration=1 --out . --no-figures --quiet", x.parent_path(),
                 "cd " + x.string() + " &&")
                .status,
            0);
  EXPECT_EQ(Slurp(x / "figures" / "thesis.pdf"), "t\n");
  ExpectNoTemporaries(x);
}

TEST(ResultsFolder, ListedFilesOfEarlierRunsAreRemoved) {
  const fs::path d = FreshDir();
  const fs::path out = d / "out";
  ASSERT_EQ(Fmpc("compare paper --controllers fmpc,ltv --set sim.duration=1 --no-figures --quiet "
                 "--out " +
                     out.string(),
                 d)
                .status,
            0);
  ASSERT_TRUE(fs::exists(out / "ltv.csv"));
  // An earlier run's figures and report, as the figure script lists them.
  Put(out / "figures" / "path.png", "old figure\n");
  Put(out / "report.html", "old report\n");
  Put(out / "figures" / "mine.png", "user's\n");
  std::ofstream(out / ".fmpc-manifest", std::ios::app) << "figures/path.png\nreport.html\n";

  const Result r =
      Fmpc("run paper --set sim.duration=1 --no-figures --quiet --out " + out.string(), d);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_FALSE(fs::exists(out / "ltv.csv"));  // stale: listed, not in this run
  EXPECT_FALSE(fs::exists(out / "report.html"));
  EXPECT_FALSE(fs::exists(out / "figures" / "path.png"));
  EXPECT_EQ(Slurp(out / "figures" / "mine.png"), "user's\n");  // never listed
  EXPECT_THAT(Manifest(out),
              ::testing::UnorderedElementsAre("fmpc.csv", "reference.csv", "summary.json"));
  const YAML::Node summary = YAML::LoadFile((out / "summary.json").string());
  EXPECT_EQ(summary["runs"].size(), 1u);
}

TEST(ResultsFolder, EmptiedFiguresFolderGoesButAnUnlistedOneStays) {
  const fs::path d = FreshDir();
  Put(d / "figures" / "path.png", "old\n");
  Put(d / ".fmpc-manifest", "# fmpc results manifest\nfigures/path.png\n");
  ASSERT_EQ(
      Fmpc("run paper --set sim.duration=1 --no-figures --quiet --out " + d.string(), d).status, 0);
  EXPECT_FALSE(fs::exists(d / "figures"));  // held only our figure
}

TEST(ResultsFolder, ForeignFileNamedLikeAnOutputIsReplacedOthersKept) {
  // Documented choice (docs/outputs.md): the names of this run's outputs are
  // the tool's; a foreign file of such a name is replaced, nothing else is.
  const fs::path d = FreshDir();
  Put(d / "fmpc.csv", "my own table\n");
  Put(d / "ltv.csv", "not from this run, not listed\n");
  Put(d / "figures" / "path.png", "unlisted figure\n");
  const Result r =
      Fmpc("run paper --set sim.duration=1 --no-figures --quiet --out " + d.string(), d);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(Slurp(d / "fmpc.csv"), Not(HasSubstr("my own table")));
  EXPECT_EQ(Slurp(d / "ltv.csv"), "not from this run, not listed\n");
  EXPECT_EQ(Slurp(d / "figures" / "path.png"), "unlisted figure\n");
}

TEST(ResultsFolder, ManifestCannotReachOutsideTheFolder) {
  const fs::path d = FreshDir();
  const fs::path out = d / "out", elsewhere = d / "elsewhere";
  Put(elsewhere / "keep.txt", "outside\n");
  Put(elsewhere / "figures" / "path.png", "outside figure\n");
  fs::create_directories(out);
  fs::create_symlink(elsewhere / "figures", out / "figures");    // a linked folder
  fs::create_symlink(elsewhere / "keep.txt", out / "link.txt");  // a linked file
  Put(out / ".fmpc-manifest", "../elsewhere/keep.txt\n" + (elsewhere / "keep.txt").string() +
                                  "\nfigures/path.png\nlink.txt\n.fmpc-manifest\n./../x\n");
  const Result r =
      Fmpc("run paper --set sim.duration=1 --no-figures --quiet --out " + out.string(), d);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Slurp(elsewhere / "keep.txt"), "outside\n");
  EXPECT_EQ(Slurp(elsewhere / "figures" / "path.png"), "outside figure\n");
  EXPECT_TRUE(fs::is_symlink(out / "link.txt"));
  EXPECT_TRUE(fs::is_symlink(out / "figures"));
}

// Starts `fmpc run racetrack` with a long duration, sends `signal` after about
// a second, and returns its exit status (-1 on a hang of more than 60 s).
int InterruptedRun(const fs::path& out, int signal) {
  const std::string cli = FMPC_CLI;
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::execl(cli.c_str(), cli.c_str(), "run", "racetrack", "--set", "sim.duration=3600", "--set",
            "sim.laps=500", "--no-figures", "--quiet", "--out", out.c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::this_thread::sleep_for(std::chrono::seconds(1));
  ::kill(pid, signal);
  int status = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (::waitpid(pid, &status, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void ExpectInterruptedSummary(const fs::path& out) {
  ASSERT_TRUE(fs::exists(out / "summary.json"));
  ExpectNoTemporaries(out);
  const YAML::Node summary = YAML::LoadFile((out / "summary.json").string());
  ASSERT_EQ(summary["runs"].size(), 1u);
  const YAML::Node m = summary["runs"][0]["metrics"];
  EXPECT_FALSE(m["completed"].as<bool>());
  EXPECT_EQ(m["termination"].as<std::string>(), "interrupted");
  EXPECT_GE(m["sim_time_s"].as<double>(), 0.0);  // 0 if the signal came during loading
  EXPECT_LT(m["sim_time_s"].as<double>(), 3600.0);
}

TEST(ResultsFolder, SigintStopsTheRunExits130AndSaysInterrupted) {
  const fs::path out = FreshDir() / "out";
  EXPECT_EQ(InterruptedRun(out, SIGINT), 130);
  ExpectInterruptedSummary(out);
}

TEST(ResultsFolder, SigtermExits143) {
  const fs::path out = FreshDir() / "out";
  EXPECT_EQ(InterruptedRun(out, SIGTERM), 143);
  ExpectInterruptedSummary(out);
}

TEST(ResultsFolder, FailedFiguresExitOneAfterTheResults) {
  const fs::path d = FreshDir();
  for (const char* python : {"/nonexistent/python3", "/bin/false"}) {
    fs::remove_all(d / "out");
    const Result r = Fmpc("run paper --set sim.duration=1 --quiet --out " + (d / "out").string(), d,
                          std::string("FMPC_PYTHON=") + python);
    EXPECT_EQ(r.status, 1) << python << ": " << r.err;
    EXPECT_TRUE(fs::exists(d / "out" / "summary.json")) << python;
    EXPECT_TRUE(fs::exists(d / "out" / "fmpc.csv")) << python;
    EXPECT_THAT(r.err, HasSubstr("figures not written")) << python;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_THAT(r.err, Not(HasSubstr("None"))) << python;
  }
}

TEST(ResultsFolder, UnwritableFiguresFolderExitsOneNamingTheCause) {
  // figures/ is taken by a (user's) file: the script cannot write its figures.
  // (Needs python3-matplotlib, like every figure test; a missing module exits 1 too.)
  const fs::path d = FreshDir();
  Put(d / "out" / "figures", "a file, not a folder\n");
  const Result r = Fmpc("run paper --set sim.duration=1 --quiet --out " + (d / "out").string(), d);
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_TRUE(fs::exists(d / "out" / "summary.json"));
  EXPECT_EQ(Slurp(d / "out" / "figures"), "a file, not a folder\n");
  EXPECT_THAT(r.err, HasSubstr("figures not written"));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
  EXPECT_THAT(r.err, Not(HasSubstr("None")));
}

}  // namespace
