// One control step of each MPC (reference sampling, flat maps, constraint
// linearisation, QP, mapping back), and the paper scenario end to end.
//   BM_FmpcStep/<Hp>/<Hc>, BM_LtvStep/<Hp>/<Hc> (…Dual: qp.solver dual_active_set),
//   BM_NmpcRtiStep/<Hp>/<Hc>, BM_NmpcStep/<Hp>/<Hc>, BM_PaperScenario/<controller>
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <cmath>
#include <memory>

#include "fmpc/control/mpc.hpp"
#include "fmpc/geometry/builders.hpp"
#include "fmpc/geometry/options.hpp"
#include "fmpc/model/flat_maps.hpp"
#include "fmpc/nmpc/nmpc.hpp"
#include "fmpc/scenario/scenario_file.hpp"
#include "fmpc/sim/runner.hpp"
#include "fmpc/vehicle/params.hpp"

namespace {

using namespace fmpc;

model::Reference BenchReference() {
  const std::vector<geometry::Segment> segments = {geometry::Line(30.0),
                                                   geometry::Clothoid(20.0, 0.0, 1.0 / 60),
                                                   geometry::Arc(1.0 / 60, 400.0)};
  auto path = std::make_shared<const geometry::Path>(geometry::BuildSegmentPath({}, segments));
  geometry::SpeedOptions so;
  so.type = geometry::SpeedType::kSine;
  so.v0 = 15.0;
  so.amplitude = 2.0;
  so.wavelength = 80.0;
  auto speed =
      std::make_shared<const geometry::SpeedProfile>(geometry::BuildSpeedProfile(so, *path));
  return model::Reference(path, speed, model::ModelParams{});
}

// Measurements along a slightly perturbed trajectory on the curve, cycled.
std::vector<control::Measurement> Measurements(const model::Reference& ref) {
  std::vector<control::Measurement> ms;
  for (int k = 0; k < 64; ++k) {
    const double s = 60.0 + 0.75 * k;
    const model::ReferencePoint r = ref.At(s);
    model::State x;
    x << 0.1 * std::sin(0.3 * k), 0.02 * std::cos(0.2 * k), -0.2 + 0.05 * std::sin(0.1 * k), 0.1,
        r.v * r.kappa;
    ms.push_back({0.05 * k, model::MeasurementFromState(x, r)});
  }
  return ms;
}

// kPaper: the paper-faithful controller (PaperOptions); otherwise every
// feature on (offset-free, force limits and rates, resistance feedforward)
// with the C-class vehicle's capability. kLinearisation: the LTV model's
// (kRealTimeIteration: nmpc_rti); kEstimator = false switches only the
// offset-free estimator and target correction off (the difference is their cost).
// kFactor: controller.hessian_factor (the *Dense / *Riccati variants force one);
// kQp: the QP algorithm (qp.solver).
template <class Controller, bool kPaper,
          control::LtvLinearisation kLinearisation = control::LtvLinearisation::kPrediction,
          bool kEstimator = !kPaper,
          control::HessianFactorization kFactor = control::HessianFactorization::kAuto,
          qp::QpSolverKind kQp = qp::QpSolverKind::kActiveSet>
void StepBenchmark(benchmark::State& state) {
  control::ControllerOptions o = kPaper ? control::PaperOptions({}) : control::ControllerOptions{};
  o.qp.solver = kQp;
  o.ltv.linearisation = kLinearisation;
  o.hessian_factor = kFactor;
  o.offset_free = kEstimator;
  o.horizon.prediction_steps = static_cast<int>(state.range(0));
  o.horizon.control_steps = static_cast<int>(state.range(1));
  const model::Reference ref = BenchReference();
  // Heap held by the controller (workspace, QP and condensed matrices included),
  // as glibc's heap reports it (mallinfo2) rather than counted by hand.
  const std::size_t heap_before = mallinfo2().uordblks;
  Controller c(
      o, ref, 1.0,
      kPaper ? control::VehicleCapability{} : control::CapabilityOf(vehicle::VehicleParams{}));
  const std::size_t heap_bytes = mallinfo2().uordblks - heap_before;
  const auto ms = Measurements(ref);
  c.Reset(ms[0]);
  std::size_t k = 0;
  for (int warm = 0; warm < 64; ++warm) c.Step(ms[k++ % ms.size()]);
  for (auto _ : state) {
    const control::StepResult& r = c.Step(ms[k++ % ms.size()]);
    benchmark::DoNotOptimize(r.force.data());
  }
  state.counters["heap_bytes"] = static_cast<double>(heap_bytes);
  state.counters["qp_iterations"] = c.last().qp.iterations;
}

// BM_FmpcStep, BM_LtvStep: the paper's controllers (fmpc_paper, ltv_paper);
// BM_FmpcFullStep, BM_LtvFullStep: the full ones (fmpc, ltv).
void BM_FmpcStep(benchmark::State& state) { StepBenchmark<control::FmpcController, true>(state); }
void BM_LtvStep(benchmark::State& state) { StepBenchmark<control::LtvController, true>(state); }
// BM_FmpcStepDual, BM_LtvStepDual: the same with qp.solver = dual_active_set.
void BM_FmpcStepDual(benchmark::State& state) {
  StepBenchmark<control::FmpcController, true, control::LtvLinearisation::kPrediction, false,
                control::HessianFactorization::kAuto, qp::QpSolverKind::kDualActiveSet>(state);
}
void BM_LtvStepDual(benchmark::State& state) {
  StepBenchmark<control::LtvController, true, control::LtvLinearisation::kPrediction, false,
                control::HessianFactorization::kAuto, qp::QpSolverKind::kDualActiveSet>(state);
}
// BM_NmpcStep: the IPOPT reference (fmpc::nmpc) on the paper's options, solved
// to tolerance 1e-8 from the shifted previous solution.
void BM_NmpcStep(benchmark::State& state) { StepBenchmark<nmpc::NmpcController, true>(state); }
void BM_FmpcFullStep(benchmark::State& state) {
  StepBenchmark<control::FmpcController, false>(state);
}
void BM_LtvFullStep(benchmark::State& state) {
  StepBenchmark<control::LtvController, false>(state);
}
// The full controllers without the offset-free estimator: BM_*FullStep minus
// these is the estimator step (residual, gain, clamp) and the target correction.
void BM_FmpcFullStepNoEstimator(benchmark::State& state) {
  StepBenchmark<control::FmpcController, false, control::LtvLinearisation::kPrediction, false>(
      state);
}
void BM_LtvFullStepNoEstimator(benchmark::State& state) {
  StepBenchmark<control::LtvController, false, control::LtvLinearisation::kPrediction, false>(
      state);
}
// BM_NmpcRtiStep: the real-time iteration with the paper controllers' features
// (compare with BM_LtvStep); BM_NmpcRtiFullStep: nmpc_rti as the factory
// builds it (compare with BM_LtvFullStep).
void BM_NmpcRtiStep(benchmark::State& state) {
  StepBenchmark<control::LtvController, true, control::LtvLinearisation::kRealTimeIteration>(state);
}
void BM_NmpcRtiFullStep(benchmark::State& state) {
  StepBenchmark<control::LtvController, false, control::LtvLinearisation::kRealTimeIteration>(
      state);
}

BENCHMARK(BM_FmpcStep)
    ->Args({10, 1})
    ->Args({10, 10})
    ->Args({50, 50})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LtvStep)->Args({10, 1})->Args({10, 10})->Args({50, 50})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FmpcStepDual)
    ->Args({10, 1})
    ->Args({10, 10})
    ->Args({50, 50})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LtvStepDual)
    ->Args({10, 1})
    ->Args({10, 10})
    ->Args({50, 50})
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcStep)->Args({10, 1})->Args({10, 10})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FmpcFullStep)->Args({10, 1})->Args({10, 10})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LtvFullStep)->Args({10, 1})->Args({10, 10})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FmpcFullStepNoEstimator)->Args({10, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LtvFullStepNoEstimator)->Args({10, 1})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcRtiStep)
    ->Args({10, 1})
    ->Args({10, 10})
    ->Args({50, 50})
    ->Unit(benchmark::kMicrosecond);
// The condensed Hessian's factorisation forced (docs/qp.md §3.1): the
// crossover of `controller.hessian_factor: auto` at H_c = H_p.
constexpr auto kDense = control::HessianFactorization::kDense;
constexpr auto kRiccati = control::HessianFactorization::kRiccati;
constexpr auto kRti = control::LtvLinearisation::kRealTimeIteration;
constexpr auto kPrediction = control::LtvLinearisation::kPrediction;
void BM_LtvStepDense(benchmark::State& state) {
  StepBenchmark<control::LtvController, true, kPrediction, false, kDense>(state);
}
void BM_LtvStepRiccati(benchmark::State& state) {
  StepBenchmark<control::LtvController, true, kPrediction, false, kRiccati>(state);
}
void BM_FmpcStepDense(benchmark::State& state) {
  StepBenchmark<control::FmpcController, true, kPrediction, false, kDense>(state);
}
void BM_NmpcRtiStepDense(benchmark::State& state) {
  StepBenchmark<control::LtvController, true, kRti, false, kDense>(state);
}
// H_c = H_p from 2 to 50: the sizes of the dense / stage-wise crossover.
void SquareHorizons(benchmark::internal::Benchmark* b) {
  for (const int n : {2, 3, 5, 10, 20, 30, 50}) b->Args({n, n});
  b->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_LtvStepDense)->Apply(SquareHorizons);
BENCHMARK(BM_LtvStepRiccati)->Apply(SquareHorizons);
BENCHMARK(BM_FmpcStepDense)->Args({50, 50})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcRtiStepDense)->Args({50, 50})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_NmpcRtiFullStep)->Args({10, 1})->Args({10, 10})->Unit(benchmark::kMicrosecond);

// The FMPC's continuous flat feedforward at the allocation rate (projection +
// (15)-(17)), the per-millisecond cost between MPC samples.
void BM_FmpcFeedforward(benchmark::State& state) {
  control::ControllerOptions o = control::PaperOptions({});
  const model::Reference ref = BenchReference();
  control::FmpcController c(o, ref, 1.0);
  const auto ms = Measurements(ref);
  c.Reset(ms[0]);
  c.Step(ms[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    const model::Input u = c.Force(ms[k++ % 4]);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_FmpcFeedforward);

// The paper scenario end to end: 10 s at 1 ms (plant, allocation, MPC every
// 50 ms, logging), one controller per run.
void BM_PaperScenario(benchmark::State& state) {
  static const sim::ScenarioRunner runner(io::LoadScenario("paper"));
  const std::string_view name = sim::RunNames()[static_cast<std::size_t>(state.range(0))];
  for (auto _ : state) {
    const sim::RunOutput out = runner.Run(name);
    benchmark::DoNotOptimize(out.rows.data());
  }
  state.SetLabel(std::string(name));
}
BENCHMARK(BM_PaperScenario)
    ->DenseRange(0, 5)  // fmpc, ltv, fmpc_paper, fmpc_paper_held, ltv_paper, nmpc_rti (RunNames)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
