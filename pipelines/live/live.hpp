// The live pipeline: a camera source delivering frame sets in real time on
// its own thread (today the studio; V4L2 cameras plug in the same way), the
// live policy (when the graph is full the oldest waiting frame is dropped,
// counted and traced), the capture chain, and the pose sinks.
#pragma once

#include "actors/studio/studio_source.hpp"
#include "pipelines/capture/capture.hpp"
#include "runtime/pool/buffer_pool.hpp"
#include "runtime/poses/evaluation.hpp"
#include "runtime/trace/trace.hpp"

#include <filesystem>
#include <functional>
#include <optional>

namespace hullcap {

struct LiveOptions {
  std::filesystem::path out;  // output folder (poses.jsonl, trace.json, summary.json)
  CaptureOptions capture;
  int frames = -1;        // frames the source delivers [count]; -1 = the whole clip
  int max_in_flight = 3;  // frame sets in the graph at once [count]
  int threads = 0;        // worker threads of the pipeline [count]; 0 = hardware threads
  // Render every frame before starting, so the camera thread costs nothing
  // while running (as a real camera); false = render on the camera thread in
  // real time, competing with the pipeline for the CPU.
  bool prerender = true;
  std::size_t trace_frames = 2000;  // frames kept in trace.json [count]
  // Start every track with this body (read_body_file: measured by an earlier
  // replay of the same performer) instead of the fixed ratios.
  std::optional<Anthropometry> known_body;
  std::function<void(int done, int total)> progress;
  void check() const;
};

struct LiveResult {
  int delivered = 0;     // frame sets the camera thread produced
  int posed = 0;         // frame sets that reached the pose sink
  int source_drops = 0;  // frames dropped by the live policy (graph full)
  int pool_misses = 0;   // frames not captured: no free pooled buffer
  int late_frames = 0;   // frames the camera thread delivered after their slot
  double seconds = 0;    // wall time of the run
  double cpu_s = 0;      // CPU time of the whole process over the run [s]
  TraceSummary summary;
  std::optional<EvalReport> eval;  // over the frames that were posed
  PoolStats pool;
};

// Runs the studio source in real time (its clip's fps) through the capture
// chain. Throws hullcap::Error on bad options or output folder.
LiveResult run_live(const StudioSource& source, const LiveOptions& options);

}  // namespace hullcap
