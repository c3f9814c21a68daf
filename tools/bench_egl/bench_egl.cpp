// EGL carving speed per method, beside the CPU carver and gold in the same
// run (ratios are what to compare on a shared machine): a standing person's
// masks, 4 cameras; 64^3 at 320x240 and 128^3 at 640x480 (and 256^3).
#include "actors/carving/carver.hpp"
#include "actors/carving/egl/egl_carver.hpp"
#include "actors/carving/synthetic.hpp"

#if defined(HULLCAP_BENCH_VISIBILITY)
#include "actors/visibility/egl/egl_visibility.hpp"
#include "actors/visibility/visibility.hpp"
#endif

#include <benchmark/benchmark.h>
#include <spdlog/spdlog.h>

#include <map>

namespace hullcap {
namespace {

struct Input {
  Rig rig;
  std::vector<cv::Mat> masks;
};

const Input& input(int width, int height) {
  static std::map<std::pair<int, int>, Input> cache;
  auto it = cache.find({width, height});
  if (it == cache.end()) {
    RingRigOptions o;
    o.cameras = 4;
    o.width = width;
    o.height = height;
    Input in{ring_rig(o), {}};
    in.masks = render_capsule_masks(in.rig, standing_person());
    it = cache.emplace(std::make_pair(width, height), std::move(in)).first;
  }
  return it->second;
}

// args: grid n, image width, height; method -1 = gold, -2 = cpu, else EglCarveMethod.
void BM_Carve(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Input& in = input(static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  const auto method = static_cast<int>(state.range(3));
  CarveOptions options;
  options.grid = GridSpec::default_volume(n);
  Expected<std::unique_ptr<Carver>> carver = Expected<std::unique_ptr<Carver>>::failure("none");
  if (method < 0) {
    options.backend = method == -1 ? CarveBackend::kGold : CarveBackend::kCpu;
    carver = Carver::create(options);
  } else {
    EglCarverOptions egl;
    egl.method = static_cast<EglCarveMethod>(method);
    carver = create_egl_carver(options, egl);
  }
  if (!carver) {
    state.SkipWithError(carver.error().c_str());
    return;
  }
  Occupancy out;
  (*carver)->carve(in.rig, in.masks, out);  // warm-up: first upload, shader JIT
  for (auto _ : state) {
    (*carver)->carve(in.rig, in.masks, out);
    benchmark::DoNotOptimize(out.words().data());
  }
  state.SetLabel((*carver)->name());
  state.counters["reconstructions_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["voxels"] = static_cast<double>(out.count());
}

void carve_args(benchmark::internal::Benchmark* b) {
  const int methods[] = {-1, -2, static_cast<int>(EglCarveMethod::kBlend),
                         static_cast<int>(EglCarveMethod::kSinglePass),
                         static_cast<int>(EglCarveMethod::kCompute)};
  for (int m : methods) b->Args({64, 320, 240, m});
  for (int m : methods) b->Args({128, 640, 480, m});
  for (int m : methods) {
    if (m != -1) b->Args({256, 640, 480, m});  // gold at 256^3 takes tens of ms per carve
  }
  b->ArgNames({"grid", "w", "h", "method"})->Unit(benchmark::kMillisecond)->UseRealTime();
}

BENCHMARK(BM_Carve)->Apply(carve_args);

#if defined(HULLCAP_BENCH_VISIBILITY)
// Visibility + skin voxels of the carved person at 128^3, 4 cameras at
// 640x480, item buffer at half resolution; args: backend 0 = cpu, 1 = egl.
void BM_Visibility(benchmark::State& state) {
  const Input& in = input(640, 480);
  CarveOptions co;
  co.grid = GridSpec::default_volume(static_cast<int>(state.range(0)));
  co.backend = CarveBackend::kCpu;
  auto carver = Carver::create(co);
  Occupancy hull;
  (*carver)->carve(in.rig, in.masks, hull);
  std::vector<cv::Mat> skin;
  for (const cv::Mat& m : in.masks) {
    cv::Mat s = cv::Mat::zeros(m.size(), CV_8UC1);
    m.rowRange(0, m.rows / 4).copyTo(s.rowRange(0, m.rows / 4));  // the head region as "skin"
    skin.push_back(s);
  }
  VisibilityOptions vo;
  vo.backend = state.range(1) == 0 ? VisibilityBackend::kCpu : VisibilityBackend::kEgl;
  auto vis = Visibility::create(vo);
  if (!vis) {
    state.SkipWithError(vis.error().c_str());
    return;
  }
  ReconstructionSets sets;
  (*vis)->compute(in.rig, hull, skin, sets);
  for (auto _ : state) {
    (*vis)->compute(in.rig, hull, skin, sets);
    benchmark::DoNotOptimize(sets.visible.data());
  }
  state.SetLabel((*vis)->name());
  state.counters["visible"] = static_cast<double>(sets.visible.size());
  state.counters["skin"] = static_cast<double>(sets.skin.size());
}
BENCHMARK(BM_Visibility)
    ->Args({128, 0})
    ->Args({128, 1})
    ->ArgNames({"grid", "egl"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
#endif

}  // namespace
}  // namespace hullcap

int main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
