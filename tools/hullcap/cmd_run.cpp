// `hullcap run`: the main job. Replays a take (by default the built-in studio
// take, rendered on first use) through segmentation, carving, visibility and
// tracking, and writes poses.jsonl, trace.json and summary.json.
#include "actors/tracking/body_json.hpp"
#include "actors/tracking/tracker_options.hpp"
#include "pipelines/live/live.hpp"
#include "pipelines/offline/offline.hpp"
#include "runtime/core/error.hpp"
#include "tools/hullcap/builtin_studio.hpp"
#include "tools/hullcap/command.hpp"

#include <spdlog/spdlog.h>

#include <unistd.h>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

namespace hullcap::cli {
namespace {

struct RunArgs {
  std::string take;
  std::string out = "out";
  int grid = 128;
  std::string backend = "cpu";
  std::string visibility = "cpu";
  bool live = false;
  bool stream = false;
  int parallel = 2;
  int in_flight = 4;
  int threads = 0;
  int frames = -1;
  bool progress = true;
  bool filter = false;
  std::vector<std::string> tracker_sets;
  bool tracker_log = false;
  bool body_pass = true;
  std::string body;
};

// Per stage: wall latency percentiles and, when measured, the mean CPU time
// of the stage's own thread per frame.
void print_stages(const TraceSummary& s) {
  for (std::size_t i = 0; i < s.stages.size(); ++i) {
    const LatencyStats& st = s.stages[i];
    if (i > 0 && i < s.stage_cpu.size()) {
      std::printf("stage %-10s p50_ms=%.3f p99_ms=%.3f cpu_ms=%.3f\n", st.name.c_str(), st.p50_ms,
                  st.p99_ms, s.stage_cpu[i].mean_ms);
    } else {
      std::printf("stage %-10s p50_ms=%.3f p99_ms=%.3f\n", st.name.c_str(), st.p50_ms, st.p99_ms);
    }
  }
}

void print_cpu(double cpu_s, int frames, double seconds) {
  std::printf("cpu: %.2f s for the process, %.2f ms per frame, %.2f cores busy\n", cpu_s,
              frames > 0 ? cpu_s * 1e3 / frames : 0.0, seconds > 0 ? cpu_s / seconds : 0.0);
}

void progress_bar(int done, int total) {
  if (total <= 0) return;
  const int width = 40;
  const int filled = static_cast<int>(static_cast<double>(done) / total * width);
  std::fprintf(stderr, "\r[%.*s%*s] %d/%d", filled, "########################################",
               width - filled, "", done, total);
  if (done == total) std::fputc('\n', stderr);
  std::fflush(stderr);
}

int run_live_studio(const RunArgs& a, const CaptureOptions& capture, bool bar) {
  if (!a.take.empty()) {
    throw Error(
        "--live runs the studio camera source; a recorded --take is replayed without --live");
  }
  const BuiltinStudio studio = make_builtin_studio(a.frames);
  LiveOptions opt;
  opt.out = a.out;
  opt.capture = capture;
  opt.max_in_flight = a.in_flight;
  opt.threads = a.threads;
  if (bar) opt.progress = progress_bar;
  if (!a.body.empty()) opt.known_body = read_body_file(a.body);
  spdlog::info("live: {} at {} fps -> {}", studio.name, studio.source->fps(), a.out);
  const LiveResult r = run_live(*studio.source, opt);
  print_stages(r.summary);
  print_cpu(r.cpu_s, r.posed, r.seconds);
  std::printf("delivered=%d posed=%d drops=%d pool_misses=%d late=%d\n", r.delivered, r.posed,
              r.source_drops, r.pool_misses, r.late_frames);
  const double fps = r.seconds > 0 ? r.posed / r.seconds : 0.0;
  if (r.eval) {
    std::printf("frames=%d fps=%.1f p99_ms=%.2f mpjpe_mm=%.1f\n", r.posed, fps,
                r.summary.end_to_end.p99_ms, r.eval->mpjpe_mm);
  } else {
    std::printf("frames=%d fps=%.1f p99_ms=%.2f\n", r.posed, fps, r.summary.end_to_end.p99_ms);
  }
  return 0;
}

HULLCAP_COMMAND(
    "run", "capture poses from a take (default: the built-in studio take)",
    [](CLI::App& app) -> Runner {
      auto a = std::make_shared<RunArgs>();
      app.add_option("--take", a->take, "take folder (default: the built-in studio take)");
      app.add_option("--out", a->out, "output folder")->capture_default_str();
      app.add_option("--grid", a->grid, "voxels per axis over the 2 x 2 x 2.2 m volume")
          ->check(CLI::Range(8, 512))
          ->capture_default_str();
      app.add_option("--backend", a->backend, "carving backend: cpu, egl or gold")
          ->check(CLI::IsMember({"cpu", "egl", "gold"}))
          ->capture_default_str();
      app.add_option("--visibility", a->visibility, "visibility backend: cpu or egl")
          ->check(CLI::IsMember({"cpu", "egl"}))
          ->capture_default_str();
      app.add_flag("--live", a->live,
                   "run the studio as a live camera source in real time (live policy)");
      app.add_flag("--stream", a->stream, "decode frames while running, not into memory first");
      app.add_option("--parallel", a->parallel, "frames in each parallel stage at once")
          ->check(CLI::Range(1, 16))
          ->capture_default_str();
      app.add_option("--in-flight", a->in_flight, "frame sets in the pipeline at once")
          ->check(CLI::Range(1, 64))
          ->capture_default_str();
      app.add_option("--threads", a->threads,
                     "worker threads of the pipeline; 0 = one per hardware thread")
          ->check(CLI::Range(0, 256))
          ->capture_default_str();
      app.add_option("--frames", a->frames, "frames to process (default: all)");
      app.add_flag("--filter", a->filter, "One-Euro smoothing of the output joints");
      app.add_flag("!--no-progress", a->progress, "no progress bar");
      app.add_option("--tracker-set", a->tracker_sets,
                     "tracker option name=value (ratios of the standing height; see "
                     "actors/tracking/README.md), repeatable");
      app.add_option("--body", a->body,
                     "start every track with the body an earlier run measured (its "
                     "summary.json, or a body JSON file); no body pass");
      app.add_flag("!--no-body-pass", a->body_pass,
                   "offline: no pass over the first frames to measure the body beforehand "
                   "(poses as a live run's)");
      app.add_flag("--tracker-log", a->tracker_log,
                   "also write OUT/tracker.jsonl (per-frame tracker diagnostics)");
      return [a] {
        CaptureOptions capture;
        capture.carving.grid = GridSpec::default_volume(a->grid);
        capture.carving.backend = parse_carve_backend(a->backend);
        capture.visibility.backend = parse_visibility_backend(a->visibility);
        capture.parallel_frames = a->parallel;
        capture.tracking.filter = a->filter;
        for (const std::string& set : a->tracker_sets) set_tracker_option(capture.tracking, set);
        capture.tracking.check();
        const bool bar = a->progress && isatty(STDERR_FILENO) != 0;
        if (a->live) return run_live_studio(*a, capture, bar);

        OfflineOptions opt;
        opt.out = a->out;
        opt.stream = a->stream;
        opt.max_in_flight = a->in_flight;
        opt.threads = a->threads;
        opt.frames = a->frames;
        opt.tracker_log = a->tracker_log;
        opt.body_pass = a->body_pass;
        if (!a->body.empty()) opt.known_body = read_body_file(a->body);
        opt.capture = capture;
        if (bar) opt.progress = progress_bar;
        BuiltinStudio studio;
        ReplayInput input;
        if (a->take.empty()) {
          studio = make_builtin_studio(a->frames);
          input = replay_from_studio(*studio.source, studio.name);
          spdlog::info("built-in studio take ({}), rendered into memory", studio.name);
        } else {
          input = replay_from_take(a->take);
        }
        spdlog::info("{} -> {}", input.name, opt.out.string());
        const OfflineResult r = run_offline(input, opt);
        std::printf("carver=%s visibility=%s decode_s=%.2f\n", r.carver.c_str(),
                    r.visibility.c_str(), r.decode_s);
        std::printf("states: tracking=%d init=%d lost=%d failed=%d\n", r.tracking_frames,
                    r.init_frames, r.lost_frames, r.failed_frames);
        print_stages(r.summary);
        print_cpu(r.cpu_s, r.frames, r.pipeline_s);
        if (opt.body_pass && !opt.known_body) {
          std::printf(
              "body pass: %d frames, %.2f s, body measured over %d refine frames; "
              "%.1f poses/s with it\n",
              r.body_pass_frames, r.body_pass_s, r.body_frames, r.fps_overall);
        }
        if (r.eval) {
          std::printf("mpjpe_mm=%.1f pck100=%.4f (hullcap eval for the per-joint table)\n",
                      r.eval->mpjpe_mm, r.eval->pck100);
          std::printf("frames=%d fps=%.1f p99_ms=%.2f mpjpe_mm=%.1f\n", r.frames, r.fps,
                      r.summary.end_to_end.p99_ms, r.eval->mpjpe_mm);
        } else {
          std::printf("frames=%d fps=%.1f p99_ms=%.2f\n", r.frames, r.fps,
                      r.summary.end_to_end.p99_ms);
        }
        return 0;
      };
    });

}  // namespace
}  // namespace hullcap::cli
