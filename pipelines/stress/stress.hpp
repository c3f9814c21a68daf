// The stress pipeline: N synthetic cameras feeding the real runtime
// (pools, ring, flow graph, trace) through stand-ins of segmentation,
// carving and tracking that burn a configurable time; measures overhead.
#pragma once

#include "runtime/flow/pipeline.hpp"
#include "runtime/pool/buffer_pool.hpp"
#include "runtime/trace/trace.hpp"

#include <cstdint>
#include <iosfwd>

namespace hullcap::pipelines {

struct StressOptions {
  int cameras = 4;        // synthetic cameras [count], 1..FrameSet::kMaxCameras
  double fps = 30;        // frame sets per second [1/s]; 0 = as fast as the graph takes them
  double seconds = 5;     // length of the run [s]
  int seg_cost_us = 0;    // busy work of the segmentation stand-in per frame set [µs]
  int carve_cost_us = 0;  // busy work of the carving stand-in per frame set [µs]
  int track_cost_us = 0;  // busy work of the (serial) tracker stand-in per frame set [µs]
  flow::SourcePolicy policy = flow::SourcePolicy::kLive;
  int in_flight = 4;      // frame sets in the graph at once [count]
  int ring_capacity = 8;  // source ring slots [count], power of two
  int width = 640;        // image width [px]
  int height = 480;       // image height [px]
  int concurrency = 0;    // parallel stages' concurrency [count]; 0 = TBB's default
  int threads = 0;        // worker threads of the pipeline [count]; 0 = hardware threads
  // Frames whose stages recently cost at most this [µs] run on the thread
  // that admits them when the graph is empty; 0 = always hand off (see
  // flow::PipelineOptions::inline_budget_us).
  int inline_budget_us = flow::PipelineOptions{}.inline_budget_us;
  std::size_t trace_records = 0;  // frame records kept for a Chrome trace [count]
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

struct StressResult {
  TraceSummary summary;
  flow::PipelineCounters counters;
  PoolStats pool;
  std::uint64_t produced = 0;      // frame sets the cameras made [count]
  std::uint64_t pool_misses = 0;   // frame sets lost because the pool was empty [count]
  std::uint64_t order_errors = 0;  // frames the tracker saw out of order [count] (must be 0)
  double wall_seconds = 0;         // start to drained [s]
  double cpu_seconds = 0;          // CPU time of the whole process over the run [s]
  // CPU time per processed frame set [µs]: what the runtime costs, free of
  // the machine's load (wall-clock figures are not, on a shared machine).
  double cpu_us_per_frame_set = 0;
};

// Runs the stress pipeline to completion. If trace_out is given (and
// trace_records > 0) the Chrome trace-event JSON is written to it.
StressResult run_stress(const StressOptions& options, std::ostream* trace_out = nullptr);

}  // namespace hullcap::pipelines
