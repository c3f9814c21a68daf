// Runtime overhead per frame set: the stress pipeline (pools, ring, flow
// graph with two parallel stages, sequencer, serial stage, sink, trace) with
// zero-cost stages, unthrottled, replay policy (every frame processed).
#include "pipelines/stress/stress.hpp"

#include <benchmark/benchmark.h>

namespace {

void BM_PipelineZeroCostFrameSets(benchmark::State& state) {
  hullcap::pipelines::StressOptions o;
  o.cameras = static_cast<int>(state.range(0));
  o.fps = 0;
  o.seconds = 1.0;
  o.policy = hullcap::flow::SourcePolicy::kReplay;
  o.in_flight = static_cast<int>(state.range(1));
  double frames = 0, seconds = 0, p99 = 0, cpu = 0;
  for (auto _ : state) {
    const auto r = hullcap::pipelines::run_stress(o);
    frames += static_cast<double>(r.summary.frames);
    seconds += r.summary.seconds;
    p99 = std::max(p99, r.summary.end_to_end.p99_ms);
    cpu += r.cpu_seconds;
    state.SetIterationTime(r.summary.seconds);
  }
  state.counters["frame_sets_per_s"] = benchmark::Counter(frames / seconds);
  state.counters["us_per_frame_set"] = benchmark::Counter(seconds / frames * 1e6);
  state.counters["worst_p99_ms"] = benchmark::Counter(p99);
  // Load-independent: process CPU time per frame set.
  state.counters["cpu_us_per_frame_set"] = benchmark::Counter(cpu / frames * 1e6);
}
BENCHMARK(BM_PipelineZeroCostFrameSets)
    ->ArgsProduct({{4, 8}, {4, 8}})
    ->ArgNames({"cameras", "in_flight"})
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
