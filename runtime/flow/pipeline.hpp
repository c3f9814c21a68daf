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
// Stage functions run on TBB worker threads (and, for the first stage, maybe
// on the producer's thread's submission); a serial stage and the sink are
// never run concurrently with themselves and see frames in admission order.
#pragma once

#include "runtime/core/clock.hpp"
#include "runtime/core/error.hpp"
#include "runtime/ring/spsc_ring.hpp"
#include "runtime/trace/trace.hpp"

#include <tbb/flow_graph.h>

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
  TraceOptions trace;        // what the trace keeps for the Chrome JSON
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
};

// The message on every edge: the frame's context and the stage's value
// (absent when an earlier stage failed).
template <typename T>
struct Envelope {
  FrameContext* ctx = nullptr;
  mutable std::optional<T> value;  // mutable: the sink releases it before the slot

  Envelope() = default;
  explicit Envelope(FrameContext* c) : ctx(c) { tsan_release(this); }
  Envelope(FrameContext* c, T&& v) : ctx(c), value(std::move(v)) { tsan_release(this); }
  Envelope(const Envelope& o) : ctx((tsan_acquire(&o), o.ctx)), value(o.value) {
    tsan_release(&o);
    tsan_release(this);
  }
  Envelope(Envelope&& o) noexcept : ctx((tsan_acquire(&o), o.ctx)), value(std::move(o.value)) {
    tsan_release(&o);
    tsan_release(this);
  }
  Envelope& operator=(const Envelope& o) {
    tsan_acquire(&o);
    tsan_acquire(this);
    ctx = o.ctx;
    value = o.value;
    tsan_release(&o);
    tsan_release(this);
    return *this;
  }
  Envelope& operator=(Envelope&& o) noexcept {
    tsan_acquire(&o);
    tsan_acquire(this);
    ctx = o.ctx;
    value = std::move(o.value);
    tsan_release(&o);
    tsan_release(this);
    return *this;
  }
  ~Envelope() { tsan_acquire(this); }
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
  tbb::flow::graph graph;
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
  std::atomic<std::uint64_t> in_flight{0}, max_in_flight_seen{0};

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
      : core_(core), ring_(static_cast<std::size_t>(core->options.ring_capacity)) {}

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

 private:
  void drain() {
    if (!core_->started.load(std::memory_order_acquire)) return;
    bool popped = false;
    if (const std::uint64_t n = overflow_.exchange(0, std::memory_order_relaxed); n > 0)
      for (std::uint64_t i = 0; i < n; ++i)
        core_->collector->add_drop(0, monotonic_ns(), "live: source ring full, newest dropped");
    for (;;) {
      if (spare_ == nullptr && !core_->free_slots.try_pop(spare_)) break;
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
      core_->note_admitted();
      entry->try_put(Envelope<T>(ctx, std::move(p->value)));
    }
    if (core_->options.policy == SourcePolicy::kLive && spare_ == nullptr) {
      // Graph full: the frames that waited longest are the least useful now.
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
  FrameContext* spare_ = nullptr;  // a slot taken while the ring was empty
  std::uint64_t next_seq_ = 0;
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
  // sequencer_node restores the order after parallel stages). fn may keep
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
    auto body = [core, index, fn = std::move(fn)](
                    const detail::Envelope<T>& in) mutable -> tbb::flow::continue_msg {
      detail::tsan_acquire(&in);
      // Successive calls of a serial body are ordered inside libtbb; tell TSan.
      detail::tsan_acquire(&fn);
      detail::FrameContext* ctx = in.ctx;
      TraceRecord& tr = ctx->trace;
      Span& span = tr.spans[static_cast<std::size_t>(index)];
      span.thread = trace_thread_id();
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
      try {
        fn(static_cast<const FrameStatus&>(status),
           tr.failed || !in.value ? static_cast<const T*>(nullptr) : &*in.value);
      } catch (const std::exception& e) {
        core->fail(ctx, index, e.what());
      } catch (...) {
        core->fail(ctx, index, "unknown exception");
      }
      // Payload buffers go back to their pools before the slot is reused.
      in.value.reset();
      span.end_ns = monotonic_ns();
      detail::tsan_release(&fn);
      core->finish(ctx, index);
      return {};
    };
    using Node = tbb::flow::function_node<detail::Envelope<T>, tbb::flow::continue_msg>;
    auto node = std::make_unique<Node>(core_->graph, 1, std::move(body));
    connect(*node, true);
    core_->nodes.push_back(std::move(node));
    core_->has_sink = true;
  }

 private:
  friend class Pipeline;
  template <typename U>
  friend class Stage;

  Stage(detail::PipelineCore* core, detail::Source<T>* source,
        tbb::flow::sender<detail::Envelope<T>>* out, bool ordered)
      : core_(core), source_(source), out_(out), ordered_(ordered) {}

  template <typename Body>
  auto add(std::string name, std::size_t concurrency, bool serial, Body fn) {
    using Out = std::decay_t<std::invoke_result_t<Body&, const T&>>;
    static_assert(!std::is_void_v<Out>, "a stage must return a value; end the chain with sink()");
    HULLCAP_CHECK(!core_->has_sink, "pipeline already has a sink");
    HULLCAP_CHECK(!continued_, "stage already continued: the chain is linear");
    continued_ = true;
    const int index = core_->add_stage(std::move(name));
    detail::PipelineCore* core = core_;
    auto body = [core, index, serial, fn = std::move(fn)](
                    const detail::Envelope<T>& in) mutable -> detail::Envelope<Out> {
      detail::tsan_acquire(&in);
      detail::FrameContext* ctx = in.ctx;
      if (ctx->trace.failed || !in.value) return detail::Envelope<Out>(ctx);
      // A serial body's calls are ordered inside libtbb; tell TSan. (Not for
      // a parallel body: that would hide races between its calls.)
      if (serial) detail::tsan_acquire(&fn);
      Span& span = ctx->trace.spans[static_cast<std::size_t>(index)];
      span.thread = trace_thread_id();
      span.begin_ns = monotonic_ns();
      std::optional<Out> out;
      try {
        out.emplace(fn(*in.value));
      } catch (const std::exception& e) {
        core->fail(ctx, index, e.what());
      } catch (...) {
        core->fail(ctx, index, "unknown exception");
      }
      // The input is not needed any more: free its buffers early.
      in.value.reset();
      span.end_ns = monotonic_ns();
      if (serial) detail::tsan_release(&fn);
      return out ? detail::Envelope<Out>(ctx, std::move(*out)) : detail::Envelope<Out>(ctx);
    };
    using Node = tbb::flow::function_node<detail::Envelope<T>, detail::Envelope<Out>>;
    auto node = std::make_unique<Node>(core_->graph, concurrency, std::move(body));
    Node* raw = node.get();
    connect(*node, serial);
    core_->nodes.push_back(std::move(node));
    // A parallel stage of concurrency 1 keeps a FIFO order; wider ones do not.
    return Stage<Out>(core_, nullptr, raw, serial || (concurrency == 1 && ordered_));
  }

  // Links this port to `next`, through a sequencer if `next` needs order and
  // a parallel stage came before it.
  void connect(tbb::flow::receiver<detail::Envelope<T>>& next, bool needs_order) {
    tbb::flow::receiver<detail::Envelope<T>>* target = &next;
    if (needs_order && !ordered_) {
      using Seq = tbb::flow::sequencer_node<detail::Envelope<T>>;
      auto seq = std::make_unique<Seq>(core_->graph, [](const detail::Envelope<T>& e) {
        detail::tsan_acquire(&e);
        return static_cast<std::size_t>(e.ctx->trace.seq);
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
  bool ordered_;                                 // frames leave in admission order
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
    return {Feed<T>(raw), Stage<T>(core_.get(), raw, nullptr, true)};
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
