// Wiring of the stress pipeline; the stage stand-ins only burn time and
// touch their inputs so that the runtime's own cost is what is measured.
#include "pipelines/stress/stress.hpp"

#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"
#include "runtime/flow/frame_set.hpp"

#include <tbb/info.h>

#include <chrono>
#include <cstring>
#include <ostream>
#include <thread>

namespace hullcap::pipelines {

void StressOptions::check() const {
  if (cameras < 1 || cameras > FrameSet::kMaxCameras)
    throw Error(
        fmt::format("stress: cameras must be in [1, {}], got {}", FrameSet::kMaxCameras, cameras));
  if (!(fps >= 0) || fps > 1e6)
    throw Error(fmt::format("stress: fps must be in [0, 1e6], got {}", fps));
  if (!(seconds > 0) || seconds > 86400)
    throw Error(fmt::format("stress: seconds must be in (0, 86400], got {}", seconds));
  if (seg_cost_us < 0 || carve_cost_us < 0 || track_cost_us < 0 || seg_cost_us > 10'000'000 ||
      carve_cost_us > 10'000'000 || track_cost_us > 10'000'000)
    throw Error("stress: stage costs must be in [0, 10000000] µs");
  if (width < 1 || height < 1 || width > 8192 || height > 8192)
    throw Error(fmt::format("stress: image size {}x{} out of [1, 8192]", width, height));
  if (concurrency < 0)
    throw Error(fmt::format("stress: concurrency must be >= 0, got {}", concurrency));
  flow::PipelineOptions p;
  p.max_in_flight = in_flight;
  p.ring_capacity = ring_capacity;
  p.threads = threads;
  p.inline_budget_us = inline_budget_us;
  p.check();
}

namespace {

void burn_us(int us) {
  if (us <= 0) return;
  const std::int64_t until = monotonic_ns() + std::int64_t{us} * 1000;
  while (monotonic_ns() < until) {
  }
}

// Stand-ins of the real messages: small values, as a mask set or a hull
// would be pooled buffers too.
struct MaskSetStandIn {
  std::uint64_t frame_id = 0;
  std::uint32_t checksum = 0;
};
struct HullStandIn {
  std::uint64_t frame_id = 0;
  std::uint32_t voxels = 0;
};
struct PoseStandIn {
  std::uint64_t frame_id = 0;
  std::uint64_t tracked = 0;
};

}  // namespace

StressResult run_stress(const StressOptions& o, std::ostream* trace_out) {
  o.check();
  const int width = o.width, height = o.height, cameras = o.cameras;
  const int concurrency = o.concurrency > 0 ? o.concurrency : tbb::info::default_concurrency();

  PoolOptions po;
  po.name = "camera images";
  po.block_bytes = static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3;
  // Every slot of the ring and of the graph, one set being filled, and slack
  // for copies the graph releases just after the sink.
  po.block_count = static_cast<std::size_t>(cameras) *
                   static_cast<std::size_t>(o.in_flight + o.ring_capacity + 3);
  BufferPool pool(po);

  flow::PipelineOptions popts;
  popts.max_in_flight = o.in_flight;
  popts.ring_capacity = o.ring_capacity;
  popts.policy = o.policy;
  popts.threads = o.threads;
  popts.inline_budget_us = o.inline_budget_us;
  popts.trace.max_records = trace_out != nullptr ? o.trace_records : 0;
  flow::Pipeline pipe(popts);

  auto [feed, frames] = pipe.source<FrameSet>("cameras");
  auto masks = frames.parallel("segmentation", concurrency, [&o](const FrameSet& f) {
    MaskSetStandIn m{f.frame_id, 0};
    for (int c = 0; c < f.camera_count; ++c)
      m.checksum +=
          static_cast<std::uint32_t>(f.images[static_cast<std::size_t>(c)].buffer.data()[0]);
    burn_us(o.seg_cost_us);
    return m;
  });
  auto hulls = masks.parallel("carving", concurrency, [&o](const MaskSetStandIn& m) {
    burn_us(o.carve_cost_us);
    return HullStandIn{m.frame_id, m.checksum};
  });
  std::uint64_t order_errors = 0;
  std::uint64_t last_frame = 0;
  bool first = true;
  auto poses = hulls.serial("tracking", [&](const HullStandIn& h) {
    // Serial and in order: the stateful tracker relies on it.
    if (!first && h.frame_id <= last_frame) ++order_errors;
    first = false;
    last_frame = h.frame_id;
    burn_us(o.track_cost_us);
    return PoseStandIn{h.frame_id, h.voxels};
  });
  std::uint64_t sunk = 0;
  poses.sink("sink", [&sunk](const flow::FrameStatus&, const PoseStandIn*) { ++sunk; });

  const std::int64_t start_ns = monotonic_ns();
  const double cpu0 = process_cpu_seconds();
  pipe.start();
  std::uint64_t produced = 0, pool_misses = 0;
  std::thread camera([&, f = feed]() mutable {
    const auto t0 = std::chrono::steady_clock::now();
    const auto end = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                              std::chrono::duration<double>(o.seconds));
    const auto period = o.fps > 0 ? std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                        std::chrono::duration<double>(1.0 / o.fps))
                                  : std::chrono::steady_clock::duration::zero();
    for (std::uint64_t i = 0;; ++i) {
      const auto due = t0 + period * static_cast<std::int64_t>(i);
      if (due >= end || std::chrono::steady_clock::now() >= end) break;
      // The camera's frame clock, not a wait for another thread.
      if (o.fps > 0) std::this_thread::sleep_until(due);
      FrameSet set;
      set.frame_id = i;
      set.camera_count = cameras;
      bool complete = true;
      for (int c = 0; c < cameras && complete; ++c) {
        Image& img = set.images[static_cast<std::size_t>(c)];
        img = Image{pool.try_acquire(), width, height, CV_8UC3};
        if (img.empty()) {
          complete = false;
          break;
        }
        // Stamp the frame number: touches one cache line, not the image.
        std::memcpy(img.buffer.mutable_data(), &i, sizeof(i));
        set.capture_ns[static_cast<std::size_t>(c)] = monotonic_ns();
      }
      ++produced;
      if (!complete) {
        ++pool_misses;
        continue;
      }
      if (f.push(i, set.earliest_capture_ns(), std::move(set)) == flow::PushResult::kStopped) break;
    }
  });
  camera.join();
  pipe.stop();
  pipe.wait();

  StressResult r;
  r.wall_seconds = static_cast<double>(monotonic_ns() - start_ns) * 1e-9;
  r.cpu_seconds = process_cpu_seconds() - cpu0;
  r.summary = pipe.summary();
  r.counters = pipe.counters();
  r.pool = pool.stats();
  r.produced = produced;
  r.pool_misses = pool_misses;
  r.order_errors = order_errors;
  r.summary.drops += pool_misses;
  if (r.summary.frames > 0)
    r.cpu_us_per_frame_set = r.cpu_seconds / static_cast<double>(r.summary.frames) * 1e6;
  if (trace_out != nullptr && o.trace_records > 0) pipe.trace().write_chrome_trace(*trace_out);
  HULLCAP_CHECK(sunk == r.counters.completed, "sink saw {} frames, pipeline completed {}", sunk,
                r.counters.completed);
  return r;
}

}  // namespace hullcap::pipelines
