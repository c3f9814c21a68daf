// Non-template part of the pipeline builder: slots, completion, start/stop/wait.
#include "runtime/flow/pipeline.hpp"

#include <tbb/info.h>

#include <algorithm>
#include <bit>

#if defined(__SANITIZE_THREAD__)
// libtbb is not built with ThreadSanitizer, so the synchronisation inside it
// is invisible and TSan reports TBB's own bookkeeping as racy. Silenced are
// only reports whose innermost frame is in TBB's headers, and those against
// TBB's internal synchronisation objects (its graph wait counter, spin
// mutexes, aggregators) or the destruction of TBB's nodes after
// wait_for_all(). Our code's accesses stay checked: the envelopes and the
// serial bodies annotate each hand-off (see Envelope).
extern "C" const char* __tsan_default_suppressions() {
  return "race_top:tbb::detail::\n"
         "race_top:oneapi/tbb/\n"
         "race_top:libtbb.so\n"
         "race:tbb::detail::d1::wait_context\n"
         "race:tbb::detail::d1::spin_rw_mutex\n"
         "race:tbb::detail::d1::aggregator_generic\n"
         "race:oneapi/tbb/detail/_aggregator.h\n"
         "race:oneapi/tbb/spin_rw_mutex.h\n"
         "race:oneapi/tbb/detail/_task.h\n"
         "race:~function_node\n"
         "race:~sequencer_node\n";
}
#endif

namespace hullcap::flow {

void PipelineOptions::check() const {
  if (max_in_flight < 1 || max_in_flight > 4096)
    throw Error(fmt::format("pipeline: max_in_flight must be in [1, 4096], got {}", max_in_flight));
  if (ring_capacity < 2 || (ring_capacity & (ring_capacity - 1)) != 0 || ring_capacity > 65536)
    throw Error(fmt::format("pipeline: ring_capacity must be a power of two in [2, 65536], got {}",
                            ring_capacity));
  if (live_max_waiting < 0 || live_max_waiting >= ring_capacity)
    throw Error(
        fmt::format("pipeline: live_max_waiting must be in [0, ring_capacity-1 = {}], got {}",
                    ring_capacity - 1, live_max_waiting));
  if (threads < 0 || threads > 256)
    throw Error(fmt::format("pipeline: threads must be in [0, 256], got {}", threads));
  if (inline_budget_us < 0 || inline_budget_us > 1'000'000)
    throw Error(fmt::format("pipeline: inline_budget_us must be in [0, 1000000], got {}",
                            inline_budget_us));
  trace.check();
}

namespace detail {

namespace {
std::size_t slot_ring_capacity(int k) {
  return std::bit_ceil(static_cast<std::size_t>(std::max(k, 2)));
}
PipelineOptions checked(const PipelineOptions& o) {
  o.check();
  return o;
}
int resolve_threads(const PipelineOptions& o) {
  return o.threads > 0 ? o.threads : std::max(1, tbb::info::default_concurrency());
}
// TBB's worker limit is one less than its allowed parallelism; raise it so
// that the arena gets `threads` workers. A lower limit set by the
// application (a global_control of its own) still wins: TBB keeps the least.
std::unique_ptr<tbb::global_control> raise_parallelism(int threads) {
  const auto want = static_cast<std::size_t>(threads) + 1;
  if (tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism) >= want)
    return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, want);
}
}  // namespace

PipelineCore::PipelineCore(const PipelineOptions& opts)
    : options(checked(opts)),
      threads(resolve_threads(opts)),
      parallelism(raise_parallelism(threads)),
      // One slot more than workers, reserved for the controlling thread's wait().
      arena(threads + 1, 1),
      graph(arena.execute([] { return std::make_unique<tbb::flow::graph>(); })),
      contexts(static_cast<std::size_t>(opts.max_in_flight)),
      free_slots(slot_ring_capacity(opts.max_in_flight)) {
  for (std::size_t i = 0; i < contexts.size(); ++i) {
    contexts[i].slot = static_cast<std::uint32_t>(i);
    HULLCAP_CHECK(free_slots.try_push(&contexts[i]), "slot ring too small");
  }
}

int PipelineCore::add_stage(std::string name) {
  HULLCAP_CHECK(!started.load(), "stage '{}' added after start()", name);
  HULLCAP_CHECK(static_cast<int>(stage_names.size()) < kMaxTraceStages,
                "a pipeline has at most {} stages (source and sink included)", kMaxTraceStages);
  stage_names.push_back(std::move(name));
  return static_cast<int>(stage_names.size()) - 1;
}

void PipelineCore::note_admitted() {
  admitted.fetch_add(1, std::memory_order_relaxed);
  const std::uint64_t now = in_flight.fetch_add(1, std::memory_order_acq_rel) + 1;
  std::uint64_t seen = max_in_flight_seen.load(std::memory_order_relaxed);
  while (now > seen &&
         !max_in_flight_seen.compare_exchange_weak(seen, now, std::memory_order_relaxed)) {
  }
}

void PipelineCore::fail(FrameContext* ctx, int stage, const char* what) {
  errors.fetch_add(1, std::memory_order_relaxed);
  if (!ctx->trace.failed) {
    ctx->trace.failed = true;
    ctx->trace.failed_stage = stage;
    ctx->error = what;
  }
}

PipelineCore::Route PipelineCore::route() const {
  const std::int64_t budget = std::int64_t{options.inline_budget_us} * 1000;
  if (budget <= 0) return Route::kGraph;
  const std::int64_t estimate = work_estimate_ns.load(std::memory_order_relaxed);
  if (estimate < 0 || estimate > budget) return Route::kGraph;
  // Acquire: pairs with finish()'s release, so the last graph frame's sink
  // (its state, the trace collector, the slot ring's producer side) is done.
  const std::uint64_t word = graph_frames.load(std::memory_order_acquire);
  const std::uint64_t in_graph = word & (kAtSink - 1);
  if (in_graph == 0) return Route::kInline;
  // The one graph frame is at the sink; its finish() pumps after freeing the
  // graph, on a thread that is awake, and runs the waiting frame inline.
  // If that finish() has pumped meanwhile, the pump that found this one
  // draining left a request, so this pump looks again: nothing is left.
  if (in_graph == 1 && (word & kAtSink) != 0) return Route::kWait;
  return Route::kGraph;
}

void PipelineCore::finish(FrameContext* ctx, int sink_stage) {
  const bool via_graph = ctx->via_graph;  // ctx may be reused once its slot is free
  TraceRecord& tr = ctx->trace;
  tr.done_ns = monotonic_ns();
  // The frame's work: its stages' spans (the source's span is its wait).
  std::int64_t work = 0;
  for (int i = 1; i <= sink_stage; ++i) {
    const Span& s = tr.spans[static_cast<std::size_t>(i)];
    if (s.begin_ns != 0) work += s.end_ns - s.begin_ns;
  }
  // A decaying maximum: one slow frame sends the next ones to the graph at
  // once; the estimate falls back by 1/8 per frame.
  const std::int64_t before = work_estimate_ns.load(std::memory_order_relaxed);
  work_estimate_ns.store(before < 0 ? work : std::max(work, before - before / 8),
                         std::memory_order_relaxed);
  if (tr.failed) collector->add_error(tr, tr.failed_stage, ctx->error);
  collector->add_frame(tr);
  completed.fetch_add(1, std::memory_order_relaxed);
  in_flight.fetch_sub(1, std::memory_order_acq_rel);
  HULLCAP_CHECK(free_slots.try_push(ctx), "in-flight slot returned twice");
  if (via_graph) {
    graph_frames.fetch_sub(1 + kAtSink, std::memory_order_release);
  }
  source->pump();
}

}  // namespace detail

Pipeline::Pipeline(const PipelineOptions& options)
    : core_(std::make_unique<detail::PipelineCore>(options)) {}

Pipeline::~Pipeline() {
  try {
    stop();
    wait();
  } catch (const std::exception&) {
    // A destructor must not throw; wait() only throws on a broken contract,
    // which was already reported when it happened.
  }
}

void Pipeline::start() {
  detail::PipelineCore& c = *core_;
  HULLCAP_CHECK(!c.started.load(), "start() called twice");
  HULLCAP_CHECK(c.source != nullptr, "pipeline has no source");
  HULLCAP_CHECK(c.has_sink, "pipeline has no sink: end the chain with sink()");
  c.collector = std::make_unique<TraceCollector>(c.stage_names, c.options.trace);
  c.started.store(true, std::memory_order_release);
  c.source->pump();
}

void Pipeline::stop() {
  detail::PipelineCore& c = *core_;
  if (c.stopping.exchange(true, std::memory_order_acq_rel)) return;
  c.stopping.notify_all();
  if (c.source) c.source->wake_producers();
}

void Pipeline::wait() {
  detail::PipelineCore& c = *core_;
  if (waited_) return;
  c.stopping.wait(false, std::memory_order_acquire);
  for (int n = c.pushers.load(std::memory_order_acquire); n != 0;
       n = c.pushers.load(std::memory_order_acquire))
    c.pushers.wait(n, std::memory_order_acquire);
  if (c.started.load(std::memory_order_acquire)) {
    // Each round admits what the freed slots allow; a round without
    // progress while frames remain means a frame is stuck (a bug).
    for (;;) {
      const std::uint64_t before = c.completed.load(std::memory_order_acquire);
      c.source->pump();
      c.graph->wait_for_all();
      // Pumping once more also acquires whatever the last pump on a worker
      // thread wrote (the ring's consumer side, drop events).
      c.source->pump();
      if (c.source->idle() && c.in_flight.load(std::memory_order_acquire) == 0) break;
      HULLCAP_CHECK(c.completed.load(std::memory_order_acquire) != before ||
                        c.in_flight.load(std::memory_order_acquire) == 0,
                    "pipeline drain made no progress ({} frames in flight)", c.in_flight.load());
    }
  }
  waited_ = true;
}

PipelineCounters Pipeline::counters() const {
  const detail::PipelineCore& c = *core_;
  PipelineCounters k;
  k.pushed = c.pushed.load(std::memory_order_relaxed);
  k.admitted = c.admitted.load(std::memory_order_relaxed);
  k.completed = c.completed.load(std::memory_order_relaxed);
  k.dropped = c.dropped.load(std::memory_order_relaxed);
  k.errors = c.errors.load(std::memory_order_relaxed);
  k.in_flight = c.in_flight.load(std::memory_order_relaxed);
  k.max_in_flight_seen = c.max_in_flight_seen.load(std::memory_order_relaxed);
  k.inlined = c.inlined.load(std::memory_order_relaxed);
  return k;
}

TraceSummary Pipeline::summary() const {
  HULLCAP_CHECK(core_->collector != nullptr, "summary() before start()");
  HULLCAP_CHECK(waited_, "summary() before wait()");
  TraceSummary s = core_->collector->summary();
  return s;
}

const TraceCollector& Pipeline::trace() const {
  HULLCAP_CHECK(core_->collector != nullptr, "trace() before start()");
  return *core_->collector;
}

}  // namespace hullcap::flow
