// Studio speed: frame sets rendered per second (4 cameras, 640x480 unless
// given), on all cores and on one, and JPEG encoding of the rendered frames
// by OpenCV and by libturbojpeg side by side.
#include "actors/studio/renderer.hpp"
#include "actors/studio/rig.hpp"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgcodecs.hpp>

#include <ctime>
#include <map>
#include <memory>
#include <tuple>

#ifdef HULLCAP_HAVE_TURBOJPEG
#include <turbojpeg.h>
#endif

namespace hullcap {
namespace {

// CPU seconds of the whole process (all threads): on a machine shared with
// other work, CPU time per frame set says what the code costs whatever the
// wall clock does.
double process_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void set_counters(benchmark::State& state, double cpu_s) {
  const auto n = static_cast<double>(state.iterations());
  state.counters["frame_sets_per_s"] = benchmark::Counter(n, benchmark::Counter::kIsRate);
  state.counters["cpu_ms_per_frame_set"] = 1e3 * cpu_s / n;
}

struct Studio {
  std::unique_ptr<Renderer> renderer;
  std::vector<BodyPose> poses;
  std::vector<cv::Mat> images, sils, skins;
  std::vector<CameraTargets> targets;
};

// One studio per (cameras, width, height), built once: construction
// precomputes rays and backgrounds, which is not what is measured.
Studio& studio(int cameras, int width, int height) {
  static std::map<std::tuple<int, int, int>, std::unique_ptr<Studio>> cache;
  auto& s = cache[{cameras, width, height}];
  if (!s) {
    s = std::make_unique<Studio>();
    RigOptions ro;
    ro.cameras = cameras;
    ro.width = width;
    ro.height = height;
    RenderOptions opt;
    opt.noise = 2;
    s->renderer = std::make_unique<Renderer>(make_rig(ro), opt);
    // A performer turning and walking across the volume.
    for (int i = 0; i < 30; ++i) {
      s->poses.push_back(standing_pose(1.75, -0.5 + i / 30.0, 0.3 * std::sin(i * 0.2), i * 0.2));
    }
    const auto n = static_cast<std::size_t>(cameras);
    s->images.resize(n);
    s->sils.resize(n);
    s->skins.resize(n);
    s->targets.resize(n);
    for (std::size_t c = 0; c < n; ++c) s->targets[c] = {&s->images[c], &s->sils[c], &s->skins[c]};
  }
  return *s;
}

void render_frames(benchmark::State& state, bool masks) {
  Studio& s = studio(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)),
                     static_cast<int>(state.range(2)));
  std::vector<CameraTargets> targets = s.targets;
  if (!masks) {
    for (auto& t : targets) t.silhouette = t.skin = nullptr;
  }
  std::uint64_t frame = 0;
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    const Scene scene = s.renderer->prepare(s.poses[frame % s.poses.size()]);
    s.renderer->render_all(scene, frame, targets);
    benchmark::DoNotOptimize(s.images[0].data);
    ++frame;
  }
  set_counters(state, process_cpu_s() - cpu0);
}

void BM_Render(benchmark::State& state) { render_frames(state, false); }
void BM_RenderWithMasks(benchmark::State& state) { render_frames(state, true); }
void BM_RenderOneThread(benchmark::State& state) {
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  render_frames(state, false);
}

BENCHMARK(BM_Render)
    ->Args({4, 640, 480})
    ->Args({4, 320, 240})
    ->Args({8, 640, 480})
    ->Args({4, 1280, 720})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderWithMasks)->Args({4, 640, 480})->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RenderOneThread)->Args({4, 640, 480})->UseRealTime()->Unit(benchmark::kMillisecond);

// The frames being encoded: one rendered 4 x 640x480 frame set.
const std::vector<cv::Mat>& frame_set() {
  static const std::vector<cv::Mat> images = [] {
    Studio& s = studio(4, 640, 480);
    std::vector<CameraTargets> targets = s.targets;
    s.renderer->render_all(s.renderer->prepare(s.poses[0]), 0, targets);
    std::vector<cv::Mat> out;
    for (const auto& m : s.images) out.push_back(m.clone());
    return out;
  }();
  return images;
}

void BM_EncodeJpegOpenCV(benchmark::State& state) {
  const auto& images = frame_set();
  const int quality = static_cast<int>(state.range(0));
  std::vector<std::vector<unsigned char>> bytes(images.size());
  std::size_t total = 0;
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, images.size(), [&](std::size_t c) {
      cv::imencode(".jpg", images[c], bytes[c], {cv::IMWRITE_JPEG_QUALITY, quality});
    });
    total = 0;
    for (const auto& b : bytes) total += b.size();
  }
  set_counters(state, process_cpu_s() - cpu0);
  state.counters["kB_per_frame_set"] = static_cast<double>(total) / 1024.0;
}
BENCHMARK(BM_EncodeJpegOpenCV)->Arg(90)->Arg(95)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_EncodePngOpenCV(benchmark::State& state) {
  const auto& images = frame_set();
  std::vector<std::vector<unsigned char>> bytes(images.size());
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, images.size(), [&](std::size_t c) {
      cv::imencode(".png", images[c], bytes[c], {cv::IMWRITE_PNG_COMPRESSION, 1});
    });
  }
  set_counters(state, process_cpu_s() - cpu0);
}
BENCHMARK(BM_EncodePngOpenCV)->UseRealTime()->Unit(benchmark::kMillisecond);

#ifdef HULLCAP_HAVE_TURBOJPEG
void BM_EncodeJpegTurbo(benchmark::State& state) {
  const auto& images = frame_set();
  const int quality = static_cast<int>(state.range(0));
  struct Handle {
    tjhandle h = tjInitCompress();
    ~Handle() { tjDestroy(h); }
  };
  std::vector<Handle> handles(images.size());
  std::vector<unsigned char*> buffers(images.size(), nullptr);
  std::vector<unsigned long> sizes(images.size(), 0);
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    tbb::parallel_for(std::size_t{0}, images.size(), [&](std::size_t c) {
      const cv::Mat& m = images[c];
      tjCompress2(handles[c].h, m.data, m.cols, static_cast<int>(m.step), m.rows, TJPF_BGR,
                  &buffers[c], &sizes[c], TJSAMP_420, quality, TJFLAG_FASTDCT);
    });
  }
  std::size_t total = 0;
  for (std::size_t c = 0; c < images.size(); ++c) {
    total += sizes[c];
    tjFree(buffers[c]);
  }
  set_counters(state, process_cpu_s() - cpu0);
  state.counters["kB_per_frame_set"] = static_cast<double>(total) / 1024.0;
}
BENCHMARK(BM_EncodeJpegTurbo)->Arg(90)->Arg(95)->UseRealTime()->Unit(benchmark::kMillisecond);
#endif

}  // namespace
}  // namespace hullcap

BENCHMARK_MAIN();
