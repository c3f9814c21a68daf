// Latency histograms, the run summary and the Chrome trace-event writer.
#include "runtime/trace/trace.hpp"

#include "runtime/core/error.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <ctime>
#include <ostream>

namespace hullcap {

std::uint32_t trace_thread_id() {
  static std::atomic<std::uint32_t> next{0};
  thread_local const std::uint32_t id = next.fetch_add(1, std::memory_order_relaxed);
  return id;
}

std::int64_t thread_cpu_ns() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + ts.tv_nsec;
}

double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

namespace {
// Bin layout: values < kSub map to themselves; above, each power of two
// [2^e, 2^(e+1)) with e >= log2(kSub) is split into kSub equal bins.
constexpr int kSubBits = 6;

int bin_of(std::int64_t ns) {
  const auto v = static_cast<std::uint64_t>(std::max<std::int64_t>(ns, 0));
  if (v < (1u << kSubBits)) return static_cast<int>(v);
  const int e = std::bit_width(v) - 1;  // >= kSubBits
  const int shift = e - kSubBits;
  const auto sub = static_cast<int>((v >> shift) - (1u << kSubBits));
  return (shift + 1) * (1 << kSubBits) + sub;
}

double bin_mid(int bin) {
  const int sub_count = 1 << kSubBits;
  if (bin < sub_count) return bin;
  const int shift = bin / sub_count - 1;
  const int sub = bin % sub_count;
  const double lo = std::ldexp(static_cast<double>(sub_count + sub), shift);
  return lo + std::ldexp(1.0, shift) / 2.0 - 0.5;
}

LatencyStats stats_of(std::string name, const LatencyHistogram& h) {
  LatencyStats s;
  s.name = std::move(name);
  s.count = h.count();
  s.p50_ms = h.quantile_ns(0.50) * 1e-6;
  s.p95_ms = h.quantile_ns(0.95) * 1e-6;
  s.p99_ms = h.quantile_ns(0.99) * 1e-6;
  s.mean_ms = h.mean_ns() * 1e-6;
  s.max_ms = static_cast<double>(h.max_ns()) * 1e-6;
  return s;
}

nlohmann::json stats_json(const LatencyStats& s) {
  return {{"name", s.name},     {"count", s.count},     {"p50_ms", s.p50_ms}, {"p95_ms", s.p95_ms},
          {"p99_ms", s.p99_ms}, {"mean_ms", s.mean_ms}, {"max_ms", s.max_ms}};
}
}  // namespace

void LatencyHistogram::add(std::int64_t ns) {
  const int b = std::min(bin_of(ns), kBins - 1);
  ++bins_[static_cast<std::size_t>(b)];
  ++count_;
  sum_ += static_cast<double>(ns);
  max_ = std::max(max_, ns);
}

double LatencyHistogram::quantile_ns(double q) const {
  if (count_ == 0) return 0;
  q = std::clamp(q, 0.0, 1.0);
  // The smallest value v with at least ceil(q * count) samples <= v.
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(count_))));
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (seen >= rank) return std::min(bin_mid(b), static_cast<double>(max_));
  }
  return static_cast<double>(max_);
}

double LatencyHistogram::mean_ns() const {
  return count_ == 0 ? 0.0 : sum_ / static_cast<double>(count_);
}

void TraceOptions::check() const {
  if (max_records > (std::size_t{1} << 26))
    throw Error(fmt::format("trace: max_records must be <= 2^26, got {}", max_records));
  if (max_events > (std::size_t{1} << 24))
    throw Error(fmt::format("trace: max_events must be <= 2^24, got {}", max_events));
}

TraceCollector::TraceCollector(std::vector<std::string> stage_names, const TraceOptions& options)
    : names_(std::move(stage_names)),
      options_(options),
      stage_hist_(names_.size()),
      stage_cpu_hist_(options.cpu_time ? names_.size() : 0) {
  options_.check();
  HULLCAP_CHECK(static_cast<int>(names_.size()) <= kMaxTraceStages, "{} stages, at most {}",
                names_.size(), kMaxTraceStages);
  records_.reserve(options_.max_records);
  errors_.reserve(std::min<std::size_t>(options_.max_events, 1024));
  drops_.reserve(std::min<std::size_t>(options_.max_events, 1024));
}

void TraceCollector::add_frame(const TraceRecord& r) {
  ++frames_;
  if (r.failed) ++failed_;
  if (first_admit_ns_ == 0 || r.admit_ns < first_admit_ns_) first_admit_ns_ = r.admit_ns;
  last_done_ns_ = std::max(last_done_ns_, r.done_ns);
  e2e_hist_.add(r.done_ns - r.capture_ns);
  ring_hist_.add(r.admit_ns - r.enqueue_ns);
  for (std::size_t i = 0; i < names_.size(); ++i) {
    const Span& s = r.spans[i];
    if (s.begin_ns != 0) stage_hist_[i].add(s.end_ns - s.begin_ns);
    if (i < stage_cpu_hist_.size() && s.begin_ns != 0 && s.cpu_ns >= 0)
      stage_cpu_hist_[i].add(s.cpu_ns);
  }
  if (records_.size() < options_.max_records) records_.push_back(r);
}

void TraceCollector::add_error(const TraceRecord& r, int stage, std::string what) {
  ++errors_count_;
  if (errors_.size() >= options_.max_events) return;
  const std::size_t i = stage >= 0 ? static_cast<std::size_t>(stage) : 0;
  const std::int64_t t = r.spans[i].end_ns != 0 ? r.spans[i].end_ns : r.done_ns;
  std::string label = stage >= 0 && i < names_.size() ? names_[i] + ": " + what : std::move(what);
  errors_.push_back(TraceEvent{TraceEvent::Kind::kError, t, r.frame_id, r.slot, std::move(label)});
}

void TraceCollector::add_drop(std::uint64_t frame_id, std::int64_t time_ns, const char* reason) {
  ++drops_count_;
  if (drops_.size() >= options_.max_events) return;
  drops_.push_back(TraceEvent{TraceEvent::Kind::kDrop, time_ns, frame_id, 0, reason});
}

TraceSummary TraceCollector::summary() const {
  TraceSummary s;
  s.frames = frames_;
  s.failed = failed_;
  s.drops = drops_count_;
  s.errors = errors_count_;
  s.seconds = last_done_ns_ > first_admit_ns_
                  ? static_cast<double>(last_done_ns_ - first_admit_ns_) * 1e-9
                  : 0.0;
  s.fps = s.seconds > 0 ? static_cast<double>(frames_) / s.seconds : 0.0;
  s.end_to_end = stats_of("end_to_end", e2e_hist_);
  s.ring_wait = stats_of("ring_wait", ring_hist_);
  for (std::size_t i = 0; i < names_.size(); ++i)
    s.stages.push_back(stats_of(names_[i], stage_hist_[i]));
  for (std::size_t i = 0; i < stage_cpu_hist_.size(); ++i)
    s.stage_cpu.push_back(stats_of(names_[i], stage_cpu_hist_[i]));
  return s;
}

nlohmann::json to_json(const TraceSummary& s) {
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& st : s.stages) stages.push_back(stats_json(st));
  nlohmann::json j = {{"frames", s.frames},
                      {"failed", s.failed},
                      {"drops", s.drops},
                      {"errors", s.errors},
                      {"seconds", s.seconds},
                      {"fps", s.fps},
                      {"end_to_end", stats_json(s.end_to_end)},
                      {"ring_wait", stats_json(s.ring_wait)},
                      {"stages", stages}};
  if (!s.stage_cpu.empty()) {
    nlohmann::json cpu = nlohmann::json::array();
    for (const auto& st : s.stage_cpu) cpu.push_back(stats_json(st));
    j["stage_cpu"] = cpu;
  }
  return j;
}

void TraceCollector::write_chrome_trace(std::ostream& out) const {
  // Times relative to the earliest event keep the numbers short.
  std::int64_t t0 = 0;
  auto consider = [&t0](std::int64_t t) {
    if (t != 0 && (t0 == 0 || t < t0)) t0 = t;
  };
  for (const auto& r : records_) consider(r.admit_ns);
  for (const auto& e : drops_) consider(e.time_ns);
  for (const auto& e : errors_) consider(e.time_ns);
  auto us = [&t0](std::int64_t t) { return static_cast<double>(t - t0) * 1e-3; };
  std::vector<std::string> quoted;
  quoted.reserve(names_.size());
  for (const auto& n : names_) quoted.push_back(nlohmann::json(n).dump());

  constexpr int kPid = 1;
  constexpr std::uint32_t kDropTid = 100000;  // track of the source's drops
  out << "{\"displayTimeUnit\":\"ms\",\"traceEvents\":[\n";
  out << fmt::format(
      R"({{"ph":"M","pid":{},"tid":0,"name":"process_name","args":{{"name":"hullcap pipeline"}}}})",
      kPid);
  std::uint32_t max_slot = 0;
  for (const auto& r : records_) max_slot = std::max(max_slot, r.slot);
  for (std::uint32_t s = 0; s <= max_slot && !records_.empty(); ++s)
    out << fmt::format(
        ",\n{{\"ph\":\"M\",\"pid\":{},\"tid\":{},\"name\":\"thread_name\",\"args\":{{\"name\":\"in-"
        "flight slot {}\"}}}}",
        kPid, s, s);
  out << fmt::format(
      ",\n{{\"ph\":\"M\",\"pid\":{},\"tid\":{},\"name\":\"thread_name\",\"args\":{{\"name\":"
      "\"source drops\"}}}}",
      kPid, kDropTid);
  for (const auto& r : records_) {
    // The frame's span covers admission to done; every stage span lies inside
    // it on the same track, so viewers nest them.
    out << fmt::format(
        ",\n{{\"ph\":\"X\",\"pid\":{},\"tid\":{},\"name\":\"frame "
        "{}\",\"cat\":\"frame\",\"ts\":{:.3f},"
        "\"dur\":{:.3f},\"args\":{{\"frame_id\":{},\"seq\":{},\"failed\":{},\"ring_wait_us\":{:.3f}"
        ","
        "\"capture_to_done_us\":{:.3f}}}}}",
        kPid, r.slot, r.frame_id, us(r.admit_ns),
        static_cast<double>(r.done_ns - r.admit_ns) * 1e-3, r.frame_id, r.seq,
        r.failed ? "true" : "false", static_cast<double>(r.admit_ns - r.enqueue_ns) * 1e-3,
        static_cast<double>(r.done_ns - r.capture_ns) * 1e-3);
    // Stage 0 is the source: its span is the ring wait, before admission.
    for (std::size_t i = 1; i < names_.size(); ++i) {
      const Span& s = r.spans[i];
      if (s.begin_ns == 0) continue;
      out << fmt::format(
          ",\n{{\"ph\":\"X\",\"pid\":{},\"tid\":{},\"name\":{},\"cat\":\"stage\",\"ts\":{:.3f},"
          "\"dur\":{:.3f},\"args\":{{\"frame_id\":{},\"thread\":{},\"queue_wait_us\":{:.3f}}}}}",
          kPid, r.slot, quoted[i], us(s.begin_ns),
          static_cast<double>(s.end_ns - s.begin_ns) * 1e-3, r.frame_id, s.thread,
          static_cast<double>(s.begin_ns - (i == 1                       ? r.admit_ns
                                            : r.spans[i - 1].end_ns != 0 ? r.spans[i - 1].end_ns
                                                                         : r.admit_ns)) *
              1e-3);
    }
  }
  for (const auto& e : errors_)
    out << fmt::format(
        ",\n{{\"ph\":\"i\",\"s\":\"t\",\"pid\":{},\"tid\":{},\"name\":\"error\",\"cat\":\"error\","
        "\"ts\":{:.3f},\"args\":{{\"frame_id\":{},\"what\":{}}}}}",
        kPid, e.slot, us(e.time_ns), e.frame_id, nlohmann::json(e.what).dump());
  for (const auto& e : drops_)
    out << fmt::format(
        ",\n{{\"ph\":\"i\",\"s\":\"t\",\"pid\":{},\"tid\":{},\"name\":\"drop\",\"cat\":\"drop\","
        "\"ts\":{:.3f},\"args\":{{\"frame_id\":{},\"why\":{}}}}}",
        kPid, kDropTid, us(e.time_ns), e.frame_id, nlohmann::json(e.what).dump());
  out << "\n]}\n";
}

}  // namespace hullcap
