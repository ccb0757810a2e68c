// Figures and report.html of a results folder, drawn by python/fmpc_report.py
// (Debian's /usr/bin/python3 with python3-matplotlib; see docs/figures.md).
// `fmpc run` and `fmpc compare` call WriteFigures after writing the CSVs and
// summary.json; `fmpc plot DIR` calls it on an existing folder.
#pragma once

#include <atomic>
#include <string>

namespace fmpc::cli {

/// Return values of WriteFigures, equal to the exit statuses of the script
/// (but for its 4, "could not write, cause printed", returned as kFiguresFailed).
inline constexpr int kFiguresOk = 0;
inline constexpr int kFiguresFailed = 1;    ///< script not found, crashed, or could not write
inline constexpr int kFiguresBadInput = 2;  ///< results folder unusable (message names file:line)
inline constexpr int kFiguresMissingDeps = 3;  ///< no python3 interpreter or no matplotlib/numpy

/// Path of python/fmpc_report.py, or "" when not found. Looked for under, in
/// this order (first hit wins): $FMPC_DATA_DIR, <exe dir>/../share/fmpc (an
/// installed fmpc), <exe dir>/../.. (build/bin -> source tree), then
/// io::DataDir() (the source tree of the build, whatever the build folder).
std::string FindReportScript();

/// What `fmpc plot` asks of the script (docs/figures.md).
struct FigureOptions {
  bool verbose = false;          ///< list the files written, with timings
  bool svg = false;              ///< also write each figure as SVG (vector); PNG only otherwise
  std::string style = "screen";  ///< "screen": the report's set; "paper": Figs. 3-8 as PDF
};

/// Runs `<python> <script> <results_dir> --quiet [--verbose] [--formats png,svg]
/// [--style paper]`, where <python> is
/// /usr/bin/python3 unless $FMPC_PYTHON names another interpreter. The script
/// writes results_dir/figures/*.png (*.svg with options.svg) and results_dir/report.html (each
/// under a temporary name, renamed when complete) and never touches the CSV
/// files or summary.json. On success prints "report: <absolute path>" on
/// stdout (style "paper": "figures: <absolute path of figures/paper>"); on failure the reason and
/// the fix (e.g. `apt-get install python3-matplotlib` or `make deps`) on stderr. Never throws.
/// print_report = false (the tool's --quiet): the "report:" line is left out.
/// `stop` (optional, the flag of interrupt.hpp): when it is set while the
/// script runs (a signal interrupted the wait), the script gets one SIGINT
/// (it removes its temporaries and exits) and is waited for.
int WriteFigures(const std::string& results_dir, const FigureOptions& options,
                 bool print_report = true, const std::atomic<bool>* stop = nullptr);

}  // namespace fmpc::cli
