// Localiser throughput: solves per second per method, single thread, over a batch of 1000
// positions above 000's four-sensor layout (ideal-sum powers, unknown gain).
#include <benchmark/benchmark.h>

#include "glint/localizer/methods.h"
#include "glint/localizer/registry.h"
#include "glint/optics/ideal.h"
#include "glint/optics/rng.h"

using namespace glint;
using namespace glint::localizer;

namespace {
struct Batch {
  Array a;
  Eigen::MatrixXd powers;
  Batch() {
    const Vec3 s[4] = {{0.03, 0.02, 0}, {0.09, 0.05, 0}, {0.06, 0.10, 0}, {0.02, 0.09, 0}};
    for (int i = 0; i < 4; ++i) {
      a.names.push_back(std::string("F").append(std::to_string(i + 1)));
      a.emitters.push_back(s[i]);
      a.receivers.push_back(s[i]);
    }
    optics::Rng rng(1, 0, 0);
    powers.resize(1000, 16);
    for (int k = 0; k < 1000; ++k) {
      const Vec3 p(0.1 * rng.uniform(), 0.1 * rng.uniform(), 0.01 + 0.06 * rng.uniform());
      for (int e = 0; e < 4; ++e)
        for (int r = 0; r < 4; ++r) powers(k, e * 4 + r) = optics::idealPower(ForwardModel::Sum, p, s[e], s[r], 1.0);
    }
  }
};
const Batch& batch() {
  static const Batch b;
  return b;
}
}  // namespace

static void BM_Localize(benchmark::State& state) {
  const Method& m = methods()[std::size_t(state.range(0))];
  state.SetLabel(m.name);
  std::size_t solves = 0;
  for (auto _ : state) {
    auto r = locateBatch(m, batch().a, batch().powers, nullptr, Options{});
    benchmark::DoNotOptimize(r.data());
    solves += r.size();
  }
  state.counters["solves_per_s"] = benchmark::Counter(double(solves), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Localize)->DenseRange(0, 5)->Unit(benchmark::kMillisecond);
