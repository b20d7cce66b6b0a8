#pragma once
// Allocation guard for tests (DESIGN §2 "Pre-allocated"): every test binary links a replacement of the
// global operator new/delete (alloc_counter.cpp) that counts heap allocations made by any thread.
// A test opens a window after start-up, runs the tasks for many cycles, and asserts zero:
//
//   ballast::test::AllocationWindow window;
//   for (int i = 0; i < 1000; ++i) task.run_once();
//   EXPECT_EQ(window.allocations(), 0U);
//
// malloc/calloc called directly by C libraries are not counted; operator new covers all C++ containers.
#include <cstdint>

namespace ballast::test {

/// Heap allocations through operator new since the process started (all threads).
std::uint64_t total_allocations();
/// Bytes requested through operator new since the process started (all threads).
std::uint64_t total_allocated_bytes();

class AllocationWindow {
 public:
  AllocationWindow() : start_count_(total_allocations()), start_bytes_(total_allocated_bytes()) {}
  [[nodiscard]] std::uint64_t allocations() const { return total_allocations() - start_count_; }
  [[nodiscard]] std::uint64_t bytes() const { return total_allocated_bytes() - start_bytes_; }

 private:
  std::uint64_t start_count_;
  std::uint64_t start_bytes_;
};

}  // namespace ballast::test
