#include "rt/pool.hpp"

#include <array>
#include <cstdint>
#include <numeric>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/spsc_ring.hpp"

namespace ballast::rt {
namespace {

struct Scan {
  std::uint64_t frame = 0;
  std::vector<std::uint32_t> range_mm;  // sized once in prepare_each, like LidarScan::reset
};

TEST(Pool, HandsOutEverySlotOnceThenCountsExhaustion) {
  Pool<Scan, 4> pool;
  std::set<std::uint32_t> seen;
  for (int i = 0; i < 4; ++i) {
    auto handle = pool.acquire();
    ASSERT_TRUE(handle.has_value());
    EXPECT_TRUE(seen.insert(handle->index).second) << "slot handed out twice";
  }
  EXPECT_EQ(pool.in_use(), 4U);
  EXPECT_FALSE(pool.acquire().has_value());
  EXPECT_FALSE(pool.acquire().has_value());
  EXPECT_EQ(pool.exhausted_count(), 2U);
}

TEST(Pool, ReleasedSlotCanBeAcquiredAgain) {
  Pool<Scan, 2> pool;
  auto a = pool.acquire();
  auto b = pool.acquire();
  ASSERT_TRUE(a && b);
  EXPECT_FALSE(pool.acquire().has_value());
  EXPECT_TRUE(pool.release(*a));
  auto c = pool.acquire();
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->index, a->index);
  EXPECT_EQ(pool.in_use(), 2U);
}

TEST(Pool, RefusesDoubleReleaseAndForgedHandles) {
  Pool<Scan, 2> pool;
  auto a = pool.acquire();
  ASSERT_TRUE(a.has_value());
  EXPECT_TRUE(pool.release(*a));
  EXPECT_FALSE(pool.release(*a));             // already free
  EXPECT_FALSE(pool.release(PoolHandle{}));   // invalid
  EXPECT_FALSE(pool.release(PoolHandle{7}));  // out of range
  EXPECT_EQ(pool.bad_releases(), 3U);
  EXPECT_EQ(pool.in_use(), 0U);
  // The refused releases did not corrupt the free list: both slots are still there, once each.
  auto x = pool.acquire();
  auto y = pool.acquire();
  ASSERT_TRUE(x && y);
  EXPECT_NE(x->index, y->index);
  EXPECT_FALSE(pool.acquire().has_value());
}

TEST(Pool, PrepareEachSizesEverySlot) {
  Pool<Scan, 3> pool;
  pool.prepare_each([](Scan& s) { s.range_mm.resize(1024); });
  for (int i = 0; i < 3; ++i) {
    auto h = pool.acquire();
    ASSERT_TRUE(h.has_value());
    EXPECT_EQ(pool[*h].range_mm.size(), 1024U);
  }
}

// The driver→mapping pattern: the producer acquires a scan, fills it, passes the handle through a ring;
// the consumer checks the contents and releases the slot from its own thread. Every scan that was not
// dropped arrives intact; drops happen only on exhaustion and are counted.
TEST(Pool, HandlesThroughARingBetweenTwoThreadsKeepContentsIntact) {
  constexpr std::uint64_t kFrames = 20'000;
  constexpr std::size_t kRanges = 256;
  static Pool<Scan, 4> pool;
  static SpscRing<PoolHandle, 8> ring;
  pool.prepare_each([](Scan& s) { s.range_mm.assign(kRanges, 0); });

  std::uint64_t produced = 0;
  std::uint64_t dropped = 0;
  std::thread producer([&] {
    for (std::uint64_t frame = 1; frame <= kFrames; ++frame) {
      auto handle = pool.acquire();
      if (!handle) {
        ++dropped;
        std::this_thread::yield();
        continue;
      }
      Scan& scan = pool[*handle];
      scan.frame = frame;
      for (std::size_t i = 0; i < kRanges; ++i) scan.range_mm[i] = static_cast<std::uint32_t>(frame * 31 + i);
      while (!ring.try_push(*handle)) std::this_thread::yield();
      ++produced;
    }
    while (!ring.try_push(PoolHandle{})) std::this_thread::yield();  // end marker
  });

  std::uint64_t received = 0;
  std::uint64_t corrupt = 0;
  std::uint64_t last_frame = 0;
  for (;;) {
    PoolHandle handle;
    if (!ring.try_pop(handle)) {
      std::this_thread::yield();
      continue;
    }
    if (!handle.valid()) break;
    const Scan& scan = pool[handle];
    bool intact = scan.frame > last_frame;
    for (std::size_t i = 0; i < kRanges; ++i)
      intact = intact && scan.range_mm[i] == static_cast<std::uint32_t>(scan.frame * 31 + i);
    if (!intact) ++corrupt;
    last_frame = scan.frame;
    ++received;
    EXPECT_TRUE(pool.release(handle));
  }
  producer.join();
  EXPECT_EQ(corrupt, 0U);
  EXPECT_EQ(received, produced);
  EXPECT_EQ(produced + dropped, kFrames);
  EXPECT_EQ(pool.exhausted_count(), dropped);
  EXPECT_EQ(pool.in_use(), 0U);
  EXPECT_EQ(pool.bad_releases(), 0U);
}

}  // namespace
}  // namespace ballast::rt
