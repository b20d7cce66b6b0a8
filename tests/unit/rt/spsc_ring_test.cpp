#include "rt/spsc_ring.hpp"

#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace ballast::rt {
namespace {

TEST(SpscRing, PopsInPushOrder) {
  SpscRing<int, 8> ring;
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(ring.try_push(i));
  EXPECT_EQ(ring.size_approx(), 5U);
  for (int i = 0; i < 5; ++i) {
    int out = -1;
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out, i);
  }
  EXPECT_TRUE(ring.empty_approx());
}

TEST(SpscRing, RefusesPushWhenFullAndCountsIt) {
  SpscRing<std::uint64_t, 4> ring;
  for (std::uint64_t i = 0; i < 4; ++i) ASSERT_TRUE(ring.try_push(i));
  EXPECT_FALSE(ring.try_push(99));
  EXPECT_FALSE(ring.try_push(100));
  EXPECT_EQ(ring.push_failures(), 2U);
  EXPECT_EQ(ring.pushed(), 4U);
  std::uint64_t out = 0;
  ASSERT_TRUE(ring.try_pop(out));
  EXPECT_EQ(out, 0U);
  EXPECT_TRUE(ring.try_push(4));  // one slot freed, one push accepted
  EXPECT_FALSE(ring.try_push(5));
}

TEST(SpscRing, PopOnEmptyReturnsNothing) {
  SpscRing<int, 2> ring;
  int out = 7;
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_EQ(out, 7);
  EXPECT_FALSE(ring.try_pop().has_value());
  EXPECT_EQ(ring.front(), nullptr);
}

TEST(SpscRing, UsesEveryOneOfANonPowerOfTwoCapacityAcrossWraps) {
  SpscRing<int, 5> ring;
  static_assert(SpscRing<int, 5>::capacity() == 5);
  int next_in = 0;
  int next_out = 0;
  for (int round = 0; round < 100; ++round) {
    while (ring.try_push(next_in)) ++next_in;
    EXPECT_EQ(ring.size_approx(), 5U);
    const int take = 1 + round % 5;
    for (int i = 0; i < take; ++i) {
      auto value = ring.try_pop();
      ASSERT_TRUE(value.has_value());
      EXPECT_EQ(*value, next_out++);
    }
  }
}

TEST(SpscRing, FrontGivesTheOldestInPlaceUntilPop) {
  SpscRing<int, 4> ring;
  ASSERT_TRUE(ring.try_push(11));
  ASSERT_TRUE(ring.try_push(22));
  int* front = ring.front();
  ASSERT_NE(front, nullptr);
  EXPECT_EQ(*front, 11);
  EXPECT_EQ(ring.front(), front);  // not consumed until pop()
  ring.pop();
  ASSERT_NE(ring.front(), nullptr);
  EXPECT_EQ(*ring.front(), 22);
}

TEST(SpscRing, IndicesLiveOnSeparateCacheLines) {
  // The layout claim of the header: the object is line-aligned and spans at least three lines
  // (producer indices, consumer indices, slots).
  static_assert(alignof(SpscRing<std::uint64_t, 1>) == kCacheLineBytes);
  static_assert(sizeof(SpscRing<std::uint64_t, 1>) >= 3 * kCacheLineBytes);
}

// Two threads, a counter sequence through a small ring (so it is full and empty often): every value
// arrives exactly once and in order; the sums agree.
TEST(SpscRing, TwoThreadsDeliverEveryValueOnceInOrder) {
  constexpr std::uint64_t kCount = 200'000;
  static SpscRing<std::uint64_t, 64> ring;
  std::uint64_t producer_sum = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kCount; ++i) {
      while (!ring.try_push(i * 2654435761ULL)) std::this_thread::yield();
      producer_sum += i * 2654435761ULL;
    }
  });
  std::uint64_t consumer_sum = 0;
  std::uint64_t expected_index = 1;
  bool in_order = true;
  while (expected_index <= kCount) {
    std::uint64_t value = 0;
    if (!ring.try_pop(value)) {
      std::this_thread::yield();
      continue;
    }
    in_order = in_order && value == expected_index * 2654435761ULL;
    consumer_sum += value;
    ++expected_index;
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(consumer_sum, producer_sum);
  EXPECT_TRUE(ring.empty_approx());
}

}  // namespace
}  // namespace ballast::rt
