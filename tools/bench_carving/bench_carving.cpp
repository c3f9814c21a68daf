// Carving benchmarks, one problem and several implementations side by side:
// gold (per voxel), cpu (coarse-to-fine) and, when built with Open3D, its
// VoxelGrid::CarveSilhouette on the same masks; plus visibility + skin.
// Each case: 4 cameras around a standing person; mask preparation included.
#include "actors/carving/carver.hpp"
#include "actors/carving/synthetic.hpp"
#include "actors/visibility/visibility.hpp"

#if defined(HULLCAP_BENCH_OPEN3D)
#include "tools/bench_carving/open3d_peer.hpp"
#endif

#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <tuple>

namespace hullcap {
namespace {

struct Scene {
  Rig rig;
  std::vector<cv::Mat> masks;
};

const Scene& scene(int width, int height) {
  static std::map<std::pair<int, int>, Scene> cache;
  auto it = cache.find({width, height});
  if (it == cache.end()) {
    RingRigOptions o;
    o.width = width;
    o.height = height;
    Scene s;
    s.rig = ring_rig(o);
    s.masks = render_capsule_masks(s.rig, standing_person());
    it = cache.emplace(std::make_pair(width, height), std::move(s)).first;
  }
  return it->second;
}

// Args: grid N, image width, image height.
void carve_case(benchmark::State& state, CarveBackend backend) {
  const int n = static_cast<int>(state.range(0));
  const Scene& s = scene(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  CarveOptions o;
  o.grid = GridSpec::default_volume(n);
  o.backend = backend;
  auto created = Carver::create(o);
  if (!created.ok()) {
    state.SkipWithError(created.error().c_str());
    return;
  }
  auto carver = std::move(created.value());
  Occupancy out;
  for (auto _ : state) {
    carver->carve(s.rig, s.masks, out);
    benchmark::DoNotOptimize(out.words().data());
  }
  state.counters["reconstructions_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["occupied"] = static_cast<double>(out.count());
}

void BM_CarveGold(benchmark::State& state) { carve_case(state, CarveBackend::kGold); }
void BM_CarveCpu(benchmark::State& state) { carve_case(state, CarveBackend::kCpu); }
void BM_CarveEgl(benchmark::State& state) { carve_case(state, CarveBackend::kEgl); }

#define HULLCAP_CARVE_ARGS ->Args({64, 320, 240})->Args({128, 640, 480})->Args({256, 640, 480})
BENCHMARK(BM_CarveCpu) HULLCAP_CARVE_ARGS->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CarveGold) HULLCAP_CARVE_ARGS->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CarveEgl) HULLCAP_CARVE_ARGS->UseRealTime()->Unit(benchmark::kMillisecond);

#if defined(HULLCAP_BENCH_OPEN3D)
void BM_CarveOpen3d(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scene& s = scene(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  Open3dCarver peer(s.rig, s.masks, GridSpec::default_volume(n));
  std::size_t kept = 0;
  for (auto _ : state) {
    kept = peer.carve();
    benchmark::DoNotOptimize(kept);
  }
  state.counters["reconstructions_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["occupied"] = static_cast<double>(kept);
}
BENCHMARK(BM_CarveOpen3d)
    ->Args({64, 320, 240})
    ->Args({128, 640, 480})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
#endif

// Visibility + skin voxels on the carved person. Arg: grid N (640x480).
void BM_VisibilitySkin(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Scene& s = scene(640, 480);
  CarveOptions o;
  o.grid = GridSpec::default_volume(n);
  Occupancy hull;
  Carver::create(o).value()->carve(s.rig, s.masks, hull);
  VisibilityOptions vo;
  vo.downsample = static_cast<int>(state.range(1));
  auto vis = std::move(Visibility::create(vo).value());
  ReconstructionSets sets;
  for (auto _ : state) {
    vis->compute(s.rig, hull, s.masks, sets);
    benchmark::DoNotOptimize(sets.skin.data());
  }
  state.counters["surface"] = static_cast<double>(sets.surface.size());
  state.counters["visible"] = static_cast<double>(sets.visible.size());
}
BENCHMARK(BM_VisibilitySkin)
    ->Args({128, 2})
    ->Args({128, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// Side by side in one run, as ratios (the machine may be shared): cpu, gold
// and, when built in, Open3D on the same masks. Each timed for >= `seconds`.
template <typename Fn>
double rate(double seconds, Fn&& fn) {
  fn();
  const auto start = std::chrono::steady_clock::now();
  int runs = 0;
  double elapsed = 0;
  do {
    fn();
    ++runs;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  } while (runs < 2 || elapsed < seconds);
  return runs / elapsed;
}

void print_side_by_side(int n, int width, int height) {
  const Scene& s = scene(width, height);
  CarveOptions o;
  o.grid = GridSpec::default_volume(n);
  auto cpu = std::move(Carver::create(o).value());
  o.backend = CarveBackend::kGold;
  auto gold = std::move(Carver::create(o).value());
  Occupancy a, b;
  const double r_cpu = rate(1.0, [&] { cpu->carve(s.rig, s.masks, a); });
  const double r_gold = rate(0.5, [&] { gold->carve(s.rig, s.masks, b); });
  std::printf("side-by-side %d^3 @%dx%d, 4 cameras: cpu %.1f/s, gold %.2f/s (cpu/gold %.1fx, %s)",
              n, width, height, r_cpu, r_gold, r_cpu / r_gold, a == b ? "identical" : "DIFFERENT");
#if defined(HULLCAP_BENCH_OPEN3D)
  Open3dCarver peer(s.rig, s.masks, o.grid);
  std::size_t kept = 0;
  const double r_o3d = rate(0.1, [&] { kept = peer.carve(); });
  const Eigen::Vector3d v = o.grid.voxel_size();
  std::printf(
      ", open3d %.3f/s (cpu/open3d %.0fx; open3d kept %zu voxels = %.1f l, cpu %lld = %.1f l)",
      r_o3d, r_cpu / r_o3d, kept, 1e3 * static_cast<double>(kept) * peer.voxel_volume(),
      static_cast<long long>(a.count()), 1e3 * static_cast<double>(a.count()) * v.prod());
#endif
  std::printf("\n");
}

}  // namespace
}  // namespace hullcap

int main(int argc, char** argv) {
  // --no_side_by_side skips the ratio table (Google Benchmark never sees it).
  bool side_by_side = true;
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--no_side_by_side") {
      side_by_side = false;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  if (side_by_side) {
    hullcap::print_side_by_side(64, 320, 240);
    hullcap::print_side_by_side(128, 640, 480);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
