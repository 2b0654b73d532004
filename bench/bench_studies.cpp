// The C++ batch of bench/python_bench.py: studies::localizeArrays on 10^5 positions of
// mouse4's layout (ideal-sum powers of a 50 x 50 x 40 grid, the gain unknown), per closed
// form, one thread; the Python side times glint.localize on the same arrays.
#include <benchmark/benchmark.h>

#include "glint/localizer/registry.h"
#include "glint/scenes/scene_parser.h"
#include "glint/studies/array.h"
#include "glint/studies/localize.h"
#include "glint/studies/simulate.h"

using namespace glint;

namespace {
struct Sweep {
  localizer::Array a;
  studies::SimulationResult r;
  Sweep() {
    const scenes::SceneDesc d = scenes::parseSceneFile(
        std::string(GLINT_SOURCE_DIR) + "/scenes/mouse4.toml",
        {"positions.grid={ min = [1.0, 1.0, 1.0], max = [11.0, 11.0, 8.0], steps = [50, 50, 40] }"});
    a = studies::arrayOf(d);
    r = studies::simulate(d, {});
  }
};
const Sweep& sweep() {
  static const Sweep s;
  return s;
}
}  // namespace

static void BM_LocalizeArrays(benchmark::State& state) {
  const localizer::Method& m = localizer::methods()[std::size_t(state.range(0))];
  state.SetLabel(m.name);
  studies::LocalizeOptions o;
  o.methods = {&m};
  o.threads = int(state.range(1));
  std::size_t solves = 0;
  for (auto _ : state) {
    const auto r = studies::localizeArrays(sweep().a, sweep().r.power, &sweep().r.stderr_, o);
    benchmark::DoNotOptimize(r.estimates.data());
    solves += r.estimates.size();
  }
  state.counters["solves_per_s"] = benchmark::Counter(double(solves), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LocalizeArrays)->ArgsProduct({{0, 1, 2, 3, 4}, {1}})->Unit(benchmark::kMillisecond)->UseRealTime();
