// `hullcap studio`: renders a performer driven by a BVH clip into a virtual
// webcam rig and writes a take folder (runtime/take/take.hpp) with the truth.
#include "actors/studio/renderer.hpp"
#include "actors/studio/rig.hpp"
#include "actors/studio/studio_source.hpp"
#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"
#include "runtime/motion/motion.hpp"
#include "runtime/take/take.hpp"
#include "tools/hullcap/command.hpp"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>
#include <opencv2/imgcodecs.hpp>

#include <atomic>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

namespace hullcap {
namespace {

// Default take length when --frames is not given.
constexpr double kDefaultTakeSeconds = 10.0;

struct StudioArgs {
  std::string out;
  std::string motion;
  int cameras = 4;
  std::string size = "640x480";
  double fps = 30;
  double start = 0;
  int frames = -1;
  double height = 0;
  double noise = 2.0;
  std::uint64_t seed = 1;
  std::string rig;
  double rig_yaw = 0;
  bool masks = false;
  double scale = 0;
  std::string format = "jpg";
  int jpeg_quality = 95;
  std::string skin_tone = "medium";
  bool short_sleeves = false;
  double girth = 1.0;
  double warmup = 1.0;
  bool no_shadows = false;
  std::string contact_sheet;
  int contact_frame = -1;
  CLI::Option* cameras_opt = nullptr;
  CLI::Option* size_opt = nullptr;
  CLI::Option* rig_yaw_opt = nullptr;
};

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X')) {
    throw Error(fmt::format("--size '{}': expected WIDTHxHEIGHT, e.g. 640x480", s));
  }
  return {w, h};
}

MotionClip load_clip(const StudioArgs& a) {
  MotionOptions mo;
  mo.bvh = a.motion;
  mo.fps = a.fps;
  mo.start_s = a.start;
  mo.scale = a.scale;
  mo.height_m = a.height;
  mo.warmup_s = a.warmup;
  if (!mo.bvh.empty() && !std::filesystem::exists(mo.bvh)) {
    throw Error(fmt::format("--motion {}: file not found", a.motion));
  }
  if (mo.bvh.empty() && !std::filesystem::exists(default_motion_path())) {
    throw Error(fmt::format("the built-in clip {} is missing: give --motion FILE.bvh",
                            default_motion_path().string()));
  }
  mo.frames = a.frames;
  if (a.frames >= 0) return load_motion(mo);
  // No --frames: about kDefaultTakeSeconds, or the whole clip if shorter. The
  // clip is reloaded at that length so the centring uses the frames kept.
  MotionClip all = load_motion(mo);
  const int wanted = static_cast<int>(std::lround(kDefaultTakeSeconds * a.fps));
  if (static_cast<int>(all.frames.size()) <= wanted) return all;
  mo.frames = wanted;
  return load_motion(mo);
}

Rig make_studio_rig(const StudioArgs& a) {
  if (!a.rig.empty()) {
    if (a.rig_yaw_opt->count() > 0) {
      throw Error(
          fmt::format("--rig-yaw turns the generated rig; it conflicts with --rig {}", a.rig));
    }
    Rig rig = read_rig(a.rig);
    if (a.cameras_opt->count() > 0 && rig.size() != a.cameras) {
      throw Error(fmt::format("--cameras {} conflicts with --rig {} ({} cameras)", a.cameras, a.rig,
                              rig.size()));
    }
    for (const Camera& c : rig.cameras) {
      if (c.width != rig.cameras[0].width || c.height != rig.cameras[0].height) {
        throw Error(
            fmt::format("{}: camera '{}' is {}x{} but '{}' is {}x{}: a take has one image "
                        "size",
                        a.rig, c.name, c.width, c.height, rig.cameras[0].name, rig.cameras[0].width,
                        rig.cameras[0].height));
      }
    }
    if (a.size_opt->count() > 0) {
      const auto [w, h] = parse_size(a.size);
      if (w != rig.cameras[0].width || h != rig.cameras[0].height) {
        throw Error(fmt::format("--size {} conflicts with --rig {} ({}x{})", a.size, a.rig,
                                rig.cameras[0].width, rig.cameras[0].height));
      }
    }
    return rig;
  }
  RigOptions ro;
  ro.cameras = a.cameras;
  std::tie(ro.width, ro.height) = parse_size(a.size);
  ro.seed = a.seed;
  ro.yaw_deg = a.rig_yaw;
  return make_rig(ro);
}

void write_contact_sheets(const StudioSource& source, int frame, const std::string& file) {
  const int n = source.cameras();
  std::vector<cv::Mat> images(static_cast<std::size_t>(n)), sils(images.size()),
      skins(images.size()), overlay(images.size());
  source.render(frame, images, sils, skins);
  for (std::size_t c = 0; c < images.size(); ++c) {
    overlay[c] = mask_overlay(images[c], sils[c], skins[c]);
  }
  std::filesystem::path masks_file(file);
  masks_file.replace_filename(masks_file.stem().string() + "_masks.png");
  if (!cv::imwrite(file, contact_sheet(images)) ||
      !cv::imwrite(masks_file.string(), contact_sheet(overlay))) {
    throw Error(fmt::format("--contact-sheet {}: cannot write the image", file));
  }
  spdlog::info("contact sheets of frame {}: {} and {}", frame, file, masks_file.string());
}

int run_studio(const StudioArgs& a) {
  if (a.out.empty()) throw Error("--out TAKE is required");
  const FrameFormat format = parse_frame_format(a.format);
  StudioOptions so;
  so.render.noise = a.noise;
  so.render.seed = a.seed;
  so.render.shadows = !a.no_shadows;
  so.render.body.skin_tone = parse_skin_tone(a.skin_tone);
  so.render.body.short_sleeves = a.short_sleeves;
  so.render.body.girth = a.girth;
  so.check();

  const std::int64_t t_start = monotonic_ns();
  const MotionClip clip = load_clip(a);
  if (clip.frames.empty())
    throw Error("the motion clip gives no frames: check --start and --frames");
  Rig rig = make_studio_rig(a);
  const StudioSource source(clip, rig, so);
  spdlog::info("{}: {} frames at {} fps ({} warm-up), {} cameras {}x{}, set-up {:.2f} s",
               clip.source, clip.frames.size(), clip.fps, clip.warmup_frames, source.cameras(),
               rig.cameras[0].width, rig.cameras[0].height, (monotonic_ns() - t_start) * 1e-9);

  TakeInfo info;
  info.fps = clip.fps;
  info.frames = source.frames();
  info.cameras = source.cameras();
  info.width = rig.cameras[0].width;
  info.height = rig.cameras[0].height;
  info.format = format;
  info.jpeg_quality = a.jpeg_quality;
  info.masks = a.masks;
  info.truth = true;
  info.source = clip.source;
  info.transform = clip.transform;
  info.seed = a.seed;
  info.noise = a.noise;
  info.extra["generator"] = "hullcap studio";
  info.extra["warmup_frames"] = clip.warmup_frames;
  info.extra["performer"] = {{"skin_tone", a.skin_tone},
                             {"short_sleeves", a.short_sleeves},
                             {"girth", a.girth},
                             {"height_m", clip.height_m}};
  info.extra["rig"] = a.rig.empty() ? "generated" : a.rig;
  if (a.rig.empty()) info.extra["rig_yaw_deg"] = a.rig_yaw;
  TakeWriter writer(a.out, info, source.rig());
  for (int c = 0; c < source.cameras(); ++c) {
    cv::Mat bg;
    source.render_background(c, bg);
    writer.write_background(c, bg);
  }

  // Render -> encode and write -> truth and progress: three serial stages
  // (each parallel inside, over rows and cameras) that overlap on different
  // frames, so each stage's summed time is its own cost.
  struct Slot {
    int frame = 0;
    std::vector<cv::Mat> images, sils, skins;
    std::int64_t write_ns = 0;
  };
  constexpr int kSlots = 4;
  std::vector<Slot> slots(kSlots);
  for (Slot& s : slots) {
    s.images.resize(static_cast<std::size_t>(source.cameras()));
    if (a.masks) {
      s.sils.resize(s.images.size());
      s.skins.resize(s.images.size());
    }
  }
  const int n = source.frames();
  int next = 0;
  std::int64_t render_ns = 0, write_ns = 0, last_log = monotonic_ns();
  const std::int64_t t_loop = monotonic_ns();
  tbb::parallel_pipeline(
      kSlots,
      tbb::make_filter<void, Slot*>(tbb::filter_mode::serial_in_order,
                                    [&](tbb::flow_control& fc) -> Slot* {
                                      if (next >= n) {
                                        fc.stop();
                                        return nullptr;
                                      }
                                      Slot* s = &slots[static_cast<std::size_t>(next % kSlots)];
                                      s->frame = next++;
                                      const std::int64_t t0 = monotonic_ns();
                                      source.render(s->frame, s->images, s->sils, s->skins);
                                      render_ns += monotonic_ns() - t0;
                                      return s;
                                    }) &
          tbb::make_filter<Slot*, Slot*>(tbb::filter_mode::serial_in_order,
                                         [&](Slot* s) {
                                           const std::int64_t t0 = monotonic_ns();
                                           tbb::parallel_for(0, source.cameras(), [&](int c) {
                                             const auto i = static_cast<std::size_t>(c);
                                             writer.write_frame(s->frame, c, s->images[i]);
                                             if (a.masks)
                                               writer.write_masks(s->frame, c, s->sils[i],
                                                                  s->skins[i]);
                                           });
                                           s->write_ns = monotonic_ns() - t0;
                                           return s;
                                         }) &
          tbb::make_filter<Slot*, void>(tbb::filter_mode::serial_in_order, [&](Slot* s) {
            write_ns += s->write_ns;
            writer.write_truth(source.truth(s->frame));
            const std::int64_t now = monotonic_ns();
            if (now - last_log > 1'000'000'000LL || s->frame + 1 == n) {
              last_log = now;
              spdlog::info("frame {}/{} ({:.1f} frames/s)", s->frame + 1, n,
                           (s->frame + 1) / ((now - t_loop) * 1e-9));
            }
          }));
  writer.finish(n);
  const double wall = (monotonic_ns() - t_loop) * 1e-9;
  if (!a.contact_sheet.empty()) {
    const int frame = a.contact_frame >= 0 ? std::min(a.contact_frame, n - 1) : n / 2;
    write_contact_sheets(source, frame, a.contact_sheet);
  }
  // render_fps: frames per second of rendering alone; write_fps: of encoding
  // and writing alone (both per frame set of all cameras); fps: the whole
  // loop, where the two overlap.
  fmt::print(
      "frames={} cameras={} size={}x{} render_fps={:.1f} write_fps={:.1f} fps={:.1f} out={}\n", n,
      source.cameras(), info.width, info.height, n / (render_ns * 1e-9), n / (write_ns * 1e-9),
      n / wall, a.out);
  return 0;
}

}  // namespace
}  // namespace hullcap

HULLCAP_COMMAND(
    "studio", "render a performer driven by a BVH clip into virtual webcams; write a take",
    [](CLI::App& app) -> hullcap::cli::Runner {
      auto a = std::make_shared<hullcap::StudioArgs>();
      app.add_option("--out", a->out, "take folder to write")->required();
      app.add_option("--motion", a->motion, "BVH clip (default: the built-in clip in data/motion)");
      a->cameras_opt = app.add_option("--cameras", a->cameras, "number of cameras, 3..16")
                           ->capture_default_str();
      a->size_opt = app.add_option("--size", a->size, "image size WxH, 320x240..1280x720")
                        ->capture_default_str();
      app.add_option("--fps", a->fps, "frames per second (the clip is resampled)")
          ->capture_default_str();
      app.add_option("--start", a->start, "seconds into the clip to start")->capture_default_str();
      app.add_option("--frames", a->frames,
                     "frames to write, warm-up included (default: 10 s worth, or the whole clip "
                     "if shorter)");
      app.add_option("--height", a->height, "performer standing height in metres (0 = as captured)")
          ->capture_default_str();
      app.add_option("--noise", a->noise, "sensor noise sigma, 8-bit levels")
          ->capture_default_str();
      app.add_option("--seed", a->seed, "seed of the rig variations and the noise")
          ->capture_default_str();
      app.add_option("--rig", a->rig, "use this rig.yaml instead of generating one");
      a->rig_yaw_opt =
          app.add_option("--rig-yaw", a->rig_yaw,
                         "degrees the generated rig is turned about the vertical (45 with 4 "
                         "cameras: the performer faces between two)")
              ->check(CLI::Range(-360.0, 360.0))
              ->capture_default_str();
      app.add_flag("--masks", a->masks, "also write the true silhouette and skin masks");
      app.add_option("--scale", a->scale, "metres per BVH unit (0 = per dialect / detected)")
          ->capture_default_str();
      app.add_option("--format", a->format, "frame format: jpg (MJPEG-like) or png (lossless)")
          ->check(CLI::IsMember({"jpg", "png"}))
          ->capture_default_str();
      app.add_option("--jpeg-quality", a->jpeg_quality, "JPEG quality, 90..100")
          ->check(CLI::Range(90, 100))
          ->capture_default_str();
      app.add_option("--skin-tone", a->skin_tone, "light, medium, tan or dark")
          ->check(CLI::IsMember({"light", "medium", "tan", "dark"}))
          ->capture_default_str();
      app.add_flag("--short-sleeves", a->short_sleeves, "bare forearms");
      app.add_option("--girth", a->girth, "body girth ratio, 0.6..1.6")->capture_default_str();
      app.add_option("--warmup", a->warmup, "seconds of procedural warm-up pose before the clip")
          ->capture_default_str();
      app.add_flag("--no-shadows", a->no_shadows, "no floor shadows");
      app.add_option("--contact-sheet", a->contact_sheet,
                     "also write all cameras of one frame tiled into this PNG (and *_masks.png)");
      app.add_option("--contact-frame", a->contact_frame,
                     "frame of the contact sheet (default: the middle frame)");
      return [a] { return hullcap::run_studio(*a); };
    });
