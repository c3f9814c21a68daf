// Segmentation speed: 4 x 640x480 frame sets through ours and through the
// plain OpenCV baseline in the same run (items = pixels, so the rate column
// reads as pixels per second), plus each stage of ours on one camera.
#include "actors/segmentation/baseline.hpp"
#include "actors/segmentation/segmenter.hpp"
#include "actors/segmentation/synthetic.hpp"

#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <vector>

namespace hullcap {
namespace {

struct Scenes {
  std::vector<SyntheticScene> scenes;
  std::vector<std::vector<cv::Mat>> backgrounds;
  std::vector<cv::Mat> frames;
  explicit Scenes(int cameras, int w = 640, int h = 480) {
    for (int i = 0; i < cameras; ++i) {
      SyntheticOptions o;
      o.width = w;
      o.height = h;
      o.seed = 100 + static_cast<std::uint32_t>(i);
      o.offset = 0.04 * (i - cameras / 2);
      scenes.push_back(make_synthetic_scene(o));
      backgrounds.push_back({scenes.back().background});
      frames.push_back(scenes.back().frame);
    }
  }
  [[nodiscard]] std::int64_t pixels() const {
    return static_cast<std::int64_t>(frames.size()) * frames[0].rows * frames[0].cols;
  }
};

void BM_MaskSet(benchmark::State& state) {
  const Scenes s(static_cast<int>(state.range(0)));
  MaskSetSegmenter seg({}, s.backgrounds);
  MaskSet out;
  for (auto _ : state) {
    seg.segment(s.frames, out);
    benchmark::DoNotOptimize(out.silhouettes[0].data);
  }
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_MaskSet)->Arg(4)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_Baseline(benchmark::State& state) {
  const Scenes s(static_cast<int>(state.range(0)));
  std::vector<BaselineBuffers> buffers(s.frames.size());
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, s.frames.size(), [&](std::size_t i) {
      segment_baseline(s.frames[i], s.backgrounds[i][0], 30, buffers[i]);
    });
    benchmark::DoNotOptimize(buffers[0].labels.data);
  }
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_Baseline)->Arg(4)->UseRealTime()->Unit(benchmark::kMillisecond);

// Stages on one camera, one thread.
void BM_StageClassify(benchmark::State& state) {
  const Scenes s(1);
  const BackgroundModel m(s.backgrounds[0], {});
  cv::Mat out(s.frames[0].size(), CV_8UC1);
  for (auto _ : state) benchmark::DoNotOptimize(m.classify(s.frames[0], out));
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_StageClassify)->Unit(benchmark::kMicrosecond);

void BM_StageCleanup(benchmark::State& state) {
  const Scenes s(1);
  const BackgroundModel m(s.backgrounds[0], {});
  cv::Mat raw(s.frames[0].size(), CV_8UC1), work, out(s.frames[0].size(), CV_8UC1);
  m.classify(s.frames[0], raw);
  CleanupOptions o;
  o.morphology_radius = static_cast<int>(state.range(0));
  RunCleaner c(o);
  for (auto _ : state) {
    raw.copyTo(work);
    benchmark::DoNotOptimize(c.run(work, out));
  }
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_StageCleanup)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_StageCleanupOpenCv(benchmark::State& state) {
  const Scenes s(1);
  const BackgroundModel m(s.backgrounds[0], {});
  cv::Mat raw(s.frames[0].size(), CV_8UC1), out;
  m.classify(s.frames[0], raw);
  CleanupOptions o;
  o.morphology_radius = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(cleanup_reference(raw, o, out));
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_StageCleanupOpenCv)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_StageSkin(benchmark::State& state) {
  const Scenes s(1);
  const BackgroundModel m(s.backgrounds[0], {});
  cv::Mat raw(s.frames[0].size(), CV_8UC1), sil(s.frames[0].size(), CV_8UC1),
      skin(s.frames[0].size(), CV_8UC1);
  m.classify(s.frames[0], raw);
  RunCleaner c;
  c.run(raw, sil);
  const auto lut = load_skin_classifier({});
  for (auto _ : state) benchmark::DoNotOptimize(lut->classify(s.frames[0], c.spans(), sil, skin));
  state.SetItemsProcessed(state.iterations() * s.pixels());
}
BENCHMARK(BM_StageSkin)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hullcap

BENCHMARK_MAIN();
