#pragma once
// The flight program's up-front real-time check (DESIGN §3: in flight mode, missing real-time
// permissions are an error, not a silent fallback). It runs before any device is opened, so an operator
// learns what is missing at once, and it names the grant for each item. rt::Executive::start() checks
// again by doing the operations (the kernel has the last word, e.g. an RT cgroup budget of 0); this one
// reads the limits and capabilities that decide them.
#include <cstdint>
#include <string>
#include <vector>

namespace ballast::fc {

/// What decides whether SCHED_FIFO and mlockall will be granted (getrlimit, capget).
struct RealtimeFacts {
  std::uint64_t rtprio_limit = 0;  ///< RLIMIT_RTPRIO soft limit (highest SCHED_FIFO priority allowed)
  bool memlock_unlimited = false;  ///< RLIMIT_MEMLOCK soft limit is RLIM_INFINITY
  std::uint64_t memlock_limit_bytes = 0;
  bool cap_sys_nice = false;  ///< CAP_SYS_NICE in the effective set: any priority, any affinity
  bool cap_ipc_lock = false;  ///< CAP_IPC_LOCK in the effective set: mlockall without a limit
};

/// This process's facts.
RealtimeFacts read_realtime_facts();

/// What is missing to run `max_priority` SCHED_FIFO threads and (when `lock_memory`) mlockall; one line
/// per item naming the limit, its value, and the ways to grant it. Empty when everything is granted.
std::vector<std::string> missing_realtime(const RealtimeFacts& facts, int max_priority, bool lock_memory);

}  // namespace ballast::fc
