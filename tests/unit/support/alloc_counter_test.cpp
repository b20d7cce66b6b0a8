#include "support/alloc_counter.hpp"

#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace ballast::test {
namespace {

TEST(AllocationWindow, CountsAllocationsInTheWindow) {
  AllocationWindow window;
  auto v = std::make_unique<std::vector<int>>(100);
  EXPECT_GE(window.allocations(), 2U);  // the vector object and its buffer
  EXPECT_GE(window.bytes(), 400U);
}

TEST(AllocationWindow, CountsAllocationsOnOtherThreads) {
  std::thread worker;
  AllocationWindow window;
  worker = std::thread([] { auto p = std::make_unique<int>(1); });
  worker.join();
  EXPECT_GE(window.allocations(), 1U);
}

TEST(AllocationWindow, ReportsZeroForAllocationFreeCode) {
  std::vector<int> buffer(64);
  AllocationWindow window;
  for (int i = 0; i < 1000; ++i) buffer[static_cast<std::size_t>(i % 64)] += i;
  EXPECT_EQ(window.allocations(), 0U);
}

}  // namespace
}  // namespace ballast::test
