// Benchmarks of the model layer's control-loop maps (docs/theory.md §4.6).
#include <benchmark/benchmark.h>

#include <random>

#include "fmpc/model/flat_maps.hpp"
#include "fmpc/model/sideslip.hpp"
#include "fmpc/model/tracking_model.hpp"

namespace {

using namespace fmpc::model;

struct ModelFixture {
  ModelParams params;
  ReferencePoint ref;
  State x;
  FlatState xp;
  Input u;
  FlatInput nu;

  ModelFixture() {
    ref.kappa = 0.02;
    ref.dkappa = 1e-3;
    ref.ddkappa = -1e-4;
    ref.v = 18.0;
    ref.dv = 0.05;
    ref.ddv = -0.001;
    ref = WithSideslip(ref, params);
    x << 0.3, 0.05, -0.4, 0.2, 0.3;
    xp = StateToFlat(x, ref);
    u << 800.0, 5000.0, 300.0;
    nu << 0.2, -0.1, 0.3;
  }
};

void BM_FlatToInput(benchmark::State& state) {
  ModelFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.xp);
    benchmark::DoNotOptimize(f.nu);
    Input u = FlatToInput(f.xp, f.nu, f.ref, f.params);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_FlatToInput);

void BM_InputToFlat(benchmark::State& state) {
  ModelFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.xp);
    benchmark::DoNotOptimize(f.u);
    FlatInput nu = InputToFlat(f.xp, f.u, f.ref, f.params);
    benchmark::DoNotOptimize(nu);
  }
}
BENCHMARK(BM_InputToFlat);

void BM_Derivative(benchmark::State& state) {
  ModelFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.x);
    State dx = Derivative(f.x, f.u, f.ref, f.params, 18.0);
    benchmark::DoNotOptimize(dx);
  }
}
BENCHMARK(BM_Derivative);

// range(0) = 0: v_x held constant (LTV); 1: full model (chain rule through v_x).
void BM_Jacobians(benchmark::State& state) {
  ModelFixture f;
  const bool full = state.range(0) != 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.x);
    ModelJacobians j =
        full ? Jacobians(f.x, f.u, f.ref, f.params) : Jacobians(f.x, f.u, f.ref, f.params, 18.0);
    benchmark::DoNotOptimize(j);
  }
}
BENCHMARK(BM_Jacobians)->Arg(0)->Arg(1);

void BM_WithSideslip(benchmark::State& state) {
  ModelFixture f;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.ref);
    ReferencePoint r = WithSideslip(f.ref, f.params);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_WithSideslip);

}  // namespace
