#include "runtime/flow/frame_set.hpp"
#include "runtime/flow/pipeline.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace hullcap::flow {
namespace {

// Busy work instead of sleep: the stage really occupies its thread.
void spin_us(int us) {
  const std::int64_t until = monotonic_ns() + std::int64_t{us} * 1000;
  while (monotonic_ns() < until) {
  }
}

PipelineOptions options(SourcePolicy policy, int in_flight) {
  PipelineOptions o;
  o.policy = policy;
  o.max_in_flight = in_flight;
  o.ring_capacity = 8;
  return o;
}

// Guards against a hang: a future that does not become ready in time fails
// the test instead of blocking ctest until its timeout.
constexpr auto kHangGuard = std::chrono::seconds(60);

TEST(Pipeline, OptionsNameTheBadField) {
  PipelineOptions o;
  o.ring_capacity = 6;
  try {
    o.check();
    FAIL() << "expected hullcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ring_capacity"), std::string::npos);
  }
  o = PipelineOptions{};
  o.max_in_flight = 0;
  EXPECT_THROW(o.check(), Error);
}

TEST(Pipeline, OrderIsRestoredAfterParallelStages) {
  Pipeline pipe(options(SourcePolicy::kReplay, 6));
  auto [feed, frames] = pipe.source<int>("src");
  // Later frames finish first in the parallel stage (less work).
  auto a = frames.parallel("uneven", 4, [](const int& v) {
    spin_us(50 * (3 - v % 4));
    return v * 2;
  });
  auto b = a.parallel("more", 3, [](const int& v) { return v + 1; });
  std::atomic<int> serial_inside{0};
  bool overlap = false;
  auto c = b.serial("serial", [&](const int& v) {
    overlap = overlap || serial_inside.fetch_add(1) != 0;
    serial_inside.fetch_sub(1);
    return v;
  });
  std::vector<int> seen;
  c.sink("sink", [&](const FrameStatus& s, const int* v) {
    ASSERT_FALSE(s.failed);
    seen.push_back(*v);
  });
  pipe.start();
  constexpr int kFrames = 400;
  for (int i = 0; i < kFrames; ++i)
    ASSERT_EQ(feed.push(static_cast<std::uint64_t>(i), monotonic_ns(), i), PushResult::kAccepted);
  pipe.stop();
  pipe.wait();
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i * 2 + 1);
  EXPECT_FALSE(overlap);
}

TEST(Pipeline, ReplayLosesNothingFromAProducerThread) {
  Pipeline pipe(options(SourcePolicy::kReplay, 3));
  auto [feed, frames] = pipe.source<std::uint64_t>("src");
  auto a = frames.parallel("work", 2, [](const std::uint64_t& v) {
    spin_us(static_cast<int>(v % 3) * 20);
    return v;
  });
  std::vector<std::uint64_t> seen;
  a.sink("sink", [&](const FrameStatus& s, const std::uint64_t* v) {
    EXPECT_EQ(s.frame_id, *v);
    seen.push_back(*v);
  });
  pipe.start();
  constexpr std::uint64_t kFrames = 3000;
  std::thread producer([&, f = feed] {
    auto feed_copy = f;
    for (std::uint64_t i = 0; i < kFrames; ++i) feed_copy.push(i, monotonic_ns(), std::uint64_t{i});
  });
  producer.join();
  pipe.stop();
  pipe.wait();
  ASSERT_EQ(seen.size(), kFrames);
  for (std::uint64_t i = 0; i < kFrames; ++i) ASSERT_EQ(seen[i], i);
  const TraceSummary s = pipe.summary();
  EXPECT_EQ(s.frames, kFrames);
  EXPECT_EQ(s.drops, 0u);
  EXPECT_EQ(pipe.counters().dropped, 0u);
}

TEST(Pipeline, LiveDropsTheOldestAndNeverBlocksTheProducer) {
  PipelineOptions o = options(SourcePolicy::kLive, 2);
  o.live_max_waiting = 1;
  o.trace.max_records = 100;
  Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("camera");
  auto a = frames.parallel("work", 2, [](const int& v) { return v; });
  std::promise<void> release;
  std::shared_future<void> released = release.get_future().share();
  std::vector<int> seen;
  a.sink("sink", [&](const FrameStatus&, const int* v) {
    released.wait();  // the graph stays full until the producer is done
    seen.push_back(*v);
  });
  pipe.start();
  constexpr int kFrames = 50;
  auto producer = std::async(std::launch::async, [&, f = feed]() mutable {
    int accepted = 0;
    for (int i = 0; i < kFrames; ++i)
      accepted += f.push(static_cast<std::uint64_t>(i), monotonic_ns(), i) == PushResult::kAccepted;
    return accepted;
  });
  // The producer finishes although nothing can leave the graph.
  ASSERT_EQ(producer.wait_for(kHangGuard), std::future_status::ready);
  EXPECT_EQ(producer.get(), kFrames);
  release.set_value();
  pipe.stop();
  pipe.wait();
  // Frames 0 and 1 took the two slots; of those that waited only the newest
  // survived, every older one was dropped.
  EXPECT_EQ(seen, (std::vector<int>{0, 1, kFrames - 1}));
  const TraceSummary s = pipe.summary();
  EXPECT_EQ(s.drops, static_cast<std::uint64_t>(kFrames - 3));
  EXPECT_EQ(pipe.counters().dropped, static_cast<std::uint64_t>(kFrames - 3));
}

TEST(Pipeline, InFlightBoundHolds) {
  constexpr int kInFlight = 3;
  Pipeline pipe(options(SourcePolicy::kReplay, kInFlight));
  auto [feed, frames] = pipe.source<int>("src");
  std::atomic<int> inside{0};
  std::atomic<int> max_inside{0};
  auto a = frames.parallel("enter", 4, [&](const int& v) {
    const int now = inside.fetch_add(1) + 1;
    int seen = max_inside.load();
    while (now > seen && !max_inside.compare_exchange_weak(seen, now)) {
    }
    spin_us(30);
    return v;
  });
  auto b = a.parallel("middle", 4, [](const int& v) { return v; });
  b.sink("leave", [&](const FrameStatus&, const int*) { inside.fetch_sub(1); });
  pipe.start();
  std::thread producer([&, f = feed]() mutable {
    for (int i = 0; i < 500; ++i) f.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
  });
  producer.join();
  pipe.stop();
  pipe.wait();
  EXPECT_LE(max_inside.load(), kInFlight);
  EXPECT_GE(max_inside.load(), 1);
  EXPECT_LE(pipe.counters().max_in_flight_seen, static_cast<std::uint64_t>(kInFlight));
  EXPECT_EQ(pipe.counters().completed, 500u);
}

TEST(Pipeline, StageFailureIsContained) {
  PipelineOptions o = options(SourcePolicy::kReplay, 4);
  o.trace.max_records = 1000;
  Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("src");
  auto a = frames.parallel("flaky", 3, [](const int& v) {
    if (v % 7 == 3) throw std::runtime_error("bad frame " + std::to_string(v));
    return v;
  });
  std::atomic<int> later_calls{0};
  auto b = a.serial("later", [&](const int& v) {
    later_calls.fetch_add(1);
    return v;
  });
  std::vector<std::uint64_t> order;
  int failed = 0;
  bool messages_ok = true;
  b.sink("sink", [&](const FrameStatus& s, const int* v) {
    order.push_back(s.frame_id);
    if (s.failed) {
      ++failed;
      messages_ok = messages_ok && v == nullptr && s.failed_stage == "flaky" &&
                    s.error == "bad frame " + std::to_string(s.frame_id);
    } else {
      messages_ok = messages_ok && v != nullptr && *v == static_cast<int>(s.frame_id);
    }
  });
  pipe.start();
  constexpr int kFrames = 200;
  for (int i = 0; i < kFrames; ++i) feed.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
  pipe.stop();
  pipe.wait();
  int expected_failed = 0;
  for (int i = 0; i < kFrames; ++i) expected_failed += i % 7 == 3;
  ASSERT_EQ(order.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i)
    EXPECT_EQ(order[static_cast<std::size_t>(i)], static_cast<std::uint64_t>(i));
  EXPECT_EQ(failed, expected_failed);
  EXPECT_EQ(later_calls.load(), kFrames - expected_failed);
  EXPECT_TRUE(messages_ok);
  const TraceSummary s = pipe.summary();
  EXPECT_EQ(s.errors, static_cast<std::uint64_t>(expected_failed));
  EXPECT_EQ(s.failed, static_cast<std::uint64_t>(expected_failed));
}

TEST(Pipeline, SinkExceptionIsContainedToo) {
  Pipeline pipe(options(SourcePolicy::kReplay, 2));
  auto [feed, frames] = pipe.source<int>("src");
  int calls = 0;
  frames.sink("sink", [&](const FrameStatus&, const int* v) {
    ++calls;
    if (*v == 5) throw std::runtime_error("sink failed");
  });
  pipe.start();
  for (int i = 0; i < 20; ++i) feed.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
  pipe.stop();
  pipe.wait();
  EXPECT_EQ(calls, 20);
  EXPECT_EQ(pipe.counters().errors, 1u);
}

TEST(Pipeline, StopMidRunDrainsAndUnblocksTheProducer) {
  Pipeline pipe(options(SourcePolicy::kReplay, 4));
  auto [feed, frames] = pipe.source<FrameSet>("cameras");
  PoolOptions po;
  po.block_bytes = 64 * 48;
  po.block_count = 4 * (4 + 8 + 4);
  BufferPool pool(po);
  auto a = frames.parallel("work", 2, [](const FrameSet& f) {
    spin_us(100);
    return f.camera_count;
  });
  std::atomic<int> sunk{0};
  std::promise<void> enough;
  a.sink("sink", [&](const FrameStatus&, const int*) {
    if (sunk.fetch_add(1) + 1 == 30) enough.set_value();
  });
  pipe.start();
  std::atomic<std::uint64_t> accepted{0};
  std::thread producer([&, f = feed]() mutable {
    for (std::uint64_t i = 0;; ++i) {
      FrameSet set;
      set.frame_id = i;
      set.camera_count = 4;
      for (int c = 0; c < 4; ++c) {
        set.images[static_cast<std::size_t>(c)] = Image{pool.try_acquire(), 64, 48, CV_8UC1};
        set.capture_ns[static_cast<std::size_t>(c)] = monotonic_ns();
      }
      if (f.push(i, set.earliest_capture_ns(), std::move(set)) == PushResult::kStopped) return;
      accepted.fetch_add(1);
    }
  });
  ASSERT_EQ(enough.get_future().wait_for(kHangGuard), std::future_status::ready);
  pipe.stop();
  producer.join();
  pipe.wait();
  EXPECT_EQ(static_cast<std::uint64_t>(sunk.load()), accepted.load());
  EXPECT_EQ(pipe.counters().in_flight, 0u);
  EXPECT_EQ(pool.stats().in_use, 0u);  // every buffer came back
  EXPECT_EQ(pool.stats().exhausted, 0u);
}

TEST(Pipeline, DestructorMidRunDrainsWithoutHanging) {
  std::atomic<int> sunk{0};
  std::uint64_t admitted = 0;
  {
    PipelineOptions o = options(SourcePolicy::kLive, 2);
    Pipeline pipe(o);
    auto [feed, frames] = pipe.source<std::vector<int>>("src");
    auto a = frames.parallel("work", 2, [](const std::vector<int>& v) {
      spin_us(200);
      return v.size();
    });
    a.sink("sink", [&](const FrameStatus&, const std::size_t*) { sunk.fetch_add(1); });
    pipe.start();
    for (int i = 0; i < 40; ++i)
      feed.push(static_cast<std::uint64_t>(i), monotonic_ns(), std::vector<int>(16, i));
    admitted = pipe.counters().admitted;
    // The pipeline goes out of scope with frames in flight and waiting.
  }
  EXPECT_GE(static_cast<std::uint64_t>(sunk.load()), admitted);
  EXPECT_GT(sunk.load(), 0);
}

// One frame at a time from a producer thread: each push waits until the
// previous frame left the sink, as a camera at a low frame rate.
struct OneAtATime {
  std::mutex mutex;
  std::condition_variable cv;
  int done = 0;
  void mark() {
    std::lock_guard lock(mutex);
    ++done;
    cv.notify_all();
  }
  void wait_for(int n) {
    std::unique_lock lock(mutex);
    cv.wait(lock, [&] { return done >= n; });
  }
};

TEST(Pipeline, CheapFramesRunOnTheAdmittingThreadWhenTheGraphIsEmpty) {
  PipelineOptions o = options(SourcePolicy::kLive, 4);
  o.inline_budget_us = 1'000'000;  // any cost counts as cheap: the test is not timed
  Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("camera");
  std::vector<std::thread::id> stage_threads, sink_threads;
  auto a = frames.parallel("work", 2, [](const int& v) { return v; });
  auto b = a.serial("record", [&](const int& v) {
    stage_threads.push_back(std::this_thread::get_id());
    return v;
  });
  OneAtATime gate;
  std::vector<int> seen;
  b.sink("sink", [&](const FrameStatus&, const int* v) {
    seen.push_back(*v);
    sink_threads.push_back(std::this_thread::get_id());
    gate.mark();
  });
  pipe.start();
  constexpr int kFrames = 40;
  std::thread producer([&, f = feed]() mutable {
    for (int i = 0; i < kFrames; ++i) {
      EXPECT_EQ(f.push(static_cast<std::uint64_t>(i), monotonic_ns(), i), PushResult::kAccepted);
      gate.wait_for(i + 1);
    }
  });
  producer.join();
  pipe.stop();
  pipe.wait();
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kFrames));
  for (int i = 0; i < kFrames; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  // The first frame has no cost estimate yet and goes to a worker; so may
  // the second, if it comes before the first one's finish() made the
  // estimate. Every later one runs inline: pushed while the frame before it
  // is at the sink, it waits for that sink's own pump, on a thread already
  // awake, instead of waking another; then each frame finds the graph empty.
  EXPECT_GE(pipe.counters().inlined, static_cast<std::uint64_t>(kFrames - 2));
  // One thread ran all of an inline frame: the producer, or the worker that
  // finished the frame before it.
  for (int i = 1; i < kFrames; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_EQ(stage_threads[k], sink_threads[k]) << "frame " << i;
  }
  EXPECT_EQ(pipe.summary().frames, static_cast<std::uint64_t>(kFrames));
}

TEST(Pipeline, ZeroInlineBudgetAlwaysHandsOffToTheGraph) {
  PipelineOptions o = options(SourcePolicy::kReplay, 2);
  o.inline_budget_us = 0;
  Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("src");
  std::vector<std::thread::id> threads;
  auto a = frames.serial("record", [&](const int& v) {
    threads.push_back(std::this_thread::get_id());
    return v;
  });
  OneAtATime gate;
  a.sink("sink", [&](const FrameStatus&, const int*) { gate.mark(); });
  pipe.start();
  constexpr int kFrames = 10;
  std::thread::id producer_id;
  std::thread producer([&, f = feed]() mutable {
    producer_id = std::this_thread::get_id();
    for (int i = 0; i < kFrames; ++i) {
      f.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
      gate.wait_for(i + 1);
    }
  });
  producer.join();
  pipe.stop();
  pipe.wait();
  EXPECT_EQ(pipe.counters().inlined, 0u);
  ASSERT_EQ(threads.size(), static_cast<std::size_t>(kFrames));
  for (const auto& t : threads) EXPECT_NE(t, producer_id);
}

TEST(Pipeline, InlineAndGraphFramesMixInOrderWithOneStageState) {
  PipelineOptions o = options(SourcePolicy::kReplay, 4);
  o.inline_budget_us = 1000;
  Pipeline pipe(o);
  auto [feed, frames] = pipe.source<int>("src");
  // Bursts of 5 frames; the first frame of every 4th burst costs more than
  // the budget, so the frames after it go to the graph (several in flight,
  // finishing out of order in the parallel stage) until the estimate has
  // decayed, and the later bursts run inline again.
  constexpr int kBurst = 5, kBursts = 24;
  auto a = frames.parallel("uneven", 3, [](const int& v) {
    if (v % (4 * kBurst) == 0) spin_us(3000);
    return v;
  });
  int last = -1;
  bool in_order = true;
  auto b = a.serial("stateful", [&](const int& v) {
    in_order = in_order && v == last + 1;
    last = v;
    return v;
  });
  OneAtATime gate;
  std::vector<int> seen;
  b.sink("sink", [&](const FrameStatus& s, const int* v) {
    ASSERT_FALSE(s.failed);
    seen.push_back(*v);
    gate.mark();
  });
  pipe.start();
  std::thread producer([&, f = feed]() mutable {
    for (int i = 0; i < kBurst * kBursts; ++i) {
      f.push(static_cast<std::uint64_t>(i), monotonic_ns(), i);
      if (i % kBurst == kBurst - 1) gate.wait_for(i + 1);
    }
  });
  producer.join();
  pipe.stop();
  pipe.wait();
  EXPECT_TRUE(in_order);
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kBurst * kBursts));
  for (int i = 0; i < kBurst * kBursts; ++i) EXPECT_EQ(seen[static_cast<std::size_t>(i)], i);
  const PipelineCounters k = pipe.counters();
  EXPECT_GT(k.inlined, 0u);
  EXPECT_LT(k.inlined, static_cast<std::uint64_t>(kBurst * kBursts));
  EXPECT_LE(k.max_in_flight_seen, 4u);
}

TEST(Pipeline, DestroyedBeforeStartIsFine) {
  Pipeline pipe(options(SourcePolicy::kLive, 2));
  auto [feed, frames] = pipe.source<int>("src");
  frames.sink("sink", [](const FrameStatus&, const int*) {});
  EXPECT_EQ(feed.push(0, monotonic_ns(), 1), PushResult::kAccepted);  // waits in the ring
}

TEST(Pipeline, BuilderContractsAreChecked) {
  Pipeline pipe(options(SourcePolicy::kReplay, 2));
  EXPECT_THROW(pipe.start(), ContractError);  // no source
  auto [feed, frames] = pipe.source<int>("src");
  EXPECT_THROW(pipe.start(), ContractError);  // no sink
  EXPECT_THROW((void)pipe.source<int>("again"), ContractError);
  auto a = frames.parallel("a", 1, [](const int& v) { return v; });
  EXPECT_THROW((void)frames.parallel("b", 1, [](const int& v) { return v; }), ContractError);
  EXPECT_THROW((void)a.parallel("zero", 0, [](const int& v) { return v; }), ContractError);
  a.sink("sink", [](const FrameStatus&, const int*) {});
  pipe.start();
  pipe.stop();
  pipe.wait();
}

}  // namespace
}  // namespace hullcap::flow
