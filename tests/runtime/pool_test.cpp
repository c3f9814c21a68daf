#include "runtime/flow/frame_set.hpp"
#include "runtime/core/error.hpp"
#include "runtime/pool/buffer_pool.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <thread>
#include <vector>

// Counting global allocator: proves that the steady state allocates nothing.
namespace {
std::atomic<std::uint64_t> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace hullcap {
namespace {

PoolOptions small_pool(std::size_t blocks) {
  PoolOptions o;
  o.block_bytes = 64 * 48;
  o.block_count = blocks;
  o.name = "test";
  return o;
}

TEST(BufferPool, OptionsNameTheBadField) {
  PoolOptions o = small_pool(0);
  try {
    o.check();
    FAIL() << "expected hullcap::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("block_count"), std::string::npos);
  }
}

TEST(BufferPool, BuffersReturnWhenTheLastHandleGoes) {
  BufferPool pool(small_pool(2));
  PooledBuffer a = pool.try_acquire();
  ASSERT_TRUE(a);
  PooledBuffer b = a;  // shared
  EXPECT_EQ(a.use_count(), 2u);
  EXPECT_EQ(pool.stats().in_use, 1u);
  a.reset();
  EXPECT_EQ(pool.stats().in_use, 1u);
  b.reset();
  const PoolStats s = pool.stats();
  EXPECT_EQ(s.in_use, 0u);
  EXPECT_EQ(s.acquired, 1u);
  EXPECT_EQ(s.released, 1u);
}

TEST(BufferPool, ExhaustionIsCountedAndRecovers) {
  BufferPool pool(small_pool(2));
  PooledBuffer a = pool.try_acquire();
  PooledBuffer b = pool.try_acquire();
  PooledBuffer c = pool.try_acquire();
  EXPECT_TRUE(a);
  EXPECT_TRUE(b);
  EXPECT_FALSE(c);
  EXPECT_EQ(pool.stats().exhausted, 1u);
  EXPECT_EQ(pool.stats().high_water, 2u);
  a.reset();
  EXPECT_TRUE(pool.try_acquire());
}

TEST(BufferPool, SharedBlocksAreReadOnly) {
  BufferPool pool(small_pool(1));
  PooledBuffer a = pool.try_acquire();
  a.mutable_data()[0] = std::byte{42};
  PooledBuffer b = a;
  EXPECT_THROW((void)a.mutable_data(), ContractError);
  EXPECT_EQ(b.data()[0], std::byte{42});
}

TEST(BufferPool, MatViewSharesTheBlockWithoutCopy) {
  BufferPool pool(small_pool(1));
  PooledBuffer a = pool.try_acquire();
  cv::Mat m = a.mutable_view(48, 64, CV_8UC1);
  m.setTo(7);
  const cv::Mat v = a.view(48, 64, CV_8UC1);
  EXPECT_EQ(static_cast<const void*>(v.data), static_cast<const void*>(a.data()));
  EXPECT_EQ(v.at<std::uint8_t>(47, 63), 7);
  EXPECT_THROW((void)a.view(480, 640, CV_8UC3), ContractError);
}

TEST(BufferPool, HandlesMayOutliveThePool) {
  PooledBuffer keep;
  {
    BufferPool pool(small_pool(1));
    keep = pool.try_acquire();
    keep.mutable_data()[0] = std::byte{1};
  }
  EXPECT_EQ(keep.data()[0], std::byte{1});  // still valid (checked by ASan)
}

TEST(BufferPool, SteadyStateFramesAllocateNothing) {
  BufferPool pool(small_pool(16));
  auto make_set = [&pool](std::uint64_t id) {
    FrameSet f;
    f.frame_id = id;
    f.camera_count = 4;
    for (int c = 0; c < 4; ++c) {
      f.images[c] = Image{pool.try_acquire(), 64, 48, CV_8UC1};
      f.capture_ns[c] = static_cast<std::int64_t>(id * 10 + c);
    }
    return f;
  };
  { FrameSet warm = make_set(0); }
  const std::uint64_t before = g_allocations.load();
  for (std::uint64_t id = 1; id < 1000; ++id) {
    FrameSet f = make_set(id);
    FrameSet copy = f;  // a stage's copy shares the buffers
    ASSERT_FALSE(copy.images[3].empty());
    ASSERT_EQ(copy.images[0].mat().cols, 64);
  }
  EXPECT_EQ(g_allocations.load() - before, 0u);
  EXPECT_EQ(pool.stats().exhausted, 0u);
  EXPECT_EQ(pool.stats().in_use, 0u);
}

// Several threads share and drop handles of the same blocks; every block
// comes back exactly once (run under TSan and ASan in CI).
TEST(BufferPool, ConcurrentShareAndReleaseReturnsEveryBlock) {
  BufferPool pool(small_pool(8));
  constexpr int kThreads = 4;
  constexpr int kRounds = 400;
  std::vector<std::thread> threads;
  std::atomic<std::uint64_t> got{0};
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < kRounds; ++i) {
        PooledBuffer b = pool.try_acquire();
        if (!b) continue;
        got.fetch_add(1, std::memory_order_relaxed);
        b.mutable_data()[1] = std::byte{static_cast<unsigned char>(i)};
        PooledBuffer c = b;
        std::thread reader([c] { (void)c.data()[1]; });
        b.reset();
        reader.join();
      }
    });
  }
  for (auto& t : threads) t.join();
  const PoolStats s = pool.stats();
  EXPECT_EQ(s.acquired, got.load());
  EXPECT_EQ(s.released, got.load());
  EXPECT_EQ(s.in_use, 0u);
  EXPECT_EQ(s.acquired + s.exhausted, static_cast<std::uint64_t>(kThreads * kRounds));
}

}  // namespace
}  // namespace hullcap
