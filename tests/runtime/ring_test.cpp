#include "runtime/ring/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <memory>
#include <thread>
#include <vector>

namespace hullcap {
namespace {

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  EXPECT_THROW(SpscRing<int>(3), ContractError);
  EXPECT_THROW(SpscRing<int>(1), ContractError);
  EXPECT_EQ(SpscRing<int>(8).capacity(), 8u);
}

TEST(SpscRing, FullAndEmptyAtTheBounds) {
  SpscRing<int> ring(4);
  EXPECT_FALSE(ring.try_pop().has_value());
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.try_push(i));
  EXPECT_FALSE(ring.try_push(99));
  EXPECT_EQ(ring.size_approx(), 4u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ring.try_pop().value(), i);
  EXPECT_FALSE(ring.try_pop().has_value());
}

TEST(SpscRing, WrapsAroundManyTimesInOrder) {
  SpscRing<std::uint64_t> ring(4);
  std::uint64_t next_in = 0, next_out = 0;
  for (int round = 0; round < 1000; ++round) {
    const int n = 1 + round % 4;
    for (int i = 0; i < n; ++i) ASSERT_TRUE(ring.try_push(next_in++));
    for (int i = 0; i < n; ++i) {
      std::uint64_t v = 0;
      ASSERT_TRUE(ring.try_pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
  EXPECT_EQ(next_out, next_in);
}

TEST(SpscRing, CarriesMoveOnlyPayloadsAndDestroysLeftovers) {
  auto counter = std::make_shared<int>(0);
  {
    SpscRing<std::unique_ptr<std::shared_ptr<int>>> ring(4);
    EXPECT_TRUE(ring.try_push(std::make_unique<std::shared_ptr<int>>(counter)));
    EXPECT_TRUE(ring.try_push(std::make_unique<std::shared_ptr<int>>(counter)));
    auto p = ring.try_pop();
    ASSERT_TRUE(p.has_value());
    EXPECT_EQ(**p, counter);
    EXPECT_EQ(counter.use_count(), 3);  // counter + popped + one left in the ring
  }
  EXPECT_EQ(counter.use_count(), 1);  // the leftover was destroyed with the ring
}

TEST(SpscRing, FailedPushLeavesTheValueUntouched) {
  SpscRing<std::unique_ptr<int>> ring(2);
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(1)));
  ASSERT_TRUE(ring.try_push(std::make_unique<int>(2)));
  auto v = std::make_unique<int>(3);
  EXPECT_FALSE(ring.try_push(std::move(v)));
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(*v, 3);
}

// Two threads, a small ring so that it wraps and fills constantly: every
// value arrives exactly once and in order.
TEST(SpscRing, TwoThreadsSequenceIsPreserved) {
  constexpr std::uint64_t kCount = 200000;
  SpscRing<std::unique_ptr<std::uint64_t>> ring(8);
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kCount; ++i) {
      auto v = std::make_unique<std::uint64_t>(i);
      while (!ring.try_push(std::move(v))) std::this_thread::yield();
    }
  });
  std::uint64_t expected = 0;
  bool in_order = true;
  while (expected < kCount) {
    std::unique_ptr<std::uint64_t> v;
    if (!ring.try_pop(v)) {
      std::this_thread::yield();
      continue;
    }
    in_order = in_order && v != nullptr && *v == expected;
    ++expected;
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(expected, kCount);
  EXPECT_TRUE(ring.empty_approx());
}

}  // namespace
}  // namespace hullcap
