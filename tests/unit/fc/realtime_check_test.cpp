// The up-front real-time check: what is missing is named with its limit and the ways to grant it.
#include "fc/realtime_check.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace ballast::fc {
namespace {

using ::testing::HasSubstr;

TEST(RealtimeCheck, NothingMissingWithTheSystemdUnitsLimits) {
  RealtimeFacts f;
  f.rtprio_limit = 95;         // LimitRTPRIO=95
  f.memlock_unlimited = true;  // LimitMEMLOCK=infinity
  EXPECT_TRUE(missing_realtime(f, 91, true).empty());
}

TEST(RealtimeCheck, CapabilitiesStandInForTheLimits) {
  RealtimeFacts f;
  f.cap_sys_nice = true;
  f.cap_ipc_lock = true;
  f.memlock_limit_bytes = 8 << 20;
  EXPECT_TRUE(missing_realtime(f, 99, true).empty());
}

TEST(RealtimeCheck, NamesAnRtprioLimitBelowTheHighestPriorityAndHowToGrantIt) {
  RealtimeFacts f;
  f.rtprio_limit = 50;
  f.memlock_unlimited = true;
  const auto missing = missing_realtime(f, 91, true);
  ASSERT_EQ(missing.size(), 1U);
  EXPECT_THAT(missing[0], HasSubstr("SCHED_FIFO priority 91: RLIMIT_RTPRIO is 50"));
  EXPECT_THAT(missing[0], HasSubstr("LimitRTPRIO=95"));
  EXPECT_THAT(missing[0], HasSubstr("ulimit -r"));
  EXPECT_THAT(missing[0], HasSubstr("setcap"));
}

TEST(RealtimeCheck, NamesALimitedMemlockOnlyWhenMemoryIsToBeLocked) {
  RealtimeFacts f;
  f.rtprio_limit = 99;
  f.memlock_limit_bytes = 8 << 20;
  const auto missing = missing_realtime(f, 10, true);
  ASSERT_EQ(missing.size(), 1U);
  EXPECT_THAT(missing[0], HasSubstr("mlockall: RLIMIT_MEMLOCK is 8192 KiB"));
  EXPECT_THAT(missing[0], HasSubstr("LimitMEMLOCK=infinity"));
  EXPECT_TRUE(missing_realtime(f, 10, false).empty());
}

TEST(RealtimeCheck, ReadsThisProcessWithoutFailing) {
  const RealtimeFacts f = read_realtime_facts();
  // Whatever this machine grants, the verdict agrees with the facts it was given.
  const bool fifo_ok = f.cap_sys_nice || f.rtprio_limit >= 10;
  const bool lock_ok = f.cap_ipc_lock || f.memlock_unlimited;
  EXPECT_EQ(missing_realtime(f, 10, true).size(),
            static_cast<std::size_t>(!fifo_ok) + static_cast<std::size_t>(!lock_ok));
}

}  // namespace
}  // namespace ballast::fc
