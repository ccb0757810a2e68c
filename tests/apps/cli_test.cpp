// The command-line contract of DESIGN.md §11: exit statuses, messages that
// name the key, the results folder, nothing half-written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

struct Result {
  int status = -1;
  std::string out, err;
};

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs `fmpc ARGS` (no figures unless asked) and captures stdout and stderr.
Result Fmpc(const std::string& args) {
  // One folder per test: ctest runs the tests of this file in parallel.
  const fs::path dir =
      fs::path(::testing::TempDir()) /
      (std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(dir);
  const fs::path out = dir / "stdout", err = dir / "stderr";
  const std::string cmd =
      std::string(FMPC_CLI) + " " + args + " >" + out.string() + " 2>" + err.string();
  const int raw = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

fs::path FreshDir(const std::string& name) {
  const fs::path d = fs::path(::testing::TempDir()) / name;
  fs::remove_all(d);
  return d;
}

TEST(Cli, CompareWritesTheResultsFolder) {
  const fs::path d = FreshDir("compare");
  const Result r =
      Fmpc("compare paper_clothoid --set sim.duration=1 --no-figures --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("rms_lateral_error_m"));
  for (const char* f : {"fmpc.csv", "fmpc_held.csv", "ltv.csv", "reference.csv", "summary.json"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  const YAML::Node summary = YAML::LoadFile((d / "summary.json").string());
  EXPECT_EQ(summary["scenario"].as<std::string>(), "paper_clothoid");
  ASSERT_EQ(summary["runs"].size(), 3u);
  const YAML::Node m = summary["runs"][0]["metrics"];
  for (const char* key : {"rms_lateral_error_m", "max_lateral_error_m", "rms_heading_error_rad",
                          "max_heading_error_rad", "rms_speed_error_mps", "max_speed_error_mps",
                          "peak_vy_ratio", "peak_yaw_rate_ratio", "rms_steer_rate_radps",
                          "rms_torque_rate_nmps", "solve_time_us", "qp_iterations", "qp_failures",
                          "fallbacks", "completed", "distance_m", "sim_time_s", "wall_time_s"}) {
    EXPECT_TRUE(m[key].IsDefined()) << key;
  }
  for (const char* key : {"mean", "p50", "p99", "max"}) EXPECT_TRUE(m["solve_time_us"][key]);
  EXPECT_TRUE(m["completed"].as<bool>());
  EXPECT_EQ(summary["settings"]["sim"]["duration"].as<double>(), 1.0);  // --set took effect
  // No temporary files are left behind.
  for (const auto& entry : fs::directory_iterator(d)) {
    EXPECT_EQ(entry.path().string().find(".tmp-"), std::string::npos) << entry.path();
  }
}

TEST(Cli, BadSetValueExitsTwoNamingTheKeyAndWritesNothing) {
  const fs::path d = FreshDir("bad_set");
  const Result r = Fmpc("run paper --set road.mu=abc --out " + d.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("road.mu"));
  EXPECT_THAT(r.err, HasSubstr("expected a number"));
  EXPECT_THAT(r.err, HasSubstr("'abc'"));
  EXPECT_FALSE(fs::exists(d));
}

TEST(Cli, UnknownKeysAndValuesOutOfRangeExitTwo) {
  Result r = Fmpc("run paper --set road.grip=1");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("road.grip"));
  r = Fmpc("run paper --set controller.horizon.control_steps=20");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("control_steps"));
  r = Fmpc("run paper --set vehicle.mass=-3");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("vehicle.mass"));
  r = Fmpc("run paper --controller warp");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--controller"));
  r = Fmpc("run /nonexistent/scenario.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("/nonexistent/scenario.yaml"));
  r = Fmpc("run racetrack --set path.file=/nonexistent/track.csv");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("path.file"));
}

TEST(Cli, ScenarioFileErrorsNameFileAndLine) {
  const fs::path d = FreshDir("bad_file");
  fs::create_directories(d);
  const fs::path f = d / "broken.yaml";
  std::ofstream(f) << "name: broken\nroad:\n  mu: 1.0\n  muu: 2\n";
  Result r = Fmpc("run " + f.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("broken.yaml:4"));
  EXPECT_THAT(r.err, HasSubstr("road.muu"));
  std::ofstream(f) << "name: broken\nroad: [unclosed\n";
  r = Fmpc("run " + f.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("broken.yaml:"));
  std::ofstream(f) << "speed:\n  v0: .nan\n";
  r = Fmpc("run " + f.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("speed.v0"));
}

// Issue 15 items 2, 5, 6, 8 end to end: exit 2 and nothing written.
// Input is bounded (issue 15 item 4): special files and oversized QP
// dimensions exit 2 at once, naming the file and the limit.
TEST(Cli, SpecialFilesAndOversizedInputExitTwo) {
  Result r = Fmpc("qp /dev/zero");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("/dev/zero: expected a regular QP problem file"));
  const fs::path d = FreshDir("big_qp");
  fs::create_directories(d);
  std::ofstream(d / "big.txt") << "name BIG\nn 100000\nm 0\nbound_rows 0\nr 0\n";
  r = Fmpc("qp " + (d / "big.txt").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("big.txt:3: m: expected n + m <= 5000"));
  r = Fmpc("run " + d.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr(d.string()));
}

TEST(Cli, BadInputTextAndStartExitTwoAndWriteNothing) {
  const fs::path d = FreshDir("bad_text");
  Result r = Fmpc("run paper --set description=$(printf 'caf\\351') --out " + d.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--set: description: expected a value in UTF-8"));
  r = Fmpc("run paper --set road.mu=$(printf '\\033[2J') --out " + d.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("got '\\x1b[2J'"));
  EXPECT_EQ(r.err.find('\x1b'), std::string::npos);
  r = Fmpc(
      "run paper --set initial.e=50 --set path.width_left=0 --set path.width_right=0 "
      "--set sim.max_lateral_error=100 --out " +
      d.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("initial.s, initial.e: expected a start that projects"));
  fs::create_directories(d);
  const fs::path f = d / "two.yaml";
  std::ofstream(f) << "name: two\ndescription: \"caf\xE9\"\n";
  r = Fmpc("run " + f.string() + " --out " + (d / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("two.yaml:2: expected text in UTF-8"));
  std::ofstream(f, std::ios::trunc) << "name: two\n---\nroad: {mu: 0.1}\n";
  r = Fmpc("run " + f.string() + " --out " + (d / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("two.yaml:2: expected one YAML document"));
  EXPECT_FALSE(fs::exists(d / "out"));
}

TEST(Cli, DivergedRunStillWritesItsSummaryAndExitsZero) {
  const fs::path d = FreshDir("diverged");
  const Result r =
      Fmpc("run paper --controller ltv --set road.mu=0.1 --no-figures --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  const YAML::Node summary = YAML::LoadFile((d / "summary.json").string());
  EXPECT_FALSE(summary["runs"][0]["metrics"]["completed"].as<bool>());
  EXPECT_NE(summary["runs"][0]["metrics"]["termination"].as<std::string>(), "finished");
}

TEST(Cli, OpenLoopAndScenarioList) {
  const fs::path d = FreshDir("open_loop");
  const Result r = Fmpc(
      "run step_steer --controller open-loop --set maneuver.steer_deg=2 "
      "--set initial.vx=15 --no-figures --out " +
      d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::exists(d / "open_loop.csv"));
  const Result list = Fmpc("scenarios");
  EXPECT_EQ(list.status, 0);
  for (const char* name : {"paper", "paper_clothoid", "double_lane_change", "low_mu_curve",
                           "racetrack", "step_steer"}) {
    EXPECT_THAT(list.out, HasSubstr(name));
  }
}

}  // namespace
