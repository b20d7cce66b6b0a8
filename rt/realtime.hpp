#pragma once
// Real-time set-up of the process and of each rate-group thread (DESIGN §3): memory locked
// (mlockall), stacks pre-faulted, SCHED_FIFO priorities, CPU affinity to the core class.
//
// Each function does the operation itself (no guessing from uid) and, when the kernel refuses, returns
// an Error that names what is missing and the ways to grant it: `ulimit -r` / `ulimit -l`, file
// capabilities (setcap), and systemd's LimitRTPRIO= / LimitMEMLOCK= / AmbientCapabilities=. The
// Executive turns these into a start-up error in flight mode and into a single notice in development
// mode. Set-up code: these allocate on failure only and must not be called on a real-time path
// (prefault_stack excepted, which is what a thread calls first).
#include <cstddef>
#include <span>
#include <string>
#include <string_view>

#include "rt/expected.hpp"

namespace ballast::rt {

/// flight: every real-time permission is required; development: run without, say so once.
enum class RealtimeMode { flight, development };

/// Where the one development-mode notice (and nothing else) goes; the default writes a line to stderr.
using NoticeSink = void (*)(std::string_view line);
void write_notice_to_stderr(std::string_view line) noexcept;

/// mlockall(MCL_CURRENT | MCL_FUTURE): every page now and later stays resident (no page-fault latency).
[[nodiscard]] Status lock_memory();

/// Gives the calling thread SCHED_FIFO at `priority` (1..99).
[[nodiscard]] Status set_fifo_priority(int priority);

/// Restricts the calling thread to `cpus` (pthread_setaffinity_np). An empty list leaves it alone.
[[nodiscard]] Status pin_current_thread(std::span<const int> cpus);

/// Touches `bytes` of the calling thread's stack below the current frame, so (with memory locked) the
/// pages a task will use are resident before the first cycle. Clamped to what the stack has left below
/// this frame minus 64 KiB; returns the bytes actually touched.
std::size_t prefault_stack(std::size_t bytes) noexcept;

/// Whether the calling thread has capability `capability` (CAP_* from <linux/capability.h>) in its
/// effective set, read with the capget system call.
[[nodiscard]] bool has_effective_capability(int capability) noexcept;

}  // namespace ballast::rt
