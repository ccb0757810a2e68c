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

#include "support/cli_runner.hpp"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

using Result = fmpc::testing::CliResult;
using fmpc::testing::Slurp;

// Runs `fmpc ARGS` (no figures unless asked) and captures stdout and stderr.
Result Fmpc(const std::string& args, const std::string& env = "") {
  // One folder per test: ctest runs the tests of this file in parallel.
  const fs::path dir =
      fs::path(::testing::TempDir()) /
      (std::string("cli_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
  return fmpc::testing::RunCli(FMPC_CLI, args, dir, env);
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
  for (const char* f : {"fmpc_paper.csv", "ltv_paper.csv", "fmpc.csv", "ltv.csv", "reference.csv",
                        "summary.json"}) {
    EXPECT_TRUE(fs::exists(d / f)) << f;
  }
  const YAML::Node summary = YAML::LoadFile((d / "summary.json").string());
  EXPECT_EQ(summary["scenario"].as<std::string>(), "paper_clothoid");
  ASSERT_EQ(summary["runs"].size(), 4u);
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

// Issue 14: the header shows the effective scenario and echoes --set.
TEST(Cli, HeaderShowsTheEffectiveScenarioAndTheOverrides) {
  const fs::path d = FreshDir("header");
  Result r =
      Fmpc("run paper --set road.mu=0.3 --set sim.duration=1 --no-figures --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("road.mu = 0.3"));
  EXPECT_THAT(r.out, HasSubstr("overrides: road.mu=0.3 sim.duration=1"));
  EXPECT_THAT(r.out, HasSubstr("path: segments, open"));
  EXPECT_THAT(r.out, HasSubstr("expected 1.0 s simulated"));  // capped by sim.duration
  EXPECT_THAT(r.err, HasSubstr("fmpc: writing results to " + d.string()));
  r = Fmpc("run paper --controller ltv --no-figures --out " + d.string());
  EXPECT_THAT(r.out, HasSubstr("overrides: none"));
  r = Fmpc(
      "run racetrack --set path.file=tracks/Spa.csv --set sim.duration=0.5 --no-figures "
      "--out " +
      d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("tracks/Spa.csv, closed"));  // the file actually driven
  EXPECT_THAT(r.out, HasSubstr("overrides: path.file=tracks/Spa.csv sim.duration=0.5"));
  r = Fmpc("run paper --set sim.duration=1 --no-figures --quiet --out " + d.string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");  // --quiet: no header, no progress, no "writing results"
}

// Issue 14: off a terminal, progress is plain lines scaled to the expected
// simulated time (here one lap of a 20 m circle at 10 m/s: 4π s, well under
// sim.duration), never a '\r' bar. FMPC_PROGRESS_DELAY_S=0 shows the first
// line at once instead of after 2 s of wall time.
TEST(Cli, ProgressIsPlainLinesScaledToTheLapWhenNotATerminal) {
  const fs::path d = FreshDir("progress");
  fs::create_directories(d);
  const fs::path f = d / "circle.yaml";
  std::ofstream(f) << "name: circle\npath:\n  type: segments\n  closed: true\n  segments:\n"
                      "    - {type: arc, radius: 20, angle_deg: 360}\n"
                      "speed:\n  type: constant\n  v0: 10\ninitial:\n  vx: 10\n"
                      "sim:\n  duration: 600\n  laps: 1\n";
  const Result r = Fmpc("run " + f.string() + " --no-figures --out " + (d / "out").string(),
                        "FMPC_PROGRESS_DELAY_S=0 ");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("path: segments, closed, L = 125.7 m"));
  EXPECT_THAT(r.out, HasSubstr("expected 12.6 s simulated per run"));
  EXPECT_THAT(r.err, HasSubstr("fmpc: circle fmpc 0 % (0.0 / 12.6 s simulated)\n"));
  EXPECT_THAT(r.err, HasSubstr("fmpc: circle fmpc 100 % (12.6 / 12.6 s simulated)\n"));
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
}

// Issue 14: errors of values checked against the path name file, line and
// the dotted key; a closed-path table may end at L (the same as 0).
TEST(Cli, PathDependentErrorsNameFileLineAndKey) {
  const fs::path d = FreshDir("table_errors");
  fs::create_directories(d);
  const fs::path f = d / "table.yaml";
  const std::string circle =
      "name: table\n"                                                        // 1
      "path:\n"                                                              // 2
      "  type: segments\n"                                                   // 3
      "  closed: true\n"                                                     // 4
      "  segments:\n"                                                        // 5
      "    - {type: arc, radius: 20, angle_deg: 360}\n"                      // 6
      "initial:\n"                                                           // 7
      "  vx: 10\n"                                                           // 8
      "sim:\n"                                                               // 9
      "  duration: 0.5\n"                                                    // 10
      "speed:\n"                                                             // 11
      "  type: table\n"                                                      // 12
      "  table_s:\n"                                                         // 13
      "    - 0\n"                                                            // 14
      "    - 50\n"                                                           // 15
      "    - 100\n";                                                         // 16
  std::ofstream(f) << circle << "    - 126\n  table_v: [10, 11, 12, 10]\n";  // 17, 18
  Result r = Fmpc("run " + f.string() + " --no-figures --out " + (d / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("table.yaml:17: speed.table_s[3]: expected a station in [0, "
                               "125.66370614359172] (closed path; L is 0 again), got 126"));
  std::ofstream(f, std::ios::trunc) << circle << "    - 125.66370614359172\n"
                                    << "  table_v: [10, 11, 12, 10]\n";
  r = Fmpc("run " + f.string() + " --no-figures --out " + (d / "out").string());
  EXPECT_EQ(r.status, 0) << r.err;  // a station at L: the lap's start again
  r = Fmpc("run " + f.string() + " --set speed.table_v.3=11 --no-figures --out " +
           (d / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("--set speed.table_v.3=11: speed.table_v[3]: expected the speed "
                               "at s = 0"));
  std::ofstream(f, std::ios::trunc) << circle << "  table_v:\n    - 10\n    - 11\n";
  r = Fmpc("run " + f.string() + " --no-figures --out " + (d / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("table.yaml:17: speed.table_v: expected 3 speeds"));
}

// Issue 14: a name that is not shipped gets the closest shipped one and the list.
TEST(Cli, UnknownShippedNamesSuggestTheClosestAndListTheShipped) {
  Result r = Fmpc("run paper --set vehicle=bmw320i");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("got 'bmw320i'; did you mean 'bmw_320i'?; shipped vehicles: "
                               "bmw_320i, c_class"));
  r = Fmpc("run racetrack --set path.file=Nurburgring");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("path.file: expected an existing file"));
  EXPECT_THAT(r.err, HasSubstr("shipped tracks: Hockenheim, Monza, Silverstone, Spa"));
  EXPECT_THAT(r.err, ::testing::Not(HasSubstr("did you mean")));  // nothing close
  r = Fmpc("run racetrack --set path.file=monza");
  EXPECT_THAT(r.err, HasSubstr("did you mean 'Monza'?"));
  r = Fmpc("run papr");
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("did you mean 'paper'?; shipped scenarios: double_lane_change"));
}

// Issue 14: a shipped name written in a scenario file (not --set) is located
// at its line too; a path file's errors name that file and line, and the keys
// checked against it name the scenario's line and the path. prefix.
TEST(Cli, NamesAndPathFilesInAScenarioNameFileAndLine) {
  const fs::path d = FreshDir("path_file_errors");
  fs::create_directories(d);
  const std::string segments =
      "path:\n  type: segments\n  segments:\n    - {type: line, length: 50}\n";
  std::ofstream(d / "v.yaml") << "name: v\nvehicle: bmw320i\n" << segments;
  Result r = Fmpc("run " + (d / "v.yaml").string() + " --no-figures --out " + (d / "o").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("v.yaml:2: vehicle.file: expected an existing file"));
  EXPECT_THAT(r.err, HasSubstr("did you mean 'bmw_320i'?"));
  std::ofstream(d / "t.yaml") << "name: t\npath:\n  type: track\n  file: Nurburgring\n";
  r = Fmpc("run " + (d / "t.yaml").string() + " --no-figures --out " + (d / "o").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("t.yaml:4: path.file: expected an existing file"));
  EXPECT_THAT(r.err, HasSubstr("shipped tracks: Hockenheim, Monza"));

  std::ofstream(d / "w.csv") << "x,y,width\n0,0,6\n10,0,6\n20,1,6\n30,3,6\n";
  const std::string w = "name: w\npath:\n  type: waypoints\n  file: w.csv\n";  // 1-4
  std::ofstream(d / "w.yaml") << w << "  width_left: 3\n";                     // 5
  r = Fmpc("run " + (d / "w.yaml").string() + " --no-figures --out " + (d / "o").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("w.yaml:5: path.width_left: expected 0 (the corridor comes from "
                               "the widths in"));
  std::ofstream(d / "w.csv", std::ios::trunc) << "x,y,width\n0,0,6\n10,0,6\n20,1,wide\n";
  r = Fmpc("run " + (d / "w.yaml").string() + " --no-figures --out " + (d / "o").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_THAT(r.err, HasSubstr("w.csv:4: width: expected a number, got 'wide'"));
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
