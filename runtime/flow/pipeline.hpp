// The pipeline builder: typed stages over the oneTBB flow graph, fed by
// producer threads through lock-free SPSC rings, with back-pressure (at most K
// frame sets in flight), live/replay source policies, contained stage errors
// and a trace of every frame.
//
// Usage (one source, a chain of stages, one sink):
//
//   flow::PipelineOptions opts;               // max_in_flight, policy, ...
//   flow::Pipeline pipe(opts);
//   auto [feed, frames] = pipe.source<FrameSet>("cameras");
//   auto masks = frames.parallel("segment", 4, [](const FrameSet& f) { return segment(f); });
//   auto hulls = masks.parallel("carve", 2, [&](const MaskSet& m) { return carver.carve(m); });
//   auto poses = hulls.serial("track", [&](const Hull& h) { return tracker.update(h); });
//   poses.sink("poses", [&](const flow::FrameStatus& s, const Pose* p) { if (p) write(*p); });
//   pipe.start();
//   std::thread camera([&] { while (...) if (feed.push(id, t, grab()) == PushResult::kStopped)
//   break; });
//   ...; pipe.stop(); camera.join(); pipe.wait();
//   TraceSummary s = pipe.summary();
//
// Threading: building (source/parallel/serial/sink) and start/stop/wait from
// one controlling thread; Feed::push from one producer thread per source.
// Stage functions run on the pipeline's own TBB arena (options.threads
// workers), or, for a frame admitted while the graph holds no other frame and
// whose stages have recently cost less than options.inline_budget_us, on the
// thread that admits it (the producer, the worker that finished the previous
// frame, or the controlling thread): a thread wake-up costs more than such a
// frame's work. A serial stage and the sink are never run concurrently with
// themselves and see frames in admission order, on either path.
//
// Values do not travel through the graph: each stage's output waits in a
// per-slot store (one entry per in-flight slot), and the graph carries only
// the frame's slot, so a hand-off copies a pointer, never a payload.
#pragma once

#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"
#include "runtime/ring/spsc_ring.hpp"
#include "runtime/trace/trace.hpp"

#include <tbb/flow_graph.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__SANITIZE_THREAD__)
#include <sanitizer/tsan_interface.h>
#endif

namespace hullcap::flow {

// What a source does when the graph is full (all K in-flight slots taken).
enum class SourcePolicy {
  kLive,    // keep at most live_max_waiting frames waiting; drop the oldest, count and trace it
  kReplay,  // Feed::push blocks until there is room: every frame is processed, in order
};

struct PipelineOptions {
  int max_in_flight = 4;  // frame sets admitted into the graph at once (tokens) [count]
  int ring_capacity = 8;  // frames a source ring holds [count]; a power of two >= 2
  SourcePolicy policy = SourcePolicy::kReplay;
  int live_max_waiting = 1;  // live: frames left waiting while the graph is full [count]
  // Worker threads that run the stages [count]; 0 = one per hardware thread.
  // The producer and controlling threads are not counted: they mostly block.
  int threads = 0;
  // A frame admitted while the graph holds no other frame runs on the
  // admitting thread when the recent cost of its stages [µs] (a decaying
  // maximum of the summed stage spans) is at most this; 0 = always hand off
  // to a worker. Below a thread wake-up's cost, a hand-off only adds latency.
  int inline_budget_us = 20;
  TraceOptions trace;  // what the trace keeps for the Chrome JSON
  // Throws hullcap::Error naming the bad field.
  void check() const;
};

enum class PushResult {
  kAccepted,       // queued; it will reach the sink (or be dropped as oldest, live)
  kDroppedNewest,  // live only: the ring itself was full; this frame was dropped, counted
  kStopped,        // the pipeline is stopping; the frame was not taken
};

// What the sink sees about a frame besides its value.
struct FrameStatus {
  std::uint64_t frame_id = 0;
  std::uint64_t seq = 0;               // admission order, 0, 1, 2, ...
  bool failed = false;                 // a stage threw; the value is absent
  std::string_view failed_stage;       // its name, when failed
  std::string_view error;              // the exception message, when failed
  const TraceRecord* trace = nullptr;  // spans so far (the sink's own is open)
};

// Live counters, readable from any thread while running.
struct PipelineCounters {
  std::uint64_t pushed = 0;     // frames accepted by Feed::push
  std::uint64_t admitted = 0;   // frames taken into the graph
  std::uint64_t completed = 0;  // frames past the sink (ok or failed)
  std::uint64_t dropped = 0;    // frames dropped before admission
  std::uint64_t errors = 0;     // stage exceptions
  std::uint64_t in_flight = 0;  // admitted and not yet past the sink
  std::uint64_t max_in_flight_seen = 0;
  std::uint64_t inlined = 0;  // frames run on the admitting thread (see inline_budget_us)
};

namespace detail {

#if defined(__SANITIZE_THREAD__)
// The graph hands messages between threads inside libtbb, which is not built
// with ThreadSanitizer; these make each hand-off of an envelope visible to it.
inline void tsan_acquire(const void* p) { __tsan_acquire(const_cast<void*>(p)); }
inline void tsan_release(const void* p) { __tsan_release(const_cast<void*>(p)); }
#else
inline void tsan_acquire(const void*) {}
inline void tsan_release(const void*) {}
#endif

// The per-frame state that travels with a frame set: one of K preallocated
// slots, so that admission costs no allocation.
struct FrameContext {
  TraceRecord trace;
  std::string error;  // message of the stage that failed
  std::uint32_t slot = 0;
  bool via_graph = false;       // handed to the graph (false: run on the admitting thread)
  std::uint64_t graph_seq = 0;  // order among the frames handed to the graph (sequencers)
};

// The message on every edge: only the frame's context. The stage's value
// waits in its Port, at the frame's slot; the edge type keeps the chain typed.
template <typename T>
struct Envelope {
  FrameContext* ctx = nullptr;

  Envelope() = default;
  explicit Envelope(FrameContext* c) : ctx(c) { tsan_release(this); }
  Envelope(const Envelope& o) : ctx((tsan_acquire(&o), o.ctx)) {
    tsan_release(&o);
    tsan_release(this);
  }
  Envelope& operator=(const Envelope& o) {
    tsan_acquire(&o);
    tsan_acquire(this);
    ctx = o.ctx;
    tsan_release(&o);
    tsan_release(this);
    return *this;
  }
  ~Envelope() { tsan_acquire(this); }
};

// Where one stage's outputs wait for the next stage: one value per in-flight
// slot (written by the stage, taken and reset by the next one), and the
// next stage's body for the inline path.
template <typename T>
struct Port {
  explicit Port(std::size_t slots) : values(slots) {}
  std::optional<T>& at(const FrameContext* ctx) { return values[ctx->slot]; }
  std::vector<std::optional<T>> values;
  std::function<void(const Envelope<T>&)> run_inline;  // set by the stage that continues it
};

class SourceBase {
 public:
  virtual ~SourceBase() = default;
  virtual void pump() = 0;
  virtual bool idle() const = 0;  // nothing waiting in the ring
  virtual void wake_producers() = 0;
};

// The non-template state of a pipeline.
class PipelineCore {
 public:
  explicit PipelineCore(const PipelineOptions& options);

  const PipelineOptions options;
  const int threads;  // workers of the arena (options.threads resolved)
  // Raises TBB's worker limit to `threads` while the pipeline lives (the
  // default is one less than the hardware threads, as if the thread that
  // builds the graph worked in it; here that thread blocks in wait()).
  std::unique_ptr<tbb::global_control> parallelism;
  tbb::task_arena arena;  // `threads` worker slots, one more for the controlling thread
  std::unique_ptr<tbb::flow::graph> graph;   // bound to `arena`
  std::vector<std::shared_ptr<void>> ports;  // the Port<T> of every stage
  std::vector<std::unique_ptr<tbb::flow::graph_node>> nodes;
  std::vector<std::string> stage_names;  // [0] = source, ..., last = sink
  std::unique_ptr<SourceBase> source;
  bool has_sink = false;
  std::unique_ptr<TraceCollector> collector;

  std::vector<FrameContext> contexts;
  // Free in-flight slots: pushed by the sink (one thread at a time), popped
  // by the source pump (one thread at a time). Its emptiness is "graph full".
  SpscRing<FrameContext*> free_slots;

  std::atomic<bool> started{false};
  std::atomic<bool> stopping{false};
  std::atomic<int> pushers{0};  // producers inside Feed::push
  std::atomic<std::uint64_t> pushed{0}, admitted{0}, completed{0}, dropped{0}, errors{0};
  std::atomic<std::uint64_t> in_flight{0}, max_in_flight_seen{0}, inlined{0};
  // Frames handed to the graph whose sink has not finished with them (low 32
  // bits; 0 means no stage is running any frame, so the admitting thread may
  // run one inline), plus kAtSink while one of them is in the sink. One word,
  // so that the pump reads both at once.
  static constexpr std::uint64_t kAtSink = std::uint64_t{1} << 32;
  std::atomic<std::uint64_t> graph_frames{0};
  // Recent cost of a frame's stages [ns], a decaying maximum; -1 = unknown.
  // Written by finish() (one thread at a time), read by the source pump.
  std::atomic<std::int64_t> work_estimate_ns{-1};

  template <typename T>
  Port<T>* make_port() {
    auto p = std::make_shared<Port<T>>(contexts.size());
    Port<T>* raw = p.get();
    ports.push_back(std::move(p));
    return raw;
  }
  // Where the pump sends the next frame.
  enum class Route {
    kGraph,   // hand it to a worker
    kInline,  // run it on the pump's thread now (the graph is empty, the stages cheap)
    kWait,    // leave it waiting: the graph's one frame is at the sink, whose
              // finish() pumps (on a thread that is awake) and runs it inline
  };
  [[nodiscard]] Route route() const;
  int add_stage(std::string name);
  void note_admitted();
  // A stage threw: mark the frame failed (later stages skip it).
  void fail(FrameContext* ctx, int stage, const char* what);
  // The sink is done with a frame: record it, free its slot, admit the next.
  void finish(FrameContext* ctx, int sink_stage);
};

template <typename T>
struct Pending {
  std::uint64_t frame_id = 0;
  std::int64_t capture_ns = 0;
  std::int64_t enqueue_ns = 0;
  T value;
};

template <typename T>
class Source final : public SourceBase {
 public:
  explicit Source(PipelineCore* core)
      : core_(core),
        ring_(static_cast<std::size_t>(core->options.ring_capacity)),
        port_(core->make_port<T>()) {}

  PushResult push(std::uint64_t frame_id, std::int64_t capture_ns, T&& value) {
    core_->pushers.fetch_add(1, std::memory_order_acq_rel);
    struct Leave {
      PipelineCore* core;
      ~Leave() {
        if (core->pushers.fetch_sub(1, std::memory_order_acq_rel) == 1) core->pushers.notify_all();
      }
    } leave{core_};
    if (core_->stopping.load(std::memory_order_acquire)) return PushResult::kStopped;
    Pending<T> p{frame_id, capture_ns, monotonic_ns(), std::move(value)};
    if (core_->options.policy == SourcePolicy::kLive) {
      if (!ring_.try_push(std::move(p))) {
        pump();  // trims the ring to live_max_waiting unless another thread pumps now
        if (!ring_.try_push(std::move(p))) {
          overflow_.fetch_add(1, std::memory_order_relaxed);
          core_->dropped.fetch_add(1, std::memory_order_relaxed);
          pump();
          return PushResult::kDroppedNewest;
        }
      }
    } else {
      while (!ring_.try_push(std::move(p))) {
        const std::uint32_t epoch = space_epoch_.load(std::memory_order_seq_cst);
        producer_waiting_.store(true, std::memory_order_seq_cst);
        pump();
        if (core_->stopping.load(std::memory_order_acquire)) {
          producer_waiting_.store(false);
          return PushResult::kStopped;
        }
        if (ring_.size_approx() == ring_.capacity()) space_epoch_.wait(epoch);
        producer_waiting_.store(false, std::memory_order_relaxed);
      }
    }
    core_->pushed.fetch_add(1, std::memory_order_relaxed);
    pump();
    return PushResult::kAccepted;
  }

  // Admits waiting frames while slots are free; at most one thread drains at
  // a time (the others leave a request and return at once, never blocking),
  // which keeps the ring's single-consumer contract.
  void pump() override {
    if (pump_requests_.fetch_add(1, std::memory_order_acq_rel) != 0) return;
    std::uint32_t seen = 1;
    for (;;) {
      drain();
      const std::uint32_t before = pump_requests_.fetch_sub(seen, std::memory_order_acq_rel);
      if (before == seen) return;
      seen = before - seen;
    }
  }

  bool idle() const override { return ring_.empty_approx(); }

  void wake_producers() override {
    space_epoch_.fetch_add(1, std::memory_order_seq_cst);
    space_epoch_.notify_all();
  }

  tbb::flow::receiver<Envelope<T>>* entry = nullptr;
  [[nodiscard]] Port<T>* port() const { return port_; }

 private:
  void drain() {
    if (!core_->started.load(std::memory_order_acquire)) return;
    bool popped = false;
    bool waiting = false;  // left a frame for the sink's pump (Route::kWait)
    if (const std::uint64_t n = overflow_.exchange(0, std::memory_order_relaxed); n > 0)
      for (std::uint64_t i = 0; i < n; ++i)
        core_->collector->add_drop(0, monotonic_ns(), "live: source ring full, newest dropped");
    for (;;) {
      if (spare_ == nullptr && !core_->free_slots.try_pop(spare_)) break;
      const PipelineCore::Route route = core_->route();
      // The frame stays in the ring (and the slot in spare_) for the pump
      // that finish() is about to make.
      if (route == PipelineCore::Route::kWait) {
        waiting = true;
        break;
      }
      std::optional<Pending<T>> p = ring_.try_pop();
      if (!p) break;
      popped = true;
      FrameContext* ctx = std::exchange(spare_, nullptr);
      ctx->error.clear();
      TraceRecord& tr = ctx->trace;
      tr.reset();
      tr.frame_id = p->frame_id;
      tr.seq = next_seq_++;
      tr.slot = ctx->slot;
      tr.capture_ns = p->capture_ns;
      tr.enqueue_ns = p->enqueue_ns;
      tr.admit_ns = monotonic_ns();
      tr.spans[0] = Span{p->enqueue_ns, tr.admit_ns, trace_thread_id()};
      port_->at(ctx).emplace(std::move(p->value));
      core_->note_admitted();
      if (route == PipelineCore::Route::kInline) {
        // Nothing else is in the graph and the stages are cheap: run them
        // here, now. finish() asks for another pump, which this loop serves.
        ctx->via_graph = false;
        core_->inlined.fetch_add(1, std::memory_order_relaxed);
        port_->run_inline(Envelope<T>(ctx));
      } else {
        ctx->via_graph = true;
        ctx->graph_seq = next_graph_seq_++;
        core_->graph_frames.fetch_add(1, std::memory_order_relaxed);
        entry->try_put(Envelope<T>(ctx));
      }
    }
    if (core_->options.policy == SourcePolicy::kLive && (spare_ == nullptr || waiting)) {
      // Graph full (or a frame waiting for the sink's pump): the frames that
      // waited longest are the least useful now.
      const auto keep = static_cast<std::size_t>(core_->options.live_max_waiting);
      while (ring_.size_approx() > keep) {
        std::optional<Pending<T>> p = ring_.try_pop();
        if (!p) break;
        core_->dropped.fetch_add(1, std::memory_order_relaxed);
        core_->collector->add_drop(p->frame_id, monotonic_ns(),
                                   "live: graph full, oldest waiting frame dropped");
      }
    }
    if (popped && core_->options.policy == SourcePolicy::kReplay) {
      // The RMW orders this pop before the flag check against a producer
      // that is about to wait (it compares the epoch it read before).
      space_epoch_.fetch_add(1, std::memory_order_seq_cst);
      if (producer_waiting_.load(std::memory_order_seq_cst)) space_epoch_.notify_all();
    }
  }

  PipelineCore* core_;
  SpscRing<Pending<T>> ring_;
  std::atomic<std::uint32_t> pump_requests_{0};
  std::atomic<std::uint32_t> space_epoch_{0};
  std::atomic<bool> producer_waiting_{false};
  std::atomic<std::uint64_t> overflow_{0};
  Port<T>* port_;                  // admitted values wait here for the first stage
  FrameContext* spare_ = nullptr;  // a slot taken while the ring was empty
  std::uint64_t next_seq_ = 0;
  std::uint64_t next_graph_seq_ = 0;
};

}  // namespace detail

// The producer side of a source: one thread pushes frames (see SourcePolicy).
// Cheap to copy; valid while its Pipeline lives.
template <typename T>
class Feed {
 public:
  // Hands a frame to the pipeline. Live: never blocks. Replay: blocks while
  // the ring is full (no sleep: woken when the graph takes a frame) and
  // returns kStopped if stop() is called meanwhile. Thread: the one producer.
  PushResult push(std::uint64_t frame_id, std::int64_t capture_ns, T value) {
    return source_->push(frame_id, capture_ns, std::move(value));
  }

 private:
  friend class Pipeline;
  explicit Feed(detail::Source<T>* s) : source_(s) {}
  detail::Source<T>* source_;
};

// A typed output port of the chain under construction. Each Stage may be
// continued once (the chain is linear). Valid while its Pipeline lives.
template <typename T>
class Stage {
 public:
  // Adds a stateless stage run on up to `concurrency` frames at once.
  // fn: Out(const T&) (or Out(T)), called concurrently, so it must be safe
  // for that (it is called through a const reference). An exception from fn
  // fails the frame: it is counted and traced, later stages skip it and the
  // sink sees it with failed = true.
  template <typename Fn>
  auto parallel(std::string name, int concurrency, Fn fn) {
    HULLCAP_CHECK(concurrency >= 1, "stage '{}': concurrency must be >= 1, got {}", name,
                  concurrency);
    return add(std::move(name), static_cast<std::size_t>(concurrency), false,
               [fn = std::move(fn)](const T& in) { return std::invoke(fn, in); });
  }

  // Adds a stage run on one frame at a time, in admission order (a
  // sequencer_node restores the order after any earlier stage). fn may keep
  // state (a tracker); the error contract is as for parallel().
  template <typename Fn>
  auto serial(std::string name, Fn fn) {
    return add(std::move(name), 1, true,
               [fn = std::move(fn)](const T& in) mutable { return std::invoke(fn, in); });
  }

  // Ends the chain: fn(const FrameStatus&, const T* value) runs serially in
  // admission order for every admitted frame; value is null for a failed
  // frame. The frame's slot is freed when fn returns.
  template <typename Fn>
  void sink(std::string name, Fn fn) {
    HULLCAP_CHECK(!core_->has_sink, "pipeline already has a sink");
    HULLCAP_CHECK(!continued_, "stage already continued: the chain is linear");
    continued_ = true;
    const int index = core_->add_stage(std::move(name));
    detail::PipelineCore* core = core_;
    detail::Port<T>* in_port = port_;
    auto body = [core, index, in_port, fn = std::move(fn)](const detail::Envelope<T>& in) mutable {
      detail::tsan_acquire(&in);
      // Successive calls of a serial body are ordered inside libtbb (or by
      // the inline path's hand-over); tell TSan.
      detail::tsan_acquire(&fn);
      detail::FrameContext* ctx = in.ctx;
      if (ctx->via_graph)
        core->graph_frames.fetch_add(detail::PipelineCore::kAtSink, std::memory_order_release);
      TraceRecord& tr = ctx->trace;
      Span& span = tr.spans[static_cast<std::size_t>(index)];
      span.thread = trace_thread_id();
      const bool cpu = core->options.trace.cpu_time;
      const std::int64_t cpu0 = cpu ? thread_cpu_ns() : 0;
      span.begin_ns = monotonic_ns();
      FrameStatus status;
      status.frame_id = tr.frame_id;
      status.seq = tr.seq;
      status.failed = tr.failed;
      if (tr.failed) {
        status.failed_stage = core->stage_names[static_cast<std::size_t>(tr.failed_stage)];
        status.error = ctx->error;
      }
      status.trace = &tr;
      std::optional<T>& value = in_port->at(ctx);
      try {
        fn(static_cast<const FrameStatus&>(status),
           tr.failed || !value ? static_cast<const T*>(nullptr) : &*value);
      } catch (const std::exception& e) {
        core->fail(ctx, index, e.what());
      } catch (...) {
        core->fail(ctx, index, "unknown exception");
      }
      // Payload buffers go back to their pools before the slot is reused.
      value.reset();
      span.end_ns = monotonic_ns();
      if (cpu) span.cpu_ns = thread_cpu_ns() - cpu0;
      detail::tsan_release(&fn);
      core->finish(ctx, index);
    };
    // One body object serves both paths (the graph's node and the inline
    // run), so a stateful sink keeps one state.
    auto shared = std::make_shared<decltype(body)>(std::move(body));
    in_port->run_inline = [shared](const detail::Envelope<T>& in) { (*shared)(in); };
    using Node = tbb::flow::function_node<detail::Envelope<T>, tbb::flow::continue_msg>;
    auto node = std::make_unique<Node>(*core_->graph, 1, [shared](const detail::Envelope<T>& in) {
      detail::tsan_acquire(&in);  // before reading `shared`, built by the controlling thread
      (*shared)(in);
      return tbb::flow::continue_msg{};
    });
    connect(*node, true);
    core_->nodes.push_back(std::move(node));
    core_->has_sink = true;
  }

 private:
  friend class Pipeline;
  template <typename U>
  friend class Stage;

  Stage(detail::PipelineCore* core, detail::Source<T>* source,
        tbb::flow::sender<detail::Envelope<T>>* out, detail::Port<T>* port, bool ordered)
      : core_(core), source_(source), out_(out), port_(port), ordered_(ordered) {}

  template <typename Body>
  auto add(std::string name, std::size_t concurrency, bool serial, Body fn) {
    using Out = std::decay_t<std::invoke_result_t<Body&, const T&>>;
    static_assert(!std::is_void_v<Out>, "a stage must return a value; end the chain with sink()");
    HULLCAP_CHECK(!core_->has_sink, "pipeline already has a sink");
    HULLCAP_CHECK(!continued_, "stage already continued: the chain is linear");
    continued_ = true;
    const int index = core_->add_stage(std::move(name));
    detail::PipelineCore* core = core_;
    detail::Port<T>* in_port = port_;
    detail::Port<Out>* out_port = core_->make_port<Out>();
    auto body = [core, index, serial, in_port, out_port, fn = std::move(fn)](
                    const detail::Envelope<T>& in) mutable -> detail::Envelope<Out> {
      detail::tsan_acquire(&in);
      detail::FrameContext* ctx = in.ctx;
      std::optional<T>& value = in_port->at(ctx);
      if (ctx->trace.failed || !value) {
        value.reset();
        return detail::Envelope<Out>(ctx);
      }
      // A serial body's calls are ordered inside libtbb; tell TSan. (Not for
      // a parallel body: that would hide races between its calls.)
      if (serial) detail::tsan_acquire(&fn);
      Span& span = ctx->trace.spans[static_cast<std::size_t>(index)];
      span.thread = trace_thread_id();
      const bool cpu = core->options.trace.cpu_time;
      const std::int64_t cpu0 = cpu ? thread_cpu_ns() : 0;
      span.begin_ns = monotonic_ns();
      try {
        out_port->at(ctx).emplace(fn(*value));
      } catch (const std::exception& e) {
        core->fail(ctx, index, e.what());
      } catch (...) {
        core->fail(ctx, index, "unknown exception");
      }
      // The input is not needed any more: free its buffers early.
      value.reset();
      span.end_ns = monotonic_ns();
      if (cpu) span.cpu_ns = thread_cpu_ns() - cpu0;
      if (serial) detail::tsan_release(&fn);
      return detail::Envelope<Out>(ctx);
    };
    auto shared = std::make_shared<decltype(body)>(std::move(body));
    in_port->run_inline = [shared, out_port](const detail::Envelope<T>& in) {
      const detail::Envelope<Out> out = (*shared)(in);
      out_port->run_inline(out);
    };
    using Node = tbb::flow::function_node<detail::Envelope<T>, detail::Envelope<Out>>;
    auto node =
        std::make_unique<Node>(*core_->graph, concurrency, [shared](const detail::Envelope<T>& in) {
          // Before reading `shared` (see the sink).
          detail::tsan_acquire(&in);
          return (*shared)(in);
        });
    Node* raw = node.get();
    connect(*node, serial);
    core_->nodes.push_back(std::move(node));
    // No function_node keeps its outputs in order, not even a serial one: it
    // releases its concurrency (spawning the next queued call) before it
    // passes its output on, so another worker can overtake it.
    return Stage<Out>(core_, nullptr, raw, out_port, false);
  }

  // Links this port to `next`, through a sequencer if `next` needs order and
  // any stage came before it.
  void connect(tbb::flow::receiver<detail::Envelope<T>>& next, bool needs_order) {
    tbb::flow::receiver<detail::Envelope<T>>* target = &next;
    if (needs_order && !ordered_) {
      using Seq = tbb::flow::sequencer_node<detail::Envelope<T>>;
      auto seq = std::make_unique<Seq>(*core_->graph, [](const detail::Envelope<T>& e) {
        detail::tsan_acquire(&e);
        // Frames run inline never enter the graph: number only the others.
        return static_cast<std::size_t>(e.ctx->graph_seq);
      });
      tbb::flow::make_edge(*seq, next);
      target = seq.get();
      core_->nodes.push_back(std::move(seq));
    }
    if (out_ != nullptr) {
      tbb::flow::make_edge(*out_, *target);
    } else {
      source_->entry = target;
    }
  }

  detail::PipelineCore* core_;
  detail::Source<T>* source_;                    // set for the source's own port
  tbb::flow::sender<detail::Envelope<T>>* out_;  // set for a stage's port
  detail::Port<T>* port_;                        // where this port's values wait
  bool ordered_;  // frames leave in admission order (only the source's port)
  bool continued_ = false;
};

// Owns the graph, the source, the in-flight slots and the trace. Not movable
// (Feed and Stage point into it). Destroying it mid-run stops and drains it.
class Pipeline {
 public:
  explicit Pipeline(const PipelineOptions& options);
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;
  ~Pipeline();

  // The pipeline's one source of messages of type T (movable; copyable if a
  // stage's input). Returns the producer's Feed and the first port.
  template <typename T>
  std::pair<Feed<T>, Stage<T>> source(std::string name) {
    HULLCAP_CHECK(core_->source == nullptr, "pipeline already has a source");
    HULLCAP_CHECK(!core_->started.load(), "source() after start()");
    auto src = std::make_unique<detail::Source<T>>(core_.get());
    detail::Source<T>* raw = src.get();
    core_->source = std::move(src);
    core_->add_stage(std::move(name));
    // The source's own port is "ordered": the pump admits one frame at a time.
    return {Feed<T>(raw), Stage<T>(core_.get(), raw, nullptr, raw->port(), true)};
  }

  // Begins admitting frames. The chain must end in a sink.
  void start();
  // Sources refuse new frames (a blocked replay push returns kStopped); what
  // was accepted still drains. Safe from any thread, more than once.
  void stop();
  // Blocks until stop() was called, producers left push(), and every
  // accepted frame passed the sink (or was dropped). Controlling thread.
  void wait();

  [[nodiscard]] PipelineCounters counters() const;
  // After wait(): the latency/throughput summary and the trace.
  [[nodiscard]] TraceSummary summary() const;
  [[nodiscard]] const TraceCollector& trace() const;

 private:
  std::unique_ptr<detail::PipelineCore> core_;
  bool waited_ = false;
};

}  // namespace hullcap::flow
