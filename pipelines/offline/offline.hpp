// The offline pipeline: replays a take folder through the capture chain with
// the replay policy (every frame processed, deterministic output) and writes
// poses.jsonl, trace.json and summary.json.
#pragma once

#include "actors/studio/studio_source.hpp"
#include "pipelines/capture/capture.hpp"
#include "runtime/poses/evaluation.hpp"
#include "runtime/trace/trace.hpp"

#include "runtime/poses/poses_io.hpp"

#include <filesystem>
#include <functional>
#include <optional>

namespace hullcap {

// What a replay reads: a take folder, or frames rendered into memory.
struct ReplayInput {
  std::string name;  // shown in summary.json (the take folder, or "studio:<clip>")
  Rig rig;
  double fps = 30;
  int frames = 0;
  std::vector<std::vector<cv::Mat>> backgrounds;  // [camera][image]
  // Decodes or renders frame i into images[c] (reusing their buffers); thread-safe.
  std::function<void(int frame, std::vector<cv::Mat>& images)> read;
  std::vector<TruthRecord> truth;  // empty when unknown
  std::string truth_name;          // where the truth came from, for errors
};

// Reads a take folder; throws hullcap::Error naming the file for a bad take.
ReplayInput replay_from_take(const std::filesystem::path& take);
// Renders the studio's frames on demand (no take folder), truth included.
// The source must outlive the returned input.
ReplayInput replay_from_studio(const StudioSource& source, std::string name);

struct OfflineOptions {
  std::filesystem::path out;  // output folder, created if missing
  CaptureOptions capture;
  bool stream = false;              // decode frames while running instead of into memory first
  int max_in_flight = 4;            // frame sets in the graph at once [count]
  int threads = 0;                  // worker threads of the pipeline [count]; 0 = hardware threads
  int first_frame = 0;              // first frame of the take to process
  int frames = -1;                  // frames to process [count]; -1 = to the end
  std::size_t trace_frames = 2000;  // frames kept in trace.json [count]
  // Also write OUT/tracker.jsonl: per frame the tracker's state, why it is
  // not tracking, the hands case, D_b2f / D_l2r and the body dimensions.
  bool tracker_log = false;
  // Replay the take's first frames once beforehand to measure the
  // performer's body (Tracker::set_known_body), so that every track of the
  // replay starts with it instead of the fixed ratios of its refine frames.
  // The live pipeline cannot look ahead: off, poses match a live run's.
  bool body_pass = true;
  // Start every track with this body (read_body_file: measured by an
  // earlier run of the same performer) instead; no body pass then.
  std::optional<Anthropometry> known_body;
  // Called after each frame reaches the sink (from the sink's thread).
  std::function<void(int done, int total)> progress;
  void check() const;
};

struct OfflineResult {
  int frames = 0;
  double decode_s = 0;     // time to decode (or render) the frames into memory (0 with stream)
  double pipeline_s = 0;   // first admission to last pose [s]
  double fps = 0;          // poses per second of the pipeline itself (the replay pass)
  double fps_overall = 0;  // the same with the body pass's seconds added
  double cpu_s = 0;        // CPU time of the whole process while the pipeline ran [s]
  TraceSummary summary;
  std::optional<EvalReport> eval;  // when the take has truth.jsonl
  int tracking_frames = 0, lost_frames = 0, init_frames = 0, failed_frames = 0;
  std::string carver, visibility;
  // The body pass (body_pass): frames it replayed, its wall and CPU seconds,
  // and the body it measured (over body_frames refine frames; none if no
  // frame was tracked).
  int body_pass_frames = 0;
  double body_pass_s = 0, body_pass_cpu_s = 0;
  int body_frames = 0;
  std::optional<Anthropometry> body;
};

// Throws hullcap::Error for a bad input or output folder.
OfflineResult run_offline(const ReplayInput& input, const OfflineOptions& options);

}  // namespace hullcap
