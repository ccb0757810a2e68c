// Writers of the results folder (docs/outputs.md): per-run log (CSV or npz)
// and the metrics part of summary.json. Library fmpc::scenario (above fmpc::sim, so
// that fmpc::io does not link the simulator), namespace fmpc::io.
#pragma once

#include <span>
#include <string>

#include "fmpc/io/json.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/metrics.hpp"
#include "fmpc/sim/runner.hpp"
#include "fmpc/sim/scenario.hpp"

namespace fmpc::io {

/// The per-run log's format (`--log-format`).
enum class LogFormat {
  kCsv,  ///< <controller>.csv, one text row per logged step
  kNpz,  ///< <controller>.npz, numpy's archive: one array per CSV column (npz.hpp)
};
inline constexpr ChoiceName<LogFormat> kLogFormatNames[] = {{"csv", LogFormat::kCsv},
                                                            {"npz", LogFormat::kNpz}};

/// What a results folder holds besides summary.json.
struct ResultsOptions {
  LogFormat log_format = LogFormat::kCsv;
  bool summary_only = false;  ///< summary.json (and the manifest) only: no logs, no reference.csv
};

/// A run's log file name in the folder ("<controller>.csv" or ".npz"); "" with
/// summary_only.
[[nodiscard]] std::string LogFileName(const sim::RunOutput& run, const ResultsOptions& options);

/// Writes rows as .npz (one array per CSV column, named like it: float64
/// "<f8", int32 "<i4", status as a fixed-width unicode "<U..." array) to
/// `path`, atomically.
void WriteRunNpz(const std::string& path, std::span<const sim::LogRow> rows);

/// Writes rows as CSV (header from LogRow::VisitFields) to `path`,
/// atomically. Numbers with 9 significant digits (%.9g); non-finite values as
/// "nan" so a reader sees them.
void WriteRunCsv(const std::string& path, std::span<const sim::LogRow> rows);

/// The CSV header line (without newline).
std::string RunCsvHeader();

/// Writes the metrics object with the keys of DESIGN.md §11.
void WriteMetricsJson(JsonWriter& json, const sim::Metrics& metrics);

/// reference.csv (docs/outputs.md), atomically.
void WriteReferenceCsv(const std::string& path, std::span<const sim::ReferenceRow> rows);

/// summary.json (docs/outputs.md): scenario, effective settings (vehicle
/// included) and the metrics of each run, atomically. Each run names its log:
/// "csv" or "npz" (the file name), neither with summary_only.
void WriteSummaryJson(const std::string& path, const sim::Scenario& scenario,
                      std::span<const sim::RunOutput> runs, const ResultsOptions& options = {});

/// The manifest of a results folder: `dir/.fmpc-manifest`, one path per line
/// relative to `dir` ('#' lines are comments), naming every file fmpc (and
/// its figure script) wrote there. Written atomically.
inline constexpr const char* kManifestName = ".fmpc-manifest";

/// Writes a whole results folder: the log per run (<controller>.csv or .npz,
/// none with options.summary_only), reference.csv (not with summary_only),
/// summary.json and the manifest. Creates `dir` if needed. A reused folder
/// first loses its summary.json, then exactly the files its manifest lists
/// (an earlier run's CSVs, report.html and figures, so the folder describes
/// only these runs), and only those that are regular files reached through
/// real folders of `dir` (an entry that is absolute, holds "..", or passes a
/// symbolic link is ignored); a folder such an entry lay in (figures/) is
/// removed only when left empty. Every other file stays untouched; a file
/// named like one of this run's outputs (e.g. a foreign `fmpc.csv`) is
/// replaced. Throws std::runtime_error if it cannot write.
void WriteResults(const std::string& dir, const sim::ScenarioRunner& runner,
                  std::span<const sim::RunOutput> runs, const ResultsOptions& options = {});

}  // namespace fmpc::io
