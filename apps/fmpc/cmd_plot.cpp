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
          auto options = std::make_shared<FigureOptions>();
          sub.add_option("DIR", *dir, "results folder written by `fmpc run` or `fmpc compare`")
              ->required();
          sub.add_flag("-v,--verbose", options->verbose, "list the files written, with timings");
          sub.add_flag("--svg", options->svg, "also write every figure as SVG (vector)");
          sub.add_option("--style", options->style,
                         "screen: the report's figures; paper: Figs. 3-8 of two controllers, "
                         "3.5 in wide, serif, PDF in DIR/figures/paper")
              ->check(CLI::IsMember({"screen", "paper"}))
              ->default_str("screen");
          return std::function<int()>([dir, options] { return WriteFigures(*dir, *options); });
        },
    .help = "regenerate the figures and report.html of a results folder from its CSV files",
    .order = 50,
}};

}  // namespace
}  // namespace fmpc::cli
