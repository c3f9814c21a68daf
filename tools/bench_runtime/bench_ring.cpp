// SPSC ring vs tbb::concurrent_bounded_queue: one producer thread, one
// consumer thread, same capacity and the same try/spin protocol, measured
// alternately in the same run so that machine load hits both alike.
#include "runtime/ring/spsc_ring.hpp"

#include <benchmark/benchmark.h>
#include <tbb/concurrent_queue.h>

#include <chrono>
#include <cstdint>
#include <thread>

namespace {

constexpr std::size_t kCapacity = 1024;
constexpr std::uint64_t kItems = 1 << 20;

// Both sides spin until their try_ call succeeds, yielding after a few
// thousand misses: on a machine with more runnable threads than cores the
// other side may not be running at all.
template <typename TryPush, typename TryPop>
double run_pair(TryPush try_push, TryPop try_pop) {
  const auto t0 = std::chrono::steady_clock::now();
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kItems; ++i) {
      for (int spins = 0; !try_push(i); ++spins)
        if ((spins & 4095) == 4095) std::this_thread::yield();
    }
  });
  std::uint64_t sum = 0;
  for (std::uint64_t i = 0; i < kItems; ++i) {
    std::uint64_t v = 0;
    for (int spins = 0; !try_pop(v); ++spins)
      if ((spins & 4095) == 4095) std::this_thread::yield();
    sum += v;
  }
  producer.join();
  benchmark::DoNotOptimize(sum);
  if (sum != kItems * (kItems - 1) / 2) return 0;  // lost or duplicated items
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double ring_seconds(std::size_t capacity = kCapacity) {
  hullcap::SpscRing<std::uint64_t> ring(capacity);
  return run_pair([&](std::uint64_t v) { return ring.try_push(v); },
                  [&](std::uint64_t& v) { return ring.try_pop(v); });
}

double tbb_seconds(std::size_t capacity = kCapacity) {
  tbb::concurrent_bounded_queue<std::uint64_t> q;
  q.set_capacity(static_cast<std::ptrdiff_t>(capacity));
  return run_pair([&](std::uint64_t v) { return q.try_push(v); },
                  [&](std::uint64_t& v) { return q.try_pop(v); });
}

void BM_SpscRing(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(ring_seconds());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItems));
}
BENCHMARK(BM_SpscRing)->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(5);

void BM_TbbConcurrentBoundedQueue(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(tbb_seconds());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kItems));
}
BENCHMARK(BM_TbbConcurrentBoundedQueue)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

// Both queues, alternating within each iteration; counters give items/s of
// each and their ratio. The argument is the capacity: when the two threads
// cannot run at the same time (more runnable threads than cores), every
// context switch moves at most one ring-full, so a larger ring shows more of
// the queues' own cost and less of the scheduler's.
void BM_RingVsTbbQueue(benchmark::State& state) {
  const auto capacity = static_cast<std::size_t>(state.range(0));
  double ring = 0, tbbq = 0;
  for (auto _ : state) {
    const double r = ring_seconds(capacity);
    const double t = tbb_seconds(capacity);
    ring += r;
    tbbq += t;
    state.SetIterationTime(r + t);
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(kItems);
  state.counters["ring_items_per_s"] = benchmark::Counter(n / ring);
  state.counters["tbb_items_per_s"] = benchmark::Counter(n / tbbq);
  state.counters["ring_over_tbb"] = benchmark::Counter(tbbq / ring);
}
BENCHMARK(BM_RingVsTbbQueue)
    ->Arg(1024)
    ->Arg(65536)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);

// One thread, batches of half the capacity pushed then popped: the cost of
// the operations themselves, free of scheduling effects.
constexpr std::size_t kBatch = kCapacity / 2;

template <typename TryPush, typename TryPop>
void same_thread_rounds(benchmark::State& state, TryPush try_push, TryPop try_pop) {
  std::uint64_t sum = 0;
  for (auto _ : state) {
    for (std::uint64_t i = 0; i < kBatch; ++i) benchmark::DoNotOptimize(try_push(i));
    std::uint64_t v = 0;
    for (std::uint64_t i = 0; i < kBatch; ++i) {
      benchmark::DoNotOptimize(try_pop(v));
      sum += v;
    }
  }
  benchmark::DoNotOptimize(sum);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kBatch));
}

void BM_SpscRingSameThread(benchmark::State& state) {
  hullcap::SpscRing<std::uint64_t> ring(kCapacity);
  same_thread_rounds(
      state, [&](std::uint64_t v) { return ring.try_push(v); },
      [&](std::uint64_t& v) { return ring.try_pop(v); });
}
BENCHMARK(BM_SpscRingSameThread);

void BM_TbbQueueSameThread(benchmark::State& state) {
  tbb::concurrent_bounded_queue<std::uint64_t> q;
  q.set_capacity(kCapacity);
  same_thread_rounds(
      state, [&](std::uint64_t v) { return q.try_push(v); },
      [&](std::uint64_t& v) { return q.try_pop(v); });
}
BENCHMARK(BM_TbbQueueSameThread);

}  // namespace
