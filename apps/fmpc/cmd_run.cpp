// fmpc run, fmpc compare, fmpc scenarios (DESIGN.md §11, docs/cli.md).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "commands.hpp"
#include "figures.hpp"
#include "fmpc/common/error.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/scenario/results.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"
#include "interrupt.hpp"
#include "progress.hpp"

namespace fmpc::cli {
namespace {

struct RunArgs {
  std::string scenario = "paper";
  std::string controller = "fmpc";
  std::string controllers = "fmpc_paper,ltv_paper,fmpc,ltv";
  std::string out;
  std::vector<std::string> sets;
  bool no_figures = false;
  bool quiet = false;
  io::ResultsOptions results;  // --log-format, --summary-only
};

// A --controller name as the runner knows it ("open-loop" also accepted).
std::string ParseName(std::string name, const char* key) {
  std::replace(name.begin(), name.end(), '-', '_');
  const auto names = sim::RunNames();
  if (std::find(names.begin(), names.end(), name) != names.end()) return name;
  std::string list;
  for (const std::string_view n : names) list += (list.empty() ? "" : ", ") + std::string(n);
  ThrowInputError({"", 0, key}, "one of " + list + " (open-loop also accepted)", Quoted(name));
}

std::vector<std::string> ParseNames(const std::string& list) {
  std::vector<std::string> names;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string name = list.substr(start, comma - start);
    if (!name.empty()) {
      std::string parsed = ParseName(name, "--controllers");
      if (std::find(names.begin(), names.end(), parsed) == names.end()) names.push_back(parsed);
    }
    start = comma + 1;
  }
  if (names.empty()) {
    ThrowInputError({"", 0, "--controllers"}, "a comma-separated list of controllers",
                    "'" + list + "'");
  }
  return names;
}

std::string Cell(double v) {
  char buf[32];
  const double a = std::abs(v);
  std::snprintf(buf, sizeof(buf), "%.*f", a >= 100 ? 1 : (a >= 1 ? 3 : 5), v);
  return buf;
}

// Collects one run's metrics as (name, text) rows in Metrics::VisitFields
// order (a read-only visitor); statistics as p50, p99 and max.
struct MetricRows {
  std::vector<std::pair<std::string, std::string>> rows;
  void Section(const char* key, const sim::Statistics& s) {
    rows.emplace_back(std::string(key) + ".p50", Cell(s.p50));
    rows.emplace_back(std::string(key) + ".p99", Cell(s.p99));
    rows.emplace_back(std::string(key) + ".max", Cell(s.max));
  }
  void Field(const char* key, const std::string& v, const FieldSpec&) { rows.emplace_back(key, v); }
  void Field(const char* key, const bool& v, const FieldSpec&) {
    rows.emplace_back(key, v ? "yes" : "no");
  }
  void Field(const char* key, const int& v, const FieldSpec&) {
    rows.emplace_back(key, std::to_string(v));
  }
  void Field(const char* key, const double& v, const FieldSpec&) {
    rows.emplace_back(key, Cell(v));
  }
  template <class E, std::size_t N>
  void Choice(const char* key, const E& v, std::span<const ChoiceName<E>, N> names,
              const FieldSpec&) {
    rows.emplace_back(key, ChoiceToName(v, names));
  }
};

// Metrics table: one row per metric, one column per run.
void PrintTable(const std::vector<sim::RunOutput>& runs) {
  std::vector<MetricRows> columns(runs.size());
  for (std::size_t r = 0; r < runs.size(); ++r) fmpc::VisitFields(runs[r].metrics, columns[r]);
  std::printf("%-24s", "metric");
  for (const auto& run : runs) std::printf(" %14s", run.controller.c_str());
  std::printf("\n");
  for (std::size_t i = 0; !columns.empty() && i < columns[0].rows.size(); ++i) {
    std::printf("%-24s", columns[0].rows[i].first.c_str());
    for (const MetricRows& c : columns) std::printf(" %14s", c.rows[i].second.c_str());
    std::printf("\n");
  }
}

// The simulated time a run is expected to take [s], the progress scale: a
// closed path with sim.laps drives laps x L, an open path from initial.s to its
// end, each at the reference speed (the time integral of ds / v_r over the
// reference.csv table); capped by sim.duration, which also bounds a closed path
// without laps.
double ExpectedSimTime(const sim::ScenarioRunner& runner) {
  const sim::Scenario& sc = runner.scenario();
  const geometry::Path& path = runner.reference().path();
  const double distance =
      path.closed() ? sc.sim.laps * path.length() : std::max(path.length() - sc.initial.s, 0.0);
  if (distance <= 0.0) return sc.sim.duration;
  const std::vector<sim::ReferenceRow> rows = runner.ReferenceTable();
  double lap_time = 0.0, lap_from = path.closed() ? 0.0 : sc.initial.s;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double a = std::max(rows[i - 1].s, lap_from), b = rows[i].s;
    const double v = 0.5 * (rows[i - 1].v_ref + rows[i].v_ref);
    if (b > a) lap_time += v > 1e-3 ? (b - a) / v : sc.sim.duration;
  }
  const double time = path.closed() ? lap_time * sc.sim.laps : lap_time;
  return std::isfinite(time) && time > 0.0 ? std::min(time, sc.sim.duration) : sc.sim.duration;
}

// The header: the effective scenario (after --set) and the overrides echoed.
void PrintHeader(const sim::ScenarioRunner& runner, const std::vector<std::string>& sets,
                 double expected) {
  const sim::Scenario& sc = runner.scenario();
  const geometry::Path& path = runner.reference().path();
  std::printf("scenario: %s  (%s)\n", sc.name.c_str(), sc.description.c_str());
  std::string where = sc.path.file.empty() ? "" : " " + sc.path.file;
  std::printf("  path: %s%s, %s, L = %.1f m; speed: %s; vehicle: %s; road.mu = %g\n",
              ChoiceToName(sc.path.type, std::span(geometry::kPathTypeNames)), where.c_str(),
              path.closed() ? "closed" : "open", path.length(),
              ChoiceToName(sc.speed.type, std::span(geometry::kSpeedTypeNames)),
              sc.vehicle_file.c_str(), sc.road.mu);
  std::printf("  sim: duration %g s, laps %g, expected %.1f s simulated per run\n", sc.sim.duration,
              sc.sim.laps, expected);
  std::string list;
  for (const std::string& s : sets) list += (list.empty() ? "" : " ") + s;
  std::printf("  overrides: %s\n", list.empty() ? "none" : list.c_str());
  std::fflush(stdout);
}

// Exit status (docs/cli.md): 0 done; 1 figures requested but not written (the
// CSVs and summary.json are complete); 130/143 interrupted by SIGINT/SIGTERM
// (the runs so far are written, the summary says "interrupted"). Input errors
// (2) and write errors (1) are thrown to main.
int Execute(const RunArgs& args, const std::vector<std::string>& names) {
  CatchInterrupts();
  const sim::Scenario scenario = io::LoadScenario(args.scenario, args.sets);
  const sim::ScenarioRunner runner = [&] {
    try {
      return sim::ScenarioRunner(scenario);
    } catch (const InputError& e) {
      io::LocateScenarioError(args.scenario, args.sets, e);  // adds the file and line
    }
  }();
  for (const std::string& name : names) runner.Check(name);  // all before any run
  const std::string dir = args.out.empty() ? "out/" + scenario.name : args.out;
  std::vector<sim::RunOutput> runs;
  const double expected = ExpectedSimTime(runner);
  if (!args.quiet) PrintHeader(runner, args.sets, expected);
  // One progress indicator per run (none with --quiet; a bar on a terminal,
  // plain lines elsewhere, once the run has taken a couple of seconds):
  // simulated time done out of the expected time.
  const std::atomic<bool>& stop = StopRequested();
  for (const std::string& name : names) {
    ProgressBar::Options options;
    if (args.quiet) options.stream = nullptr;
    if (const char* delay = std::getenv("FMPC_PROGRESS_DELAY_S")) {
      options.delay_s = std::strtod(delay, nullptr);  // docs/cli.md; for tests and logs
    }
    ProgressBar bar(scenario.name + " " + name, expected, options);
    runs.push_back(runner.Run(
        name, [&bar, expected](double t, double) { bar.Update(std::min(t, expected)); }, &stop));
    bar.Finish();
    if (stop.load()) break;  // the runs not started are left out
  }
  if (!args.quiet) std::fprintf(stderr, "fmpc: writing results to %s...\n", dir.c_str());
  io::WriteResults(dir, runner, runs, args.results);
  if (!args.quiet) {
    PrintTable(runs);
    std::printf("results: %s\n", dir.c_str());
  }
  if (const int interrupted = InterruptExitCode(); interrupted != 0) {
    std::fflush(stdout);
    std::fprintf(stderr,
                 "fmpc: interrupted (signal %d): results so far in %s (summary.json: "
                 "\"termination\": \"interrupted\"), figures not drawn\n",
                 interrupted - 128, dir.c_str());
    return interrupted;
  }
  if (args.no_figures || args.results.summary_only) return 0;
  if (!args.quiet) std::fprintf(stderr, "fmpc: drawing figures in %s...\n", dir.c_str());
  const int figures = WriteFigures(dir, FigureOptions{}, !args.quiet, &stop);
  if (const int interrupted = InterruptExitCode(); interrupted != 0) return interrupted;
  return figures == kFiguresOk ? 0 : 1;  // WriteFigures named the cause
}

void AddCommon(CLI::App& sub, RunArgs& args) {
  sub.add_option("scenario", args.scenario, "scenario YAML file or shipped scenario name")
      ->capture_default_str();
  sub.add_option("--out", args.out, "results folder (default out/<scenario>)");
  sub.add_option("--set", args.sets, "override a scenario value by its dotted key: KEY=VALUE")
      ->allow_extra_args(false);
  sub.add_flag("--no-figures", args.no_figures, "write the logs and summary.json only");
  sub.add_flag("--summary-only", args.results.summary_only,
               "write summary.json only: no logs, no reference.csv, no figures");
  std::vector<std::string> formats;
  for (const auto& [name, format] : io::kLogFormatNames) formats.emplace_back(name);
  sub.add_option_function<std::string>(
         "--log-format",
         [&args](const std::string& name) {
           for (const auto& [n, format] : io::kLogFormatNames) {
             if (name == n) args.results.log_format = format;
           }
         },
         "per-run log: csv (<controller>.csv, default) or npz (numpy archive <controller>.npz)")
      ->check(CLI::IsMember(formats));
  sub.add_flag("--quiet", args.quiet, "print nothing but errors");
}

const CommandRegistrar kRun({
    .name = "run",
    .setup =
        [](CLI::App& sub) {
          auto args = std::make_shared<RunArgs>();
          AddCommon(sub, *args);
          sub.add_option(
                 "--controller", args->controller,
                 "fmpc | ltv | fmpc_paper | fmpc_paper_held | ltv_paper | nmpc_rti | open-loop")
              ->capture_default_str();
          return std::function<int()>(
              [args] { return Execute(*args, {ParseName(args->controller, "--controller")}); });
        },
    .help = "run one controller (or the open-loop manoeuvre) on a scenario",
    .order = 10,
});

const CommandRegistrar kCompare({
    .name = "compare",
    .setup =
        [](CLI::App& sub) {
          auto args = std::make_shared<RunArgs>();
          AddCommon(sub, *args);
          sub.add_option("--controllers", args->controllers,
                         "comma-separated list of fmpc, ltv, fmpc_paper, fmpc_paper_held, "
                         "ltv_paper, nmpc_rti, open-loop")
              ->capture_default_str();
          return std::function<int()>(
              [args] { return Execute(*args, ParseNames(args->controllers)); });
        },
    .help = "run several controllers on one scenario and compare their metrics",
    .order = 20,
});

const CommandRegistrar kScenarios({
    .name = "scenarios",
    .setup =
        [](CLI::App&) {
          return std::function<int()>([] {
            for (const auto& info : io::ListScenarios()) {
              std::printf("%-18s %s\n", info.name.c_str(), info.description.c_str());
            }
            return 0;
          });
        },
    .help = "list the shipped scenarios",
    .order = 30,
});

const CommandRegistrar kKeys({
    .name = "keys",
    .setup =
        [](CLI::App&) {
          return std::function<int()>([] {
            std::fputs(io::ScenarioKeysMarkdown().c_str(), stdout);
            return 0;
          });
        },
    .help = "print the reference of every scenario key (Markdown)",
    .order = 40,
});

}  // namespace
}  // namespace fmpc::cli
