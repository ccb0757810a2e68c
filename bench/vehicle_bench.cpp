// Plant and tyre speed (docs/vehicle.md §5): one 1 ms RK4 step of the
// twin-track plant with each tyre model, and single tyre evaluations (what the
// control allocation calls per wheel).
#include <benchmark/benchmark.h>

#include "fmpc/vehicle/plant.hpp"
#include "fmpc/vehicle/tyre.hpp"

namespace {

using fmpc::vehicle::ActuatorCommand;
using fmpc::vehicle::Plant;
using fmpc::vehicle::TyreModel;
using fmpc::vehicle::VehicleParams;

// Steady cornering at about 20 m/s (a_y ≈ 3 m/s²), the torque roughly holding speed.
void PlantStep(benchmark::State& state, TyreModel model) {
  VehicleParams params;
  params.tyre.model = model;
  Plant plant(params);
  plant.Reset(fmpc::vehicle::RollingState(params, 20.0));
  ActuatorCommand cmd;
  cmd.steer = {0.02, 0.02, -0.005, -0.005};
  cmd.torque = {45.0, 45.0, 45.0, 45.0};
  for (int k = 0; k < 3000; ++k) plant.Step(cmd, 1.0);  // settle into the turn
  for (auto _ : state) {
    benchmark::DoNotOptimize(plant.Step(cmd, 1.0));
    benchmark::DoNotOptimize(plant.state().x);
  }
  // Real-time factor = simulated time / wall time.
  state.counters["sim_s_per_s"] = benchmark::Counter(
      plant.step_size() * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_PlantStep(benchmark::State& state) { PlantStep(state, TyreModel::kMagicFormula); }
void BM_PlantStepBrush(benchmark::State& state) { PlantStep(state, TyreModel::kBrush); }
BENCHMARK(BM_PlantStep)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_PlantStepBrush)->Repetitions(5)->ReportAggregatesOnly(true);

template <class Tyre>
void TyreEvaluate(benchmark::State& state, const Tyre& tyre) {
  double kappa = 0.01, alpha = 0.02;
  for (auto _ : state) {
    const auto f = tyre.Evaluate(4000.0, kappa, alpha, 1.0);
    benchmark::DoNotOptimize(f);
    kappa = 0.01 + 1e-9 * f.fx;  // a dependency so that calls do not overlap
    alpha = 0.02 + 1e-12 * f.fy;
  }
}

void BM_MagicFormulaEvaluate(benchmark::State& state) {
  const fmpc::vehicle::TyreParams p;
  TyreEvaluate(state,
               fmpc::vehicle::MagicFormulaTyre(fmpc::vehicle::Pac2002Symmetric(), p.mu_nominal));
}
void BM_BrushEvaluate(benchmark::State& state) {
  const fmpc::vehicle::TyreParams p;
  TyreEvaluate(state, fmpc::vehicle::BrushTyre(p.brush, p.mu_nominal));
}
BENCHMARK(BM_MagicFormulaEvaluate);
BENCHMARK(BM_BrushEvaluate);

}  // namespace
