// glint bench trace SCENE [--samples N] [--threads T]: the simulator's ray throughput, and
// `efficiency`: the time of a bare rtcIntersect1 / rtcOccluded1 replay of the exact queries
// of one position over the time glint took to trace it, one thread each (docs/physics.md).
#include <iostream>

#include "commands.h"
#include "cli.h"
#include "glint/raytrace/transport.h"

namespace glint::app {

Action addBench(CLI::App& app) {
  auto* cmd = app.add_subcommand("bench", "Benchmarks");
  cmd->require_subcommand(1);
  auto* tr = cmd->add_subcommand("trace", "Ray throughput of the simulator vs a bare Embree replay of its own queries");
  struct Opts {
    SceneArgs scene;
    std::int64_t samples = 200000;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  o->scene.add(*tr);
  tr->add_option("--samples", o->samples, "Emitter samples per emitter")->capture_default_str()->check(above(0));
  addThreads(*tr, o->threads);
  footer(*tr, "glint bench trace scenes/hand-left.toml --samples 100000", "docs/physics.md");
  footer(*cmd, "glint bench trace scenes/hand-left.toml", "docs/physics.md");
  return [o, tr]() {
    if (!tr->parsed()) return kExitInput;
    const scenes::SceneDesc d = o->scene.load();
    const raytrace::TraceBench b = raytrace::benchTrace(d, o->samples, o->threads);
    std::printf("rays %lld\n", static_cast<long long>(b.rays));
    std::printf("trace_rays_per_s_1_thread %.6g\n", b.traceRaysPerS1);
    std::printf("thread_scaling %.4g\n", b.traceRaysPerS1 > 0 ? b.traceRaysPerS / b.traceRaysPerS1 : 0.0);
    std::printf("scene_rebuild_s_per_position %.6g\n", b.buildSecondsPerPosition);
    std::printf("scene_instance_s_per_position %.6g\n", b.instanceSecondsPerPosition);
    std::printf("trace_s_per_position %.6g\n", b.traceSecondsPerPosition);
    std::printf("trace_s_per_position_rebuilt %.6g\n", b.traceSecondsPerPositionRebuilt);
    std::printf("trace_rays_per_s %.6g\n", b.traceRaysPerS);
    std::printf("raw_rays_per_s %.6g\n", b.rawRaysPerS);
    std::printf("bare_loop_ratio %.4g\n", b.bareLoopRatio);
    std::printf("replay_queries %zu\n", b.replay.queries);
    std::printf("replay_occlusion_queries %zu\n", b.replay.occlusionQueries);
    std::printf("replay_mismatches %zu\n", b.replay.mismatches);
    std::printf("replay_s_per_position %.6g\n", b.replay.replaySeconds);
    std::printf("trace_s_per_position_1_thread %.6g\n", b.traceSecondsPerPosition1);
    // What the efficiency is made of: the queries per path, and glint's own time per query.
    std::printf("replay_paths %lld\n", static_cast<long long>(b.replayPaths));
    if (b.replayPaths > 0) {
      std::printf("queries_per_path %.4g\n", double(b.replay.queries) / double(b.replayPaths));
      std::printf("trace_ns_per_path %.4g\n", 1e9 * b.traceSecondsPerPosition1 / double(b.replayPaths));
      // The same position traced on independent PCG draws: the difference is the scrambled Sobol' points' cost.
      std::printf("trace_ns_per_path_independent %.4g\n", 1e9 * b.traceSecondsPerPositionIndependent1 / double(b.replayPaths));
    }
    if (b.replay.queries > 0)
      std::printf("own_ns_per_query %.4g\n", 1e9 * (b.traceSecondsPerPosition1 - b.replay.replaySeconds) / double(b.replay.queries));
    const raytrace::PrecisionCost& pc = b.precision;
    if (pc.selfPairs) {
      std::printf("precision_cost_median_self_pairs_s %.6g\n", pc.medianSelfCost);
      std::printf("time_to_1pct_median_self_pairs_s %.6g\n", pc.medianSelfCost / 1e-4);
    }
    if (pc.pairs) {
      std::printf("precision_cost_median_all_pairs_s %.6g\n", pc.medianCost);
      std::printf("time_to_1pct_worst_pair_s %.6g (%s)\n", pc.worstCost / 1e-4, pc.worstPair.c_str());
    }
    const raytrace::PrecisionCost& pi = b.precisionIndependent;
    if (pc.selfPairs && pi.selfPairs) {
      std::printf("precision_cost_median_self_pairs_independent_s %.6g\n", pi.medianSelfCost);
      std::printf("precision_gain_vs_independent %.4g\n", pc.medianSelfCost > 0 ? pi.medianSelfCost / pc.medianSelfCost : 0.0);
    }
    // The bidirectional estimator on the same position, one thread (the lines above are the
    // emitter side's, whatever the scene's simulation.estimator).
    const raytrace::PrecisionCost& pb = b.precisionBidirectional;
    if (!b.bidirectionalObstacle.empty()) {
      std::printf("bidirectional n/a (%s)\n", b.bidirectionalObstacle.c_str());
    } else if (pb.pairs) {
      if (pb.selfPairs) std::printf("precision_cost_median_self_pairs_bidirectional_s %.6g\n", pb.medianSelfCost);
      std::printf("precision_cost_median_all_pairs_bidirectional_s %.6g\n", pb.medianCost);
      std::printf("time_to_1pct_worst_pair_bidirectional_s %.6g (%s)\n", pb.worstCost / 1e-4, pb.worstPair.c_str());
    }
    if (b.replay.queries > 0) std::printf("efficiency %.4g\n", b.efficiency);
    else std::printf("efficiency n/a (the position made no query)\n");
    return kExitOk;
  };
}

}  // namespace glint::app
