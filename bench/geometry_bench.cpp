// Geometry queries on the control-loop path, on the Monza track (57 900
// nodes at 0.1 m): Sample at random and at sequential stations, Project following a car that
// moves 3 cm per call (1 kHz at 30 m/s) with a lateral offset, the global
// projection, a speed-profile sample, and loading the track.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "fmpc/geometry/options.hpp"

namespace {

using fmpc::geometry::Path;

const Path& Monza() {
  static const Path path =
      fmpc::geometry::LoadTrackCsv(std::string(FMPC_SOURCE_DIR) + "/tracks/Monza.csv");
  return path;
}

std::vector<double> RandomStations(double length, std::size_t n) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> station(0.0, length);
  std::vector<double> s(n);
  for (double& v : s) v = station(rng);
  return s;
}

void BM_PathSample(benchmark::State& state) {
  const Path& path = Monza();
  const std::vector<double> s = RandomStations(path.length(), 4096);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(path.Sample(s[i++ & 4095]));
  }
}
BENCHMARK(BM_PathSample);

// Stations advancing 1.5 m per call, as along an MPC horizon (wraps at the seam).
void BM_PathSampleSequential(benchmark::State& state) {
  const Path& path = Monza();
  double s = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(path.Sample(s));
    s += 1.5;
    if (s > 2.0 * path.length()) s = 0.0;
  }
}
BENCHMARK(BM_PathSampleSequential);

void BM_PathProject(benchmark::State& state) {
  const Path& path = Monza();
  // Points 1.2 m left of the line every 3 cm around the lap.
  std::vector<double> x, y;
  for (double s = 0.0; s < path.length(); s += 0.03) {
    const auto p = path.Sample(s);
    x.push_back(p.x - 1.2 * std::sin(p.psi));
    y.push_back(p.y + 1.2 * std::cos(p.psi));
  }
  std::size_t i = 0;
  double s_guess = 0.0;
  for (auto _ : state) {
    const auto q = path.Project(x[i], y[i], s_guess, 5.0);
    s_guess = q.s;
    if (++i == x.size()) i = 0;
    benchmark::DoNotOptimize(q);
  }
}
BENCHMARK(BM_PathProject);

void BM_PathProjectGlobal(benchmark::State& state) {
  const Path& path = Monza();
  const std::vector<double> s = RandomStations(path.length(), 64);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto p = path.Sample(s[i++ & 63]);
    benchmark::DoNotOptimize(path.ProjectGlobal(p.x + 2.0, p.y));
  }
}
BENCHMARK(BM_PathProjectGlobal);

void BM_SpeedSample(benchmark::State& state) {
  const Path& path = Monza();
  const auto speed = fmpc::geometry::BuildSpeedProfile(
      {.type = fmpc::geometry::SpeedType::kCurvature, .ay_max = 8.0}, path);
  const std::vector<double> s = RandomStations(path.length(), 4096);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(speed.Sample(s[i++ & 4095]));
  }
}
BENCHMARK(BM_SpeedSample);

void BM_LoadTrack(benchmark::State& state) {
  const std::string file = std::string(FMPC_SOURCE_DIR) + "/tracks/Monza.csv";
  for (auto _ : state) {
    benchmark::DoNotOptimize(fmpc::geometry::LoadTrackCsv(file));
  }
}
BENCHMARK(BM_LoadTrack)->Unit(benchmark::kMillisecond);

}  // namespace
