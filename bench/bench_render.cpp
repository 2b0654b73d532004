// The time of a 1920x1080 OSMesa snapshot of the hand scene (scenes/hand-left.toml,
// 2314 triangles, four lobes, labels), with the default 3x3 supersampling and without it;
// and the 1600x1200 default of the worked example. Each iteration makes its own context,
// renders, reads back, filters and labels (what `glint render` does, less the PNG file).
#include <benchmark/benchmark.h>

#include "glint/render/snapshot.h"
#include "glint/scenes/build.h"
#include "glint/scenes/scene_parser.h"

namespace {

void snapshot(benchmark::State& state, const char* scene, int w, int h) {
  const auto d = glint::scenes::parseSceneFile(std::string(GLINT_SOURCE_DIR) + "/scenes/" + scene);
  const auto g = glint::scenes::buildObject(d);
  glint::render::SnapshotOptions o;
  o.width = w, o.height = h, o.supersample = int(state.range(0));
  for (auto _ : state) {
    const auto img = glint::render::renderSnapshot(d, g, d.positions.at(0), o);
    benchmark::DoNotOptimize(img.rgba.data());
  }
  state.counters["triangles"] = double(g.mesh.triangles.size());
  state.counters["pixels"] = double(w) * h;
}

void BM_SnapshotHand1920x1080(benchmark::State& state) { snapshot(state, "hand-left.toml", 1920, 1080); }
void BM_SnapshotMouse4_1600x1200(benchmark::State& state) { snapshot(state, "mouse4.toml", 1600, 1200); }

}  // namespace

BENCHMARK(BM_SnapshotHand1920x1080)->Arg(3)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SnapshotMouse4_1600x1200)->Arg(3)->Unit(benchmark::kMillisecond)->UseRealTime();
