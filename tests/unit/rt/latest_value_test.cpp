#include "rt/latest_value.hpp"

#include <atomic>
#include <cstdint>
#include <thread>

#include <gtest/gtest.h>

namespace ballast::rt {
namespace {

struct State {
  std::uint64_t sequence = 0;
  double x_m = 0.0;
  double y_m = 0.0;
  std::uint64_t check = 0;  // ~sequence: a torn read breaks the pair
  std::uint8_t mode = 0;    // an odd size, so the last word is partly padding
};

TEST(LatestValue, ReadsDefaultAndVersionZeroBeforeAnyPublish) {
  LatestValue<State> slot;
  State out{};
  out.sequence = 5;
  EXPECT_EQ(slot.read(out), 0U);
  EXPECT_EQ(out.sequence, 0U);
  EXPECT_EQ(slot.version(), 0U);
}

TEST(LatestValue, ReaderSeesTheLastPublishedValue) {
  LatestValue<State> slot;
  slot.publish(State{1, 1.5, 2.5, ~1ULL, 3});
  slot.publish(State{2, 4.0, 8.0, ~2ULL, 4});
  State out{};
  EXPECT_EQ(slot.read(out), 2U);
  EXPECT_EQ(out.sequence, 2U);
  EXPECT_DOUBLE_EQ(out.x_m, 4.0);
  EXPECT_DOUBLE_EQ(out.y_m, 8.0);
  EXPECT_EQ(out.mode, 4);
  State again{};
  EXPECT_TRUE(slot.try_read(again));
  EXPECT_EQ(again.sequence, 2U);
}

// A writer publishing as fast as it can and a reader reading as fast as it can: every read is a value
// that was published as a whole (never a mix of two), and versions never go backwards.
TEST(LatestValue, ConcurrentReadsAreNeverTorn) {
  constexpr std::uint64_t kWrites = 200'000;
  LatestValue<State> slot;
  std::atomic<bool> done{false};
  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kWrites; ++i) {
      slot.publish(State{i, static_cast<double>(i), -static_cast<double>(i), ~i, static_cast<std::uint8_t>(i)});
    }
    done.store(true, std::memory_order_release);
  });
  std::uint64_t reads = 0;
  std::uint64_t torn = 0;
  std::uint64_t last_version = 0;
  bool monotonic = true;
  while (!done.load(std::memory_order_acquire) || reads == 0) {
    State s{};
    const std::uint64_t version = slot.read(s);
    ++reads;
    monotonic = monotonic && version >= last_version;
    last_version = version;
    if (version == 0) continue;
    if (s.check != ~s.sequence || s.x_m != static_cast<double>(s.sequence) ||
        s.y_m != -static_cast<double>(s.sequence) || s.mode != static_cast<std::uint8_t>(s.sequence) ||
        s.sequence != version) {
      ++torn;
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_TRUE(monotonic);
  EXPECT_GT(reads, 0U);
  State final_state{};
  EXPECT_EQ(slot.read(final_state), kWrites);
  EXPECT_EQ(final_state.sequence, kWrites);
}

}  // namespace
}  // namespace ballast::rt
