// Benchmarks of the control allocation (docs/allocation.md §6): one allocation
// step at 1 kHz on a realistic measured state (the plant mid-corner).
#include <benchmark/benchmark.h>

#include "fmpc/control/allocation.hpp"
#include "fmpc/vehicle/plant.hpp"

namespace {

using namespace fmpc;

// The C-class car at 20 m/s after 1 s of a constant cornering demand: every
// tyre at a non-zero slip, so W, the estimates and the steering laws all work.
struct AllocationFixture {
  vehicle::VehicleParams params;
  control::AllocationFeedback measured;
  Eigen::Vector3d u{300.0, 4000.0, 200.0};

  explicit AllocationFixture(const vehicle::VehicleParams& p = {}) : params(p) {
    vehicle::Plant plant(params);
    plant.Reset(vehicle::RollingState(params, 20.0), 1.0);
    control::Allocator a(params);
    for (int k = 0; k < 1000; ++k)
      plant.Step(a.Allocate(u, control::FeedbackFrom(plant.output()), 1.0).command, 1.0);
    measured = control::FeedbackFrom(plant.output());
  }
};

void RunAllocation(benchmark::State& state, const control::AllocationOptions& o,
                   const AllocationFixture& f) {
  control::Allocator a(f.params, o);
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.u);
    const control::AllocationResult& r = a.Allocate(f.u, f.measured, 1.0);
    benchmark::DoNotOptimize(r.command);
  }
}

void BM_Allocation(benchmark::State& state) {
  const AllocationFixture f;
  RunAllocation(state, {}, f);
}
BENCHMARK(BM_Allocation);

void BM_AllocationInverseTyre(benchmark::State& state) {
  const AllocationFixture f;
  control::AllocationOptions o;
  o.steer_law = control::SteerLaw::kInverseTyre;
  RunAllocation(state, o, f);
}
BENCHMARK(BM_AllocationInverseTyre);

// Front-driven car asked to drive: the rear F_x hit their bound, one extra solve.
void BM_AllocationRedistribute(benchmark::State& state) {
  vehicle::VehicleParams p;
  p.torque_rear.driven = false;
  AllocationFixture f(p);
  f.u = Eigen::Vector3d(3000.0, 4000.0, 200.0);
  RunAllocation(state, {}, f);
}
BENCHMARK(BM_AllocationRedistribute);

}  // namespace
