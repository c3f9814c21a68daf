// Tracker cost per frame on a synthetic walking body (issue 6 target:
// <= 3 ms per frame at 128^3), and the voxel-set primitives it is built on.
// Run: bench_tracking [--benchmark_filter=...]; times are per frame.
#include "actors/tracking/synthetic_body.hpp"
#include "actors/tracking/tracker.hpp"
#include "runtime/voxelset/components.hpp"

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <numbers>
#include <span>
#include <string>
#include <vector>

namespace hullcap {
namespace {

// One second of walking with arm swing, voxelised once; played forwards then
// backwards so that the sequence loops without a jump.
const std::vector<SyntheticSets>& walk(int n) {
  static std::vector<SyntheticSets> cache[2];
  auto& frames = cache[n >= 128 ? 1 : 0];
  if (!frames.empty()) return frames;
  const GridSpec g = GridSpec::default_volume(n);
  for (int i = 0; i < 30; ++i) {
    PuppetParams p;
    const double ph = 2 * std::numbers::pi * i / 30.0;
    p.position = {-0.2 + 0.4 * i / 30.0, 0.0};
    p.hip_flexion = {0.35 * std::sin(ph), -0.35 * std::sin(ph)};
    p.knee_flexion = {0.4 * std::max(0.0, -std::sin(ph)), 0.4 * std::max(0.0, std::sin(ph))};
    p.arm_flexion = {-0.3 * std::sin(ph), 0.3 * std::sin(ph)};
    frames.emplace_back();
    voxelise_body(puppet_pose(p), g, frames.back());
  }
  return frames;
}

void BM_TrackerUpdate(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const bool hull = state.range(1) != 0;
  const bool with_cameras = state.range(2) != 0;
  const GridSpec g = GridSpec::default_volume(n);
  const auto& frames = walk(n);
  TrackerOptions o;
  o.use_hull = hull;
  Tracker tracker(o);
  // Four cameras on the volume's sides, as the studio's default rig (the
  // chest's widths across their lines of sight: torso_width_heading), or none.
  const std::array<Eigen::Vector3d, 4> rig{Eigen::Vector3d(3, 0, 1.2), Eigen::Vector3d(0, 3, 1.2),
                                           Eigen::Vector3d(-3, 0, 1.2),
                                           Eigen::Vector3d(0, -3, 1.2)};
  const std::span<const Eigen::Vector3d> cameras =
      with_cameras ? std::span<const Eigen::Vector3d>(rig) : std::span<const Eigen::Vector3d>();
  int i = 0;
  int tracked = 0;
  for (auto _ : state) {
    const int k = i % 60;
    const SyntheticSets& f = frames[static_cast<std::size_t>(k < 30 ? k : 59 - k)];
    const PoseResult r = tracker.update(TrackerInput{g, &f.hull, f.surface, f.skin, i, cameras});
    tracked += r.state == TrackState::kTracking ? 1 : 0;
    benchmark::DoNotOptimize(r.joints);
    ++i;
  }
  state.counters["tracked_fraction"] = static_cast<double>(tracked) / std::max(1, i);
  state.counters["hull_voxels"] = static_cast<double>(frames[0].hull.count());
  state.SetLabel(std::string(hull ? "active = solid hull" : "active = visible surface") +
                 (with_cameras ? ", 4 cameras" : ", no cameras"));
}
BENCHMARK(BM_TrackerUpdate)
    ->ArgNames({"grid", "hull", "cameras"})
    ->Args({128, 1, 1})
    ->Args({128, 1, 0})
    ->Args({128, 0, 1})
    ->Args({64, 1, 1})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

// The first frames of a track: initialisation, then the refine frames, on
// which the body is measured (stature, shoulders, arm pairs, crotch, hips),
// each scoring more than a tracked frame does. The track is reset (as a lost
// track is) every refine_frames + 1 frames; times are per frame.
void BM_TrackerRefineFrames(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const GridSpec g = GridSpec::default_volume(n);
  const auto& frames = walk(n);
  const TrackerOptions o;
  const int count = o.refine_frames + 1;
  Tracker tracker(o);
  int i = 0;
  int tracked = 0;
  for (auto _ : state) {
    if (i == count) {
      tracker.reset();
      i = 0;
    }
    const SyntheticSets& f = frames[static_cast<std::size_t>(i % 30)];
    const PoseResult r = tracker.update(TrackerInput{g, &f.hull, f.surface, f.skin, i, {}});
    tracked += r.state == TrackState::kTracking ? 1 : 0;
    benchmark::DoNotOptimize(r.joints);
    ++i;
  }
  state.counters["tracked_fraction"] =
      static_cast<double>(tracked) / std::max<double>(1, static_cast<double>(state.iterations()));
}
BENCHMARK(BM_TrackerRefineFrames)
    ->ArgNames({"grid"})
    ->Arg(128)
    ->Arg(64)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

void BM_ComponentsOfTheHull(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const GridSpec g = GridSpec::default_volume(n);
  const std::vector<std::uint32_t> ids = walk(n)[0].hull.indices();
  ComponentLabeler labeler;
  Components comps;
  for (auto _ : state) {
    labeler.label(g, ids, comps);
    benchmark::DoNotOptimize(comps.members.data());
  }
  state.counters["voxels"] = static_cast<double>(ids.size());
}
BENCHMARK(BM_ComponentsOfTheHull)->Arg(128)->Arg(64)->Unit(benchmark::kMicrosecond);

void BM_InertiaOfTheHull(benchmark::State& state) {
  const GridSpec g = GridSpec::default_volume(128);
  const std::vector<std::uint32_t> ids = walk(128)[0].hull.indices();
  std::vector<Point3f> pts;
  voxel_centres(g, ids, pts);
  for (auto _ : state) {
    const Inertia in = inertia(pts);
    benchmark::DoNotOptimize(in.axes);
  }
  state.counters["voxels"] = static_cast<double>(ids.size());
}
BENCHMARK(BM_InertiaOfTheHull)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hullcap

BENCHMARK_MAIN();
