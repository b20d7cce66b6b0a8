#include <string>

#include <pthread.h>

#include <gtest/gtest.h>

#include "rt/realtime.hpp"

namespace ballast::rt {
namespace {

struct PrefaultResult {
  std::size_t requested = 0;
  std::size_t touched = 0;
};

void* prefault_on_this_thread(void* arg) {
  auto* result = static_cast<PrefaultResult*>(arg);
  result->touched = prefault_stack(result->requested);
  return nullptr;
}

std::size_t prefault_on_thread_with_stack(std::size_t stack_bytes, std::size_t requested) {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setstacksize(&attr, stack_bytes);
  PrefaultResult result{requested, 0};
  pthread_t thread;
  EXPECT_EQ(pthread_create(&thread, &attr, &prefault_on_this_thread, &result), 0);
  pthread_join(thread, nullptr);
  pthread_attr_destroy(&attr);
  return result.touched;
}

TEST(RealtimeSetup, PrefaultsTheRequestedStackWhenItFits) {
  EXPECT_EQ(prefault_on_thread_with_stack(8 * 1024 * 1024, 256 * 1024), 256U * 1024U);
}

TEST(RealtimeSetup, PrefaultIsClampedToTheStackThatIsLeft) {
  // Asking for far more than the thread has would run off the stack's end; it is clamped instead.
  const std::size_t touched = prefault_on_thread_with_stack(1024 * 1024, 64 * 1024 * 1024);
  EXPECT_GT(touched, 0U);
  EXPECT_LT(touched, 8U * 1024U * 1024U);
}

TEST(RealtimeSetup, RejectsPrioritiesOutsideTheFifoRange) {
  for (int priority : {0, 100, -5}) {
    const Status status = set_fifo_priority(priority);
    ASSERT_FALSE(status.ok());
    EXPECT_NE(status.error().message.find("outside 1..99"), std::string::npos) << status.error().message;
  }
}

TEST(RealtimeSetup, RejectsPinningToACpuThatDoesNotExist) {
  const int cpus[] = {-1};
  const Status negative = pin_current_thread(cpus);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().message.find("CPU -1"), std::string::npos) << negative.error().message;
  const int absent[] = {CPU_SETSIZE - 1};
  const Status offline = pin_current_thread(absent);
  ASSERT_FALSE(offline.ok());
  EXPECT_NE(offline.error().message.find("offline or outside"), std::string::npos) << offline.error().message;
  EXPECT_TRUE(pin_current_thread({}).ok());  // no list: left alone
}

}  // namespace
}  // namespace ballast::rt
