// fmpc plot DIR: regenerate DIR/figures/ and DIR/report.html from the CSV
// files and summary.json of a results folder (docs/figures.md).
#include <memory>
#include <string>

#include "commands.hpp"
#include "figures.hpp"

namespace fmpc::cli {
namespace {

const CommandRegistrar kPlotCommand{Command{
    .name = "plot",
    .setup =
        [](CLI::App& sub) {
          auto dir = std::make_shared<std::string>();
          auto verbose = std::make_shared<bool>(false);
          sub.add_option("DIR", *dir, "results folder written by `fmpc run` or `fmpc compare`")
              ->required();
          sub.add_flag("-v,--verbose", *verbose, "list the files written, with timings");
          return std::function<int()>([dir, verbose] { return WriteFigures(*dir, *verbose); });
        },
    .help = "regenerate the figures and report.html of a results folder from its CSV files",
    .order = 50,
}};

}  // namespace
}  // namespace fmpc::cli
