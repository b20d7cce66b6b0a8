#include "fc/realtime_check.hpp"

#include <linux/capability.h>
#include <sys/resource.h>

#include "rt/realtime.hpp"

namespace ballast::fc {

RealtimeFacts read_realtime_facts() {
  RealtimeFacts facts;
  rlimit limit{};
  if (getrlimit(RLIMIT_RTPRIO, &limit) == 0) {
    facts.rtprio_limit = limit.rlim_cur == RLIM_INFINITY ? 99 : static_cast<std::uint64_t>(limit.rlim_cur);
  }
  if (getrlimit(RLIMIT_MEMLOCK, &limit) == 0) {
    facts.memlock_unlimited = limit.rlim_cur == RLIM_INFINITY;
    facts.memlock_limit_bytes = facts.memlock_unlimited ? 0 : static_cast<std::uint64_t>(limit.rlim_cur);
  }
  facts.cap_sys_nice = rt::has_effective_capability(CAP_SYS_NICE);
  facts.cap_ipc_lock = rt::has_effective_capability(CAP_IPC_LOCK);
  return facts;
}

std::vector<std::string> missing_realtime(const RealtimeFacts& facts, int max_priority, bool lock_memory) {
  std::vector<std::string> missing;
  // sched_setscheduler(2): an unprivileged thread may take SCHED_FIFO up to RLIMIT_RTPRIO.
  if (!facts.cap_sys_nice && facts.rtprio_limit < static_cast<std::uint64_t>(max_priority)) {
    missing.push_back("SCHED_FIFO priority " + std::to_string(max_priority) + ": RLIMIT_RTPRIO is " +
                      std::to_string(facts.rtprio_limit) +
                      " and CAP_SYS_NICE is not held; grant with LimitRTPRIO=95 in the systemd unit (the packaged "
                      "ballast-fc.service does), `ulimit -r 95` in the starting shell, or "
                      "`setcap cap_sys_nice,cap_ipc_lock+ep /usr/bin/ballast-fc`");
  }
  // mlockall(2) with MCL_FUTURE: every later allocation must fit RLIMIT_MEMLOCK unless CAP_IPC_LOCK.
  if (lock_memory && !facts.cap_ipc_lock && !facts.memlock_unlimited) {
    missing.push_back("mlockall: RLIMIT_MEMLOCK is " + std::to_string(facts.memlock_limit_bytes / 1024) +
                      " KiB and CAP_IPC_LOCK is not held; grant with LimitMEMLOCK=infinity in the systemd unit (the "
                      "packaged ballast-fc.service does), `ulimit -l unlimited`, or "
                      "`setcap cap_sys_nice,cap_ipc_lock+ep /usr/bin/ballast-fc`");
  }
  return missing;
}

}  // namespace ballast::fc
