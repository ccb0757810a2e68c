// Writers of the results folder (docs/outputs.md): per-run CSV and the
// metrics part of summary.json.
#pragma once

#include <span>
#include <string>

#include "fmpc/io/json.hpp"
#include "fmpc/sim/log.hpp"
#include "fmpc/sim/metrics.hpp"

namespace fmpc::io {

/// Writes rows as CSV (header from LogRow::VisitColumns) to `path`,
/// atomically. Numbers with 9 significant digits (%.9g); non-finite values as
/// "nan" so a reader sees them.
void WriteRunCsv(const std::string& path, std::span<const sim::LogRow> rows);

/// The CSV header line (without newline).
std::string RunCsvHeader();

/// Writes the metrics object with the keys of DESIGN.md §11.
void WriteMetricsJson(JsonWriter& json, const sim::Metrics& metrics);

}  // namespace fmpc::io
