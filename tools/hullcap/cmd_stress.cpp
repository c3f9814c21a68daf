// `hullcap stress`: runs the real runtime with synthetic cameras and prints
// throughput, drops and latency percentiles; the last line is for machines.
#include "pipelines/stress/stress.hpp"
#include "runtime/core/error.hpp"
#include "tools/hullcap/command.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct StressArgs {
  hullcap::pipelines::StressOptions options;
  std::string stage_cost = "0,0,0";
  std::string policy = "live";
  std::string trace_file;
  std::string summary_file;
};

// "SEG,CARVE,TRACK" in µs, e.g. "2000,5000,1000".
void parse_stage_cost(const std::string& text, hullcap::pipelines::StressOptions& o) {
  std::vector<int> v;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    std::size_t used = 0;
    int x = -1;
    try {
      x = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || item.empty() || x < 0)
      throw hullcap::Error(fmt::format(
          "--stage-cost-us: '{}' is not a non-negative integer (expected SEG,CARVE,TRACK in µs, "
          "e.g. 2000,5000,1000)",
          item));
    v.push_back(x);
  }
  if (v.size() != 3)
    throw hullcap::Error(fmt::format(
        "--stage-cost-us: expected three values SEG,CARVE,TRACK in µs, got '{}'", text));
  o.seg_cost_us = v[0];
  o.carve_cost_us = v[1];
  o.track_cost_us = v[2];
}

void print_stats(const hullcap::LatencyStats& s) {
  fmt::print("  {:<14} {:>8} {:>10.3f} {:>10.3f} {:>10.3f} {:>10.3f}\n", s.name, s.count, s.p50_ms,
             s.p95_ms, s.p99_ms, s.max_ms);
}

}  // namespace

HULLCAP_COMMAND(
    "stress", "run the runtime with synthetic cameras and busy-work stages; print its figures",
    [](CLI::App& app) -> hullcap::cli::Runner {
      auto a = std::make_shared<StressArgs>();
      auto& o = a->options;
      app.add_option("--cameras", o.cameras, "synthetic cameras (1-16)")->capture_default_str();
      app.add_option("--fps", o.fps, "frame sets per second; 0 = unthrottled")
          ->capture_default_str();
      app.add_option("--seconds", o.seconds, "length of the run in seconds")->capture_default_str();
      app.add_option("--stage-cost-us", a->stage_cost,
                     "busy work per frame set of segmentation,carving,tracking in µs")
          ->capture_default_str();
      app.add_option("--policy", a->policy,
                     "live: drop the oldest waiting frame when full; replay: block, lose nothing")
          ->check(CLI::IsMember({"live", "replay"}))
          ->capture_default_str();
      app.add_option("--in-flight", o.in_flight, "frame sets in the graph at once")
          ->capture_default_str();
      app.add_option("--ring", o.ring_capacity, "frames a source ring holds (power of two)")
          ->capture_default_str();
      app.add_option("--concurrency", o.concurrency,
                     "concurrency of the parallel stages; 0 = number of hardware threads")
          ->capture_default_str();
      app.add_option("--threads", o.threads, "worker threads of the pipeline; 0 = hardware threads")
          ->capture_default_str();
      app.add_option("--inline-us", o.inline_budget_us,
                     "frames whose stages recently took at most this many µs run on the thread "
                     "that admits them while the graph is empty (no worker wake-up); 0 = always "
                     "hand off to a worker")
          ->capture_default_str();
      app.add_option("--trace", a->trace_file, "write Chrome trace-event JSON here (Perfetto)");
      app.add_option("--summary", a->summary_file, "write the summary as JSON here");
      return [a] {
        auto& opts = a->options;
        parse_stage_cost(a->stage_cost, opts);
        opts.policy = a->policy == "replay" ? hullcap::flow::SourcePolicy::kReplay
                                            : hullcap::flow::SourcePolicy::kLive;
        opts.check();
        std::ofstream trace;
        if (!a->trace_file.empty()) {
          trace.open(a->trace_file);
          if (!trace)
            throw hullcap::Error(fmt::format("--trace: cannot write '{}'", a->trace_file));
          opts.trace_records = 1u << 20;
        }
        spdlog::info("stress: {} cameras at {} fps for {} s, costs {} µs, policy {}, {} in flight",
                     opts.cameras, opts.fps, opts.seconds, a->stage_cost, a->policy,
                     opts.in_flight);
        const auto r = hullcap::pipelines::run_stress(opts, trace.is_open() ? &trace : nullptr);
        if (trace.is_open()) {
          trace.close();
          if (!trace)
            throw hullcap::Error(fmt::format("--trace: writing '{}' failed", a->trace_file));
          spdlog::info("trace written to {}", a->trace_file);
        }
        if (!a->summary_file.empty()) {
          std::ofstream out(a->summary_file);
          nlohmann::json j = hullcap::to_json(r.summary);
          j["produced"] = r.produced;
          j["pool_misses"] = r.pool_misses;
          j["order_errors"] = r.order_errors;
          j["cpu_us_per_frame_set"] = r.cpu_us_per_frame_set;
          j["inlined"] = r.counters.inlined;
          out << j.dump(2) << "\n";
          if (!out)
            throw hullcap::Error(fmt::format("--summary: cannot write '{}'", a->summary_file));
        }
        const auto& s = r.summary;
        fmt::print("frame sets: produced {} processed {} failed {} dropped {} (pool misses {})\n",
                   r.produced, s.frames, s.failed, s.drops, r.pool_misses);
        fmt::print("throughput: {:.1f} frame sets/s over {:.3f} s; max in flight {} of {}\n", s.fps,
                   s.seconds, r.counters.max_in_flight_seen, opts.in_flight);
        fmt::print("inline: {} of {} frame sets ran on the admitting thread (budget {} µs)\n",
                   r.counters.inlined, s.frames, opts.inline_budget_us);
        fmt::print("cpu: {:.3f} s for the process, {:.1f} µs per frame set; wall {:.3f} s\n",
                   r.cpu_seconds, r.cpu_us_per_frame_set, r.wall_seconds);
        fmt::print("pool: {} blocks of {} bytes, high water {}, exhausted {}\n", r.pool.block_count,
                   r.pool.block_bytes, r.pool.high_water, r.pool.exhausted);
        fmt::print("latency [ms]     count        p50        p95        p99        max\n");
        for (std::size_t i = 0; i < s.stages.size(); ++i) {
          if (i == 0) continue;  // the source's span is the ring wait, printed below
          print_stats(s.stages[i]);
        }
        print_stats(s.ring_wait);
        print_stats(s.end_to_end);
        if (r.order_errors != 0)
          throw hullcap::Error(
              fmt::format("stress: tracker saw {} frames out of order", r.order_errors));
        fmt::print("fps={:.1f} drops={} p50_ms={:.4f} p99_ms={:.4f}\n", s.fps, s.drops,
                   s.end_to_end.p50_ms, s.end_to_end.p99_ms);
        return 0;
      };
    });
