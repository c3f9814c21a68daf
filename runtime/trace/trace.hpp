// Tracing of the pipeline: a record per frame with a span per stage, a
// collector that turns them into latency percentiles, and the Chrome
// trace-event JSON writer (opens in Perfetto / chrome://tracing).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace hullcap {

// Most stages one pipeline may have (sources and sinks included).
inline constexpr int kMaxTraceStages = 16;

// A small dense id for the calling thread (0, 1, 2, ... in order of first use).
std::uint32_t trace_thread_id();

// CPU time the calling thread has used [ns] (CLOCK_THREAD_CPUTIME_ID).
std::int64_t thread_cpu_ns();
// CPU time the whole process has used, user + system [s].
double process_cpu_seconds();

// One stage's work on one frame, CLOCK_MONOTONIC ns. A span whose begin_ns is
// 0 was not run (the stage was skipped because an earlier one failed).
struct Span {
  std::int64_t begin_ns = 0;
  std::int64_t end_ns = 0;
  std::uint32_t thread = 0;  // trace_thread_id() of the thread that ran it
  // CPU time of that thread inside the span [ns]; -1 when not measured
  // (TraceOptions::cpu_time off). Work a stage hands to other threads (a
  // nested parallel_for) is not in it.
  std::int64_t cpu_ns = -1;
};

// Everything timed about one frame set. Written by one stage at a time (the
// pipeline hands it from stage to stage), read by the sink.
struct TraceRecord {
  std::uint64_t frame_id = 0;   // the source's frame number
  std::uint64_t seq = 0;        // admission order into the graph (0, 1, 2, ...)
  std::uint32_t slot = 0;       // in-flight slot that carried it (0..K-1)
  std::int64_t capture_ns = 0;  // earliest camera capture of the set
  std::int64_t enqueue_ns = 0;  // pushed into the source ring
  std::int64_t admit_ns = 0;    // taken from the ring into the graph
  std::int64_t done_ns = 0;     // sink finished
  bool failed = false;
  int failed_stage = -1;  // index of the stage that threw, -1 if none
  std::array<Span, kMaxTraceStages> spans{};

  void reset() { *this = TraceRecord{}; }
};

// Latency histogram with bounded memory and no allocation per sample:
// exact below 64 ns, then 64 linear bins per power of two (<= 1.6 % error).
class LatencyHistogram {
 public:
  void add(std::int64_t ns);
  [[nodiscard]] std::uint64_t count() const { return count_; }
  // The q-quantile (0 <= q <= 1) in ns; 0 when empty.
  [[nodiscard]] double quantile_ns(double q) const;
  [[nodiscard]] double mean_ns() const;
  [[nodiscard]] std::int64_t max_ns() const { return max_; }

 private:
  static constexpr int kSub = 64;
  static constexpr int kBins = kSub * 58;
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t count_ = 0;
  double sum_ = 0;
  std::int64_t max_ = 0;
};

struct LatencyStats {
  std::string name;
  std::uint64_t count = 0;
  double p50_ms = 0, p95_ms = 0, p99_ms = 0, mean_ms = 0, max_ms = 0;
};

// The figures of a run. "end_to_end" is capture -> sink done; "ring_wait" is
// the time a frame waited in the source ring before the graph took it.
struct TraceSummary {
  std::uint64_t frames = 0;  // reached the sink (ok or failed) [count]
  std::uint64_t failed = 0;  // of those, failed in a stage [count]
  std::uint64_t drops = 0;   // dropped before admission (live policy, pool, overflow) [count]
  std::uint64_t errors = 0;  // stage exceptions [count]
  double seconds = 0;        // first admission to last sink [s]
  double fps = 0;            // frames / seconds [1/s]
  LatencyStats end_to_end;
  LatencyStats ring_wait;
  std::vector<LatencyStats> stages;  // in pipeline order
  // With TraceOptions::cpu_time: CPU time of each stage's own thread per
  // frame, in pipeline order (the source's entry is empty); else empty.
  std::vector<LatencyStats> stage_cpu;
};
nlohmann::json to_json(const TraceSummary& summary);

// An instant event: a drop (frame never admitted) or a stage error.
struct TraceEvent {
  enum class Kind { kDrop, kError };
  Kind kind = Kind::kDrop;
  std::int64_t time_ns = 0;
  std::uint64_t frame_id = 0;
  std::uint32_t slot = 0;  // errors: the frame's slot
  std::string what;        // reason or exception message
};

struct TraceOptions {
  std::size_t max_records = 0;     // frame records kept for write_chrome_trace [count]; 0 = none
  std::size_t max_events = 10000;  // drop / error events kept [count]
  // Measure each stage's thread CPU time (two clock reads per stage and
  // frame, about 0.1-0.5 µs each): for stages of milliseconds, not for the
  // runtime's own overhead figures.
  bool cpu_time = false;
  void check() const;
};

// Gathers finished frames and events. add_frame() and add_error() must be
// called by one thread at a time (the pipeline's serial sink does);
// add_drop() by one thread at a time (the source side), possibly concurrently
// with add_frame(). summary() / records() / write_chrome_trace() only when
// both sides are quiet (after Pipeline::wait()). Storage is reserved up front:
// steady state does not allocate.
class TraceCollector {
 public:
  TraceCollector(std::vector<std::string> stage_names, const TraceOptions& options);

  void add_frame(const TraceRecord& record);
  void add_error(const TraceRecord& record, int stage, std::string what);
  void add_drop(std::uint64_t frame_id, std::int64_t time_ns, const char* reason);

  [[nodiscard]] TraceSummary summary() const;
  [[nodiscard]] const std::vector<TraceRecord>& records() const { return records_; }
  [[nodiscard]] const std::vector<std::string>& stage_names() const { return names_; }
  // Chrome trace-event JSON: per in-flight slot a track ("tid") holding each
  // frame's end-to-end span ("ph":"X") with its stage spans nested inside;
  // drops and errors are instant events ("ph":"i"). Times in µs.
  void write_chrome_trace(std::ostream& out) const;

 private:
  std::vector<std::string> names_;
  TraceOptions options_;
  std::vector<LatencyHistogram> stage_hist_;
  std::vector<LatencyHistogram> stage_cpu_hist_;
  LatencyHistogram e2e_hist_;
  LatencyHistogram ring_hist_;
  std::vector<TraceRecord> records_;
  std::vector<TraceEvent> errors_;  // sink side
  std::vector<TraceEvent> drops_;   // source side
  std::uint64_t frames_ = 0, failed_ = 0, errors_count_ = 0, drops_count_ = 0;
  std::int64_t first_admit_ns_ = 0, last_done_ns_ = 0;
};

}  // namespace hullcap
