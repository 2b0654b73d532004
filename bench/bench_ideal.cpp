// Ideal-model sweep throughput: the powers of every pair (studies::simulate) and their
// measurement-file rows, in memory.
#include <benchmark/benchmark.h>

#include <cstdio>

#include "glint/scenes/scene_parser.h"
#include "glint/studies/simulate.h"

static void BM_IdealSweep(benchmark::State& state) {
  const std::string text = R"(
units = "cm"
[[sensors]]
name = "F1"
position = [3.0, 2.0, 0.0]
[[sensors]]
name = "F2"
position = [9.0, 5.0, 0.0]
[[sensors]]
name = "F3"
position = [6.0, 10.0, 0.0]
[[sensors]]
name = "F4"
position = [2.0, 9.0, 0.0]
[object]
shape = "sphere"
radius = 0.5
[positions]
grid = { min = [0.0, 0.0, 1.0], max = [10.0, 10.0, 5.0], steps = [50, 50, 20] }
)";
  const auto scene = glint::scenes::parseSceneString(text, "bench.toml");
  std::size_t rows = 0;
  for (auto _ : state) {
    const auto r = glint::studies::simulate(scene, {});
    const std::string csv = glint::studies::measurementsCsv(scene, r);
    benchmark::DoNotOptimize(csv.data());
    rows += std::size_t(r.power.size());
  }
  state.counters["rows_per_s"] = benchmark::Counter(static_cast<double>(rows), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IdealSweep)->Unit(benchmark::kMillisecond);

