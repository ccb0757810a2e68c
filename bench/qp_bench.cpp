// QP solver speed (docs/qp.md §6), with ALGLIB's dense QP solvers side by side.
//
//   BM_Qp/<LIPMWALK|WHLIPBAL>/<solver>[_cold|_shifted|_new_hessian]   the 30-step
//       MPC sequences, one solve per iteration (warm-started from the previous
//       step unless _cold; _shifted: explicit warm start from the previous
//       active set moved by one horizon stage; _new_hessian: SetHessian +
//       SetConstraints + Solve per step, the LTV case, all inside the timed
//       loop, p50/p90 cover Solve only). Counters p50_us / p90_us are the
//       distribution of QpSummary::solve_time_us.
//   BM_Qp/<Maros–Mészáros name>/<solver>   cold solve incl. SetHessian (factorisation).
//   BM_QpSetup/<HS21|HS35|HS118|DUAL1>/new_object   the same with a new QpSolver each time
//       (one heap block); /callers_memory: each new QpSolver in one reused buffer (no heap).
//   BM_QpSetup/identity/5000   n = 5000, H = I, one row: constructor to solution, once.
//   BM_AlglibQp/<problem>/<denseaul|bleic|denseipm>   the same problems through
//       ALGLIB's minqp (state created per solve for the Maros–Mészáros set,
//       reused with the previous x as starting point for the sequences).
// Every benchmark checks its objective against the reference and reports the
// relative error as counter rel_err (and fails when a solver does not solve).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "fmpc/qp/problem_file.hpp"

#if FMPC_HAVE_ALGLIB
#include <optimization.h>
#endif

namespace {

using fmpc::qp::QpProblem;
using fmpc::qp::QpSettings;
using fmpc::qp::QpSolver;
using fmpc::qp::QpSolverKind;
using fmpc::qp::QpStatus;
using fmpc::qp::QpSummary;

const char* const kMarosMeszaros[] = {
    "CVXQP1_S", "CVXQP2_S", "CVXQP3_S", "DPKLO1",   "DUAL1",    "DUAL2",   "DUAL3",   "DUAL4",
    "DUALC1",   "DUALC2",   "DUALC5",   "DUALC8",   "GENHS28",  "HS118",   "HS21",    "HS268",
    "HS35",     "HS35MOD",  "HS51",     "HS52",     "HS53",     "HS76",    "KSIP",    "LOTSCHD",
    "QADLITTL", "QAFIRO",   "QISRAEL",  "QPCBLEND", "QPCBOEI2", "QPTEST",  "QRECIPE", "QSC205",
    "QSCAGR7",  "QSHARE2B", "S268",     "TAME",     "VALUES",   "ZECEVIC2"};

std::string DataFile(const std::string& relative) {
  return std::string(FMPC_SHARED_DATA_DIR) + "/" + relative;
}

// Problems are loaded on first use and kept.
const QpProblem& Load(const std::string& folder, const std::string& name) {
  static std::map<std::string, QpProblem> cache;
  const std::string key = folder + "/" + name;
  auto it = cache.find(key);
  if (it == cache.end()) {
    it = cache.emplace(key, fmpc::qp::ReadQpProblemFile(DataFile(folder + "/txt/" + name + ".txt")))
             .first;
  }
  return it->second;
}

const std::vector<const QpProblem*>& Sequence(const std::string& family) {
  static std::map<std::string, std::vector<const QpProblem*>> cache;
  auto& steps = cache[family];
  if (steps.empty()) {
    for (int k = 0; k < 30; ++k)
      steps.push_back(&Load("mpc_qpbenchmark", family + std::to_string(k)));
  }
  return steps;
}

// Reference objective (with r) of a problem.
double Reference(const std::string& name) {
  static std::map<std::string, double> table;
  if (table.empty()) {
    auto read = [](const std::string& path, const std::string& column) {
      std::FILE* f = std::fopen(path.c_str(), "r");
      if (f == nullptr) return;
      char line[4096];
      int col = -1;
      bool header = true;
      while (std::fgets(line, sizeof line, f)) {
        std::vector<std::string> fields;
        std::string cur;
        for (const char* c = line; *c && *c != '\n'; ++c) {
          if (*c == ',') {
            fields.push_back(cur);
            cur.clear();
          } else {
            cur += *c;
          }
        }
        fields.push_back(cur);
        if (header) {
          col = static_cast<int>(std::find(fields.begin(), fields.end(), column) - fields.begin());
          header = false;
        } else if (col < static_cast<int>(fields.size())) {
          table[fields[0]] = std::stod(fields[static_cast<std::size_t>(col)]);
        }
      }
      std::fclose(f);
    };
    read(DataFile("maros_meszaros/reference_objectives.csv"), "opt_obj_BPMPD_00readme");
    read(DataFile("mpc_qpbenchmark/computed_objectives.csv"), "obj_cvxopt");
  }
  const auto it = table.find(name);
  return it == table.end() ? std::nan("") : it->second;
}

double RelativeError(double f, const std::string& name) {
  const double ref = Reference(name);
  return std::abs(f - ref) / std::max(1.0, std::abs(ref));
}

// Distribution of per-solve times recorded inside the timing loop without
// heap use (a fixed ring of samples).
class TimeSamples {
 public:
  void Add(double us) {
    samples_[count_ % samples_.size()] = us;
    ++count_;
  }
  void Report(benchmark::State& state) {
    const std::size_t n = std::min(count_, samples_.size());
    if (n == 0) return;
    std::vector<double> v(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(n));
    std::sort(v.begin(), v.end());
    state.counters["p50_us"] = v[n / 2];
    state.counters["p90_us"] = v[(n * 9) / 10];
  }

 private:
  std::array<double, 1 << 16> samples_{};
  std::size_t count_ = 0;
};

enum class Warm { kPrevious, kShifted, kCold, kNewHessian };

void QpSequence(benchmark::State& state, const std::string& family, QpSolverKind kind, Warm warm) {
  const auto& steps = Sequence(family);
  QpSettings settings;
  settings.solver = kind;
  settings.warm_start = warm != Warm::kCold;
  QpSolver qp(steps[0]->n(), steps[0]->m(), settings);
  qp.SetHessian(steps[0]->H);
  qp.SetConstraints(steps[0]->A);
  const int shift = family == "LIPMWALK" ? 2 : 0;  // rows per horizon stage
  std::vector<std::int8_t> guess(static_cast<std::size_t>(steps[0]->m()), 0);
  auto solve = [&](std::size_t k) {
    const QpProblem& p = *steps[k];
    if (warm == Warm::kShifted) {
      const auto previous = qp.active_set();
      for (int i = 0; i < p.m(); ++i) guess[i] = i + shift < p.m() ? previous[i + shift] : 0;
      qp.WarmStart(guess);
    }
    if (warm == Warm::kNewHessian) {  // LTV MPC: refactorise every step (timed by the loop)
      qp.SetHessian(p.H);
      qp.SetConstraints(p.A);
    }
    return qp.Solve(p.g, p.l, p.u);
  };
  for (std::size_t k = 0; k < steps.size(); ++k) solve(k);  // one pass to settle
  TimeSamples times;
  std::size_t k = 0;
  long iterations = 0;
  double worst_error = 0.0;
  for (auto _ : state) {
    const QpSummary s = solve(k);
    benchmark::DoNotOptimize(s);
    times.Add(s.solve_time_us);
    iterations += s.iterations;
    if (s.status != QpStatus::kSolved) {
      state.SkipWithError("not solved");
      break;
    }
    worst_error = std::max(worst_error, RelativeError(s.objective, family + std::to_string(k)));
    k = (k + 1) % steps.size();
  }
  times.Report(state);
  state.counters["qp_iterations"] =
      static_cast<double>(iterations) /
      static_cast<double>(std::max<benchmark::IterationCount>(1, state.iterations()));
  state.counters["rel_err"] = worst_error;
}

void QpMarosMeszaros(benchmark::State& state, const std::string& name, QpSolverKind kind) {
  const QpProblem& p = Load("maros_meszaros", name);
  QpSettings settings;
  settings.solver = kind;
  QpSolver qp(p.n(), p.m(), settings);
  QpSummary s;
  for (auto _ : state) {
    qp.ResetWarmStart();
    qp.SetHessian(p.H);
    qp.SetConstraints(p.A);
    qp.SetGradient(p.g);
    qp.SetBounds(p.l, p.u);
    s = qp.Solve();
    benchmark::DoNotOptimize(s);
  }
  if (s.status != QpStatus::kSolved) state.SkipWithError("not solved");
  state.counters["qp_iterations"] = s.iterations;
  state.counters["rel_err"] = RelativeError(s.objective + p.r, name);
}

// Setup cost: a new solver object per problem (constructor + Set* + Solve).
// A new solver per solve: on the heap (one block), or in_memory: in one
// buffer of QpSolver::MemoryBytes bytes reused by every new solver (no heap).
void QpNewObject(benchmark::State& state, const std::string& name, bool in_memory) {
  const QpProblem& p = Load("maros_meszaros", name);
  const QpSettings settings;
  std::vector<std::byte> memory(QpSolver::MemoryBytes(p.n(), p.m(), settings));
  QpSummary s;
  for (auto _ : state) {
    QpSolver qp =
        in_memory ? QpSolver(p.n(), p.m(), settings, memory) : QpSolver(p.n(), p.m(), settings);
    qp.SetHessian(p.H);
    qp.SetConstraints(p.A);
    qp.SetGradient(p.g);
    qp.SetBounds(p.l, p.u);
    s = qp.Solve();
    benchmark::DoNotOptimize(s);
  }
  if (s.status != QpStatus::kSolved) state.SkipWithError("not solved");
  state.counters["rel_err"] = RelativeError(s.objective + p.r, name);
}

// A large identity Hessian (n = 5000, one row Σx ≥ n, g = 0: x = 1): the
// constructor, SetHessian (the diagonal path), SetConstraints and one solve.
void QpLargeIdentity(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Eigen::MatrixXd h = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd a = Eigen::MatrixXd::Ones(1, n);
  const Eigen::VectorXd g = Eigen::VectorXd::Zero(n), l = Eigen::VectorXd::Constant(1, n),
                        u = Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  double err = 0.0;
  for (auto _ : state) {
    QpSolver qp(n, 1);
    qp.SetHessian(h);
    qp.SetConstraints(a);
    const QpSummary s = qp.Solve(g, l, u);
    if (s.status != QpStatus::kSolved) state.SkipWithError("not solved");
    err = (qp.x().array() - 1.0).abs().maxCoeff();
  }
  state.counters["x_err"] = err;
}

#if FMPC_HAVE_ALGLIB
enum class Alglib { kDenseAul, kBleic, kDenseIpm };
const char* AlglibName(Alglib a) {
  return a == Alglib::kDenseAul ? "denseaul" : a == Alglib::kBleic ? "bleic" : "denseipm";
}

// A problem in ALGLIB's form: box bounds from the trailing identity rows
// (bound_rows), the other rows as two-sided dense linear constraints.
struct AlglibProblem {
  alglib::real_2d_array h, c;
  alglib::real_1d_array g, bndl, bndu, al, au, scale;
  int k = 0;
};

double AlglibBound(double v) {
  if (v == std::numeric_limits<double>::infinity()) return alglib::fp_posinf;
  if (v == -std::numeric_limits<double>::infinity()) return alglib::fp_neginf;
  return v;
}

AlglibProblem ToAlglib(const QpProblem& p) {
  AlglibProblem a;
  const int n = p.n();
  const int k = p.m() - p.bound_rows;
  a.k = k;
  a.h.setlength(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a.h[i][j] = p.H(i, j);
  a.g.setlength(n);
  a.bndl.setlength(n);
  a.bndu.setlength(n);
  a.scale.setlength(n);
  for (int j = 0; j < n; ++j) {
    a.g[j] = p.g(j);
    a.bndl[j] = alglib::fp_neginf;
    a.bndu[j] = alglib::fp_posinf;
    a.scale[j] = 1.0;
  }
  for (int b = 0; b < p.bound_rows; ++b) {  // identity row k + b bounds x_b
    a.bndl[b] = AlglibBound(p.l(k + b));
    a.bndu[b] = AlglibBound(p.u(k + b));
  }
  a.c.setlength(std::max(k, 1), n);
  a.al.setlength(std::max(k, 1));
  a.au.setlength(std::max(k, 1));
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < n; ++j) a.c[i][j] = p.A(i, j);
    a.al[i] = AlglibBound(p.l(i));
    a.au[i] = AlglibBound(p.u(i));
  }
  return a;
}

void SetAlgorithm(alglib::minqpstate& st, Alglib algo) {
  switch (algo) {
    case Alglib::kDenseAul:
      alglib::minqpsetalgodenseaul(st, 1e-9, 1e4, 10);
      break;
    case Alglib::kBleic:
      alglib::minqpsetalgobleic(st, 0.0, 0.0, 1e-9, 0);
      break;
    case Alglib::kDenseIpm:
      alglib::minqpsetalgodenseipm(st, 1e-9);
      break;
  }
}

void SetProblem(alglib::minqpstate& st, const AlglibProblem& a) {
  alglib::minqpsetquadraticterm(st, a.h, false);
  alglib::minqpsetlinearterm(st, a.g);
  alglib::minqpsetbc(st, a.bndl, a.bndu);
  if (a.k > 0) alglib::minqpsetlc2dense(st, a.c, a.al, a.au, a.k);
  alglib::minqpsetscale(st, a.scale);
}

double AlglibObjective(const QpProblem& p, const alglib::real_1d_array& x) {
  Eigen::VectorXd v(p.n());
  for (int j = 0; j < p.n(); ++j) v(j) = x[j];
  return 0.5 * v.dot(p.H * v) + p.g.dot(v) + p.r;
}

void AlglibMarosMeszaros(benchmark::State& state, const std::string& name, Alglib algo) {
  const QpProblem& p = Load("maros_meszaros", name);
  const AlglibProblem a = ToAlglib(p);
  alglib::real_1d_array x;
  alglib::minqpreport rep;
  for (auto _ : state) {
    alglib::minqpstate st;
    alglib::minqpcreate(p.n(), st);
    SetProblem(st, a);
    SetAlgorithm(st, algo);
    alglib::minqpoptimize(st);
    alglib::minqpresults(st, x, rep);
    benchmark::DoNotOptimize(x);
  }
  if (rep.terminationtype <= 0) state.SkipWithError("ALGLIB did not solve");
  state.counters["rel_err"] = RelativeError(AlglibObjective(p, x), name);
}

void AlglibSequence(benchmark::State& state, const std::string& family, Alglib algo) {
  const auto& steps = Sequence(family);
  std::vector<AlglibProblem> problems;
  for (const QpProblem* p : steps) problems.push_back(ToAlglib(*p));
  alglib::minqpstate st;
  alglib::minqpcreate(steps[0]->n(), st);
  SetProblem(st, problems[0]);
  SetAlgorithm(st, algo);
  alglib::real_1d_array x;
  alglib::minqpreport rep;
  std::size_t k = 0;
  double worst_error = 0.0;
  for (auto _ : state) {
    alglib::minqpsetlinearterm(st, problems[k].g);
    alglib::minqpsetlc2dense(st, problems[k].c, problems[k].al, problems[k].au, problems[k].k);
    if (x.length() > 0) alglib::minqpsetstartingpoint(st, x);
    alglib::minqpoptimize(st);
    alglib::minqpresults(st, x, rep);
    benchmark::DoNotOptimize(x);
    if (rep.terminationtype <= 0) {
      state.SkipWithError("ALGLIB did not solve");
      break;
    }
    worst_error = std::max(
        worst_error, RelativeError(AlglibObjective(*steps[k], x), family + std::to_string(k)));
    k = (k + 1) % steps.size();
  }
  state.counters["rel_err"] = worst_error;
}
#endif

const char* SolverName(QpSolverKind kind) {
  return fmpc::ChoiceToName(kind, std::span(QpSettings::kSolverNames));
}

bool IsActiveSet(QpSolverKind kind) { return kind != QpSolverKind::kInteriorPoint; }

constexpr QpSolverKind kKinds[] = {QpSolverKind::kActiveSet, QpSolverKind::kInteriorPoint,
                                   QpSolverKind::kDualActiveSet};

[[maybe_unused]] const bool kRegistered = [] {
  for (const std::string family : {"LIPMWALK", "WHLIPBAL"}) {
    for (const QpSolverKind kind : kKinds) {
      for (const Warm warm : {Warm::kPrevious, Warm::kShifted, Warm::kCold, Warm::kNewHessian}) {
        if (warm == Warm::kShifted && (family != "LIPMWALK" || !IsActiveSet(kind))) continue;
        if (warm == Warm::kNewHessian && !IsActiveSet(kind)) continue;
        const std::string suffix = warm == Warm::kCold         ? "_cold"
                                   : warm == Warm::kShifted    ? "_shifted"
                                   : warm == Warm::kNewHessian ? "_new_hessian"
                                                               : "";
        benchmark::RegisterBenchmark(("BM_Qp/" + family + "/" + SolverName(kind) + suffix).c_str(),
                                     QpSequence, family, kind, warm)
            ->Unit(benchmark::kMicrosecond);
      }
    }
#if FMPC_HAVE_ALGLIB
    for (const Alglib algo : {Alglib::kDenseAul, Alglib::kBleic, Alglib::kDenseIpm}) {
      benchmark::RegisterBenchmark(("BM_AlglibQp/" + family + "/" + AlglibName(algo)).c_str(),
                                   AlglibSequence, family, algo)
          ->Unit(benchmark::kMicrosecond);
    }
#endif
  }
  for (const char* name : {"HS21", "HS35", "HS118", "DUAL1"}) {
    for (const bool in_memory : {false, true}) {
      const std::string variant = in_memory ? "/callers_memory" : "/new_object";
      benchmark::RegisterBenchmark(("BM_QpSetup/" + std::string(name) + variant).c_str(),
                                   QpNewObject, std::string(name), in_memory)
          ->Unit(benchmark::kMicrosecond)
          ->MinTime(0.1);
    }
  }
  benchmark::RegisterBenchmark("BM_QpSetup/identity", QpLargeIdentity)
      ->Arg(5000)
      ->Iterations(1)
      ->Unit(benchmark::kMillisecond);
  for (const char* name : kMarosMeszaros) {
    for (const QpSolverKind kind : kKinds) {
      benchmark::RegisterBenchmark(("BM_Qp/" + std::string(name) + "/" + SolverName(kind)).c_str(),
                                   QpMarosMeszaros, std::string(name), kind)
          ->Unit(benchmark::kMicrosecond)
          ->MinTime(0.1);
    }
#if FMPC_HAVE_ALGLIB
    for (const Alglib algo : {Alglib::kDenseAul, Alglib::kBleic, Alglib::kDenseIpm}) {
      benchmark::RegisterBenchmark(
          ("BM_AlglibQp/" + std::string(name) + "/" + AlglibName(algo)).c_str(),
          AlglibMarosMeszaros, std::string(name), algo)
          ->Unit(benchmark::kMicrosecond)
          ->MinTime(0.1);
    }
#endif
  }
  return true;
}();

}  // namespace
