// `hullcap bench segment`: silhouette + skin speed on studio frames (or a
// synthetic scene), side by side with the plain OpenCV absdiff + threshold +
// connectedComponents baseline in the same run; with --accuracy, silhouette
// IoU and skin precision / recall per camera against a take's true masks.
#include "actors/segmentation/baseline.hpp"
#include "actors/segmentation/segmenter.hpp"
#include "actors/segmentation/synthetic.hpp"
#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"
#include "runtime/take/take.hpp"
#include "tools/hullcap/command.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <memory>

namespace hullcap {
namespace {

struct BenchSegmentArgs {
  int cameras = 0;  // 0 = the take's, or 4
  std::string size = "640x480";
  std::string take;
  double seconds = 2.0;
  int frames = 0;  // 0 = all (accuracy) / 30 (speed)
  bool accuracy = false;
  double baseline_threshold = 30;
  SegmentationOptions options;
  bool no_fill_holes = false;
  bool no_refine_edges = false;
  std::string dump;  // folder: write frame 0's masks and an error overlay per camera
};

std::int64_t cpu_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

cv::Size parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0;
  if (std::sscanf(s.c_str(), "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w < 16 ||
      h < 16 || w > 8192 || h > 8192)
    throw Error(fmt::format("--size: expected WxH, e.g. 640x480 (got '{}')", s));
  return {w, h};
}

struct Input {
  std::string what;
  std::vector<std::vector<cv::Mat>> backgrounds;            // [camera]
  std::vector<std::vector<cv::Mat>> frames;                 // [frame set][camera]
  std::vector<std::vector<cv::Mat>> sil_truth, skin_truth;  // [frame set][camera], optional
  std::unique_ptr<TakeReader> take;
};

Input synthetic_input(int cameras, cv::Size size) {
  Input in;
  in.what = fmt::format("synthetic scene, {} cameras {}x{}", cameras, size.width, size.height);
  const int sets = 8;
  in.backgrounds.resize(static_cast<std::size_t>(cameras));
  in.frames.resize(sets);
  in.sil_truth.resize(sets);
  in.skin_truth.resize(sets);
  for (int f = 0; f < sets; ++f)
    for (int c = 0; c < cameras; ++c) {
      SyntheticOptions o;
      o.width = size.width;
      o.height = size.height;
      o.seed = static_cast<std::uint32_t>(1000 * c + f + 1);
      o.offset = 0.03 * (f - sets / 2) + 0.02 * c;
      SyntheticScene s = make_synthetic_scene(o);
      if (f == 0) in.backgrounds[static_cast<std::size_t>(c)] = {s.background};
      in.frames[f].push_back(s.frame);
      in.sil_truth[f].push_back(s.silhouette);
      in.skin_truth[f].push_back(s.skin);
    }
  return in;
}

Input take_input(const std::string& dir, int cameras, int frames, bool masks) {
  Input in;
  in.take = std::make_unique<TakeReader>(dir);
  const TakeReader& t = *in.take;
  const int n = cameras > 0 ? std::min(cameras, t.cameras()) : t.cameras();
  const int f = frames > 0 ? std::min(frames, t.frames()) : t.frames();
  if (masks && !t.has_masks())
    throw Error(fmt::format("{}: --accuracy needs a take written with --masks", dir));
  in.what = fmt::format("take {}, {} of {} cameras {}x{}, {} frames", dir, n, t.cameras(),
                        t.info().width, t.info().height, f);
  for (int c = 0; c < n; ++c) in.backgrounds.push_back({t.read_background(c)});
  in.frames.resize(static_cast<std::size_t>(f));
  if (masks) {
    in.sil_truth.resize(static_cast<std::size_t>(f));
    in.skin_truth.resize(static_cast<std::size_t>(f));
  }
  tbb::parallel_for(0, f, [&](int i) {
    for (int c = 0; c < n; ++c) {
      in.frames[i].push_back(t.read_frame(i, c));
      if (masks) {
        cv::Mat sil, skin;
        t.read_masks(i, c, sil, skin);
        in.sil_truth[i].push_back(sil);
        in.skin_truth[i].push_back(skin);
      }
    }
  });
  return in;
}

struct Counts {
  double inter = 0, uni = 0, truth = 0, skin_tp = 0, skin_fp = 0, skin_fn = 0;
  int empty = 0, covered = 0;
};

// Writes, per camera, frame 0's silhouette and skin, and (with truth) an
// overlay: green = missed person, red = false foreground, magenta = skin.
void dump_masks(MaskSetSegmenter& seg, const Input& in, const std::string& dir) {
  std::filesystem::create_directories(dir);
  MaskSet out;
  seg.segment(in.frames[0], out);
  for (std::size_t c = 0; c < out.silhouettes.size(); ++c) {
    const std::string base = fmt::format("{}/cam{}", dir, c);
    cv::imwrite(base + "_sil.png", out.silhouettes[c]);
    cv::imwrite(base + "_skin.png", out.skins[c]);
    if (in.sil_truth.empty()) continue;
    cv::Mat overlay = in.frames[0][c] / 2;
    const cv::Mat& t = in.sil_truth[0][c];
    overlay.setTo(cv::Scalar(0, 255, 0), t & ~out.silhouettes[c]);
    overlay.setTo(cv::Scalar(0, 0, 255), out.silhouettes[c] & ~t);
    overlay.setTo(cv::Scalar(255, 0, 255), out.skins[c]);
    cv::imwrite(base + "_errors.png", overlay);
  }
  std::printf("wrote frame 0's masks to %s\n", dir.c_str());
}

void run_accuracy(MaskSetSegmenter& seg, const Input& in, const std::vector<std::string>& names) {
  const std::size_t n = in.backgrounds.size();
  std::vector<Counts> counts(n);
  MaskSet out;
  for (std::size_t f = 0; f < in.frames.size(); ++f) {
    seg.segment(in.frames[f], out);
    for (std::size_t c = 0; c < n; ++c) {
      const cv::Mat& ts = in.sil_truth[f][c];
      const cv::Mat& tk = in.skin_truth[f][c];
      Counts& k = counts[c];
      k.inter += cv::countNonZero(out.silhouettes[c] & ts);
      k.uni += cv::countNonZero(out.silhouettes[c] | ts);
      k.truth += cv::countNonZero(ts);
      k.skin_tp += cv::countNonZero(out.skins[c] & tk);
      k.skin_fp += cv::countNonZero(out.skins[c] & ~tk);
      k.skin_fn += cv::countNonZero(~out.skins[c] & tk);
      k.empty += out.stats[c].empty ? 1 : 0;
      k.covered += out.stats[c].covered ? 1 : 0;
    }
  }
  std::printf("%-8s %8s %8s %8s %10s %10s %6s %8s\n", "camera", "IoU", "missed", "extra",
              "skin_prec", "skin_rec", "empty", "covered");
  Counts all;
  double iou_min = 1;
  for (std::size_t c = 0; c < n; ++c) {
    const Counts& k = counts[c];
    const double iou = k.uni > 0 ? k.inter / k.uni : 1.0;
    iou_min = std::min(iou_min, iou);
    std::printf("%-8s %8.4f %8.4f %8.4f %10.4f %10.4f %6d %8d\n", names[c].c_str(), iou,
                k.truth > 0 ? (k.truth - k.inter) / k.truth : 0.0,
                k.truth > 0 ? (k.uni - k.truth) / k.truth : 0.0,
                k.skin_tp + k.skin_fp > 0 ? k.skin_tp / (k.skin_tp + k.skin_fp) : 1.0,
                k.skin_tp + k.skin_fn > 0 ? k.skin_tp / (k.skin_tp + k.skin_fn) : 1.0, k.empty,
                k.covered);
    all.inter += k.inter;
    all.uni += k.uni;
    all.skin_tp += k.skin_tp;
    all.skin_fp += k.skin_fp;
    all.skin_fn += k.skin_fn;
  }
  const double prec = all.skin_tp + all.skin_fp > 0 ? all.skin_tp / (all.skin_tp + all.skin_fp) : 1;
  const double rec = all.skin_tp + all.skin_fn > 0 ? all.skin_tp / (all.skin_tp + all.skin_fn) : 1;
  std::printf("%-8s %8.4f %10.4f %10.4f\n", "all", all.uni > 0 ? all.inter / all.uni : 1.0, prec,
              rec);
  std::printf("iou=%.4f iou_min=%.4f skin_precision=%.4f skin_recall=%.4f frames=%zu\n",
              all.uni > 0 ? all.inter / all.uni : 1.0, iou_min, prec, rec, in.frames.size());
}

struct Timing {
  std::int64_t wall = 0, cpu = 0, sets = 0;
};

int run(const BenchSegmentArgs& a) {
  const cv::Size size = parse_size(a.size);
  if (a.seconds <= 0) throw Error("--seconds must be > 0");
  SegmentationOptions options = a.options;
  options.cleanup.fill_holes = !a.no_fill_holes;
  options.refine_edges = !a.no_refine_edges;
  options.check();
  Input in = a.take.empty()
                 ? synthetic_input(a.cameras > 0 ? a.cameras : 4, size)
                 : take_input(a.take, a.cameras, a.frames > 0 ? a.frames : (a.accuracy ? 0 : 30),
                              a.accuracy);
  if (!a.take.empty() && a.size != "640x480")
    spdlog::info("--size is ignored with --take (the take's size is used)");
  const Rig* rig = in.take ? &in.take->rig() : nullptr;
  Rig subset;
  if (rig != nullptr && static_cast<int>(in.backgrounds.size()) < rig->size()) {
    subset.cameras.assign(rig->cameras.begin(), rig->cameras.begin() + static_cast<std::ptrdiff_t>(
                                                                           in.backgrounds.size()));
    rig = &subset;
  }
  MaskSetSegmenter seg(options, in.backgrounds, rig);
  std::vector<std::string> names;
  for (int c = 0; c < seg.cameras(); ++c) names.push_back(seg.camera(c).camera());
  const cv::Size fs = in.backgrounds[0][0].size();
  const double mp_per_set = static_cast<double>(fs.area()) * seg.cameras() / 1e6;
  std::printf("bench segment: %s; %d worker threads; machine may be shared\n", in.what.c_str(),
              tbb::info::default_concurrency());

  if (!a.dump.empty()) dump_masks(seg, in, a.dump);
  if (a.accuracy) {
    if (in.sil_truth.empty()) throw Error("--accuracy needs true masks");
    run_accuracy(seg, in, names);
  }

  // Speed: ours and the baseline alternate in blocks so both see the same
  // machine load; wall time and process CPU time are both kept.
  MaskSet out;
  std::vector<BaselineBuffers> bb(in.backgrounds.size());
  auto ours = [&](const std::vector<cv::Mat>& frames) { seg.segment(frames, out); };
  auto baseline = [&](const std::vector<cv::Mat>& frames) {
    tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t i) {
      segment_baseline(frames[i], in.backgrounds[i][0], a.baseline_threshold, bb[i]);
    });
  };
  ours(in.frames[0]);  // first call allocates the output buffers
  baseline(in.frames[0]);
  Timing to, tb;
  std::size_t next = 0;
  const std::int64_t end = monotonic_ns() + static_cast<std::int64_t>(a.seconds * 1e9);
  auto block = [&](const auto& fn, Timing& t) {
    const std::int64_t w0 = monotonic_ns();
    const std::int64_t c0 = cpu_ns(CLOCK_PROCESS_CPUTIME_ID);
    for (int i = 0; i < 10; ++i)
      fn(in.frames[(next + static_cast<std::size_t>(i)) % in.frames.size()]);
    t.wall += monotonic_ns() - w0;
    t.cpu += cpu_ns(CLOCK_PROCESS_CPUTIME_ID) - c0;
    t.sets += 10;
  };
  while (monotonic_ns() < end) {
    block(ours, to);
    block(baseline, tb);
    next += 10;
  }
  auto line = [&](const char* name, const Timing& t) {
    const double ms = t.wall / 1e6 / static_cast<double>(t.sets);
    const double cpu_ms = t.cpu / 1e6 / static_cast<double>(t.sets);
    std::printf("%-9s %8.3f ms per frame set (wall) %9.1f megapixels/s | CPU %7.3f ms per set\n",
                name, ms, mp_per_set / (ms / 1e3), cpu_ms);
    return ms;
  };
  const double ms_ours = line("ours", to);
  const double ms_base = line("baseline", tb);
  std::printf("ours/baseline time ratio: %.2f (wall), %.2f (CPU)\n", ms_ours / ms_base,
              static_cast<double>(to.cpu) / static_cast<double>(tb.cpu) *
                  static_cast<double>(tb.sets) / static_cast<double>(to.sets));

  // Stages on camera 0, one thread, thread CPU time (robust to the load).
  {
    Segmenter& s0 = seg.camera(0);
    const auto skin = options.skin ? load_skin_classifier(options) : nullptr;
    cv::Mat raw(fs, CV_8UC1), work(fs, CV_8UC1), sil(fs, CV_8UC1), sk(fs, CV_8UC1);
    RunCleaner cleaner(options.cleanup);
    std::vector<cv::Point> removed;
    std::int64_t t_cls = 0, t_cln = 0, t_ref = 0, t_skin = 0;
    const int reps = 50;
    for (int r = 0; r < reps; ++r) {
      const cv::Mat& f = in.frames[static_cast<std::size_t>(r) % in.frames.size()][0];
      std::int64_t t0 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      s0.background().classify(f, raw);
      std::int64_t t1 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      cleaner.run(raw, sil);
      std::int64_t t2 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      if (options.refine_edges)
        s0.background().refine_edges(f, cleaner.spans(), sil, removed, options.edge_fraction);
      std::int64_t t3 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      if (skin) skin->classify(f, cleaner.spans(), sil, sk);
      std::int64_t t4 = cpu_ns(CLOCK_THREAD_CPUTIME_ID);
      t_cls += t1 - t0;
      t_cln += t2 - t1;
      t_ref += t3 - t2;
      t_skin += t4 - t3;
    }
    std::printf(
        "stages per camera (1 thread, CPU): classify %.0f us, clean-up %.0f us, edges %.0f us, "
        "skin %.0f us\n",
        t_cls / 1e3 / reps, t_cln / 1e3 / reps, t_ref / 1e3 / reps, t_skin / 1e3 / reps);
  }
  std::printf("megapixels_per_s=%.1f\n", mp_per_set / (ms_ours / 1e3));
  return 0;
}

}  // namespace
}  // namespace hullcap

HULLCAP_COMMAND(
    "bench segment",
    "silhouette + skin speed (and accuracy vs a take's true masks) beside an OpenCV "
    "baseline",
    [](CLI::App& app) -> hullcap::cli::Runner {
      auto a = std::make_shared<hullcap::BenchSegmentArgs>();
      auto& o = a->options;
      app.add_option("--cameras", a->cameras, "cameras (default: the take's, or 4)");
      app.add_option("--size", a->size, "synthetic image size WxH");
      app.add_option("--take", a->take, "take folder (hullcap studio --out T [--masks])");
      app.add_option("--seconds", a->seconds, "seconds of timing");
      app.add_option("--frames", a->frames,
                     "frames of the take to use (default: all for --accuracy, 30 for speed)");
      app.add_flag("--accuracy", a->accuracy,
                   "silhouette IoU and skin precision/recall vs true masks");
      app.add_option("--noise-floor", o.background.noise_floor,
                     "least per-pixel spread, 8-bit levels");
      app.add_option("--chroma-threshold", o.background.chroma_threshold,
                     "chromaticity distortion threshold, spreads");
      app.add_option("--brightness-threshold", o.background.brightness_threshold,
                     "brightness change threshold, spreads");
      app.add_option("--shadow-min", o.background.shadow_min_brightness,
                     "darkest shadow, fraction of the background brightness");
      app.add_option("--highlight-max", o.background.highlight_max_brightness,
                     "brightest highlight, multiple of the background brightness");
      app.add_option("--radius", o.cleanup.morphology_radius, "morphology radius, px");
      app.add_option("--min-component", o.cleanup.min_component_fraction,
                     "least component area, fraction of the largest");
      app.add_flag("--no-fill-holes", a->no_fill_holes, "keep holes in the silhouette");
      app.add_option("--edge-spread", o.background.edge_spread,
                     "fraction of the local background contrast added to the spread");
      app.add_flag("--no-refine-edges", a->no_refine_edges, "keep mixed border pixels");
      app.add_option("--edge-fraction", o.edge_fraction,
                     "least coverage (0..1) of a silhouette border pixel kept");
      app.add_option("--skin-table", o.skin_table, "skin table file (default: shipped)");
      app.add_option("--skin-threshold", o.skin_threshold,
                     "skin probability threshold (default: the table's)");
      app.add_option("--dump", a->dump,
                     "write frame 0 masks (and an error overlay with truth) here");
      app.add_option("--baseline-threshold", a->baseline_threshold,
                     "grey-level threshold of the OpenCV baseline");
      return [a] { return hullcap::run(*a); };
    });
