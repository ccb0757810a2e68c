// fmpc qp FILE [--solver NAME] [--json] (DESIGN.md §11, docs/qp.md): solves
// one QP of the plain-text format of data/maros_meszaros/txt/ cold and prints
// status, objective (with the constant r), iterations and solve time.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.hpp"
#include "fmpc/common/error.hpp"
#include "fmpc/io/json.hpp"
#include "fmpc/qp/problem_file.hpp"

namespace fmpc::cli {
namespace {

struct QpArgs {
  std::string file;
  std::string solver = "active_set";
  bool json = false;
};

qp::QpSolverKind ParseSolver(std::string name) {
  std::replace(name.begin(), name.end(), '-', '_');
  for (const auto& [key, kind] : qp::QpSettings::kSolverNames) {
    if (name == key) return kind;
  }
  ThrowInputError({"", 0, "--solver"}, "active_set, interior_point or dual_active_set",
                  Quoted(name));
}

int Execute(const QpArgs& args) {
  qp::QpSettings settings;
  settings.solver = ParseSolver(args.solver);
  const qp::QpProblem problem = qp::ReadQpProblemFile(args.file);
  const qp::QpProblemSolution sol = qp::SolveQpProblem(problem, settings);
  const qp::QpSummary& s = sol.summary;
  if (args.json) {
    io::JsonWriter json;
    json.BeginObject()
        .Field("status", qp::ToString(s.status))
        .Field("objective", sol.objective)
        .Field("iterations", s.iterations)
        .Field("solve_time_us", s.solve_time_us);
    json.Key("x").BeginArray();
    for (Eigen::Index i = 0; i < sol.x.size(); ++i) json.Value(sol.x(i));
    json.EndArray().EndObject();
    std::printf("%s\n", json.str().c_str());
    return 0;
  }
  std::printf("problem          %s (n = %d, m = %d)\n", problem.name.c_str(), problem.n(),
              problem.m());
  std::printf("solver           %s\n",
              ChoiceToName(settings.solver, std::span(qp::QpSettings::kSolverNames)));
  std::printf("status           %s\n", qp::ToString(s.status));
  std::printf("objective        %.12g\n", sol.objective);
  std::printf("iterations       %d (outer %d)\n", s.iterations, s.outer_iterations);
  std::printf("solve_time_us    %.1f\n", s.solve_time_us);
  std::printf("primal_residual  %.3g\n", s.primal_residual);
  std::printf("dual_residual    %.3g\n", s.dual_residual);
  std::printf("complementarity  %.3g\n", s.complementarity);
  return 0;
}

const CommandRegistrar kQp({
    .name = "qp",
    .setup =
        [](CLI::App& sub) {
          auto args = std::make_shared<QpArgs>();
          sub.add_option("file", args->file, "QP problem file (format of data/maros_meszaros/txt)")
              ->required();
          sub.add_option("--solver", args->solver, "active_set | interior_point | dual_active_set")
              ->capture_default_str();
          sub.add_flag("--json", args->json,
                       "print one JSON object: status, objective, iterations, solve_time_us, x");
          return std::function<int()>([args] { return Execute(*args); });
        },
    .help = "solve one QP problem file with fmpc's QP solver",
    .order = 50,
});

}  // namespace
}  // namespace fmpc::cli
