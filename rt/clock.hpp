#pragma once
// Time for the executive: int64 nanoseconds (the same representation as core's ballast::TimeNs, which
// rt/ may not include — the two aliases name the same type, so values pass between them unchanged).
//
// Two clocks share one interface so a task never knows which harness it runs in (DESIGN §2 "One stack,
// three harnesses"):
//  - MonotonicClock: CLOCK_MONOTONIC, what the flight program and the HIL rig run on;
//  - VirtualClock: advanced by the lockstep executive tick by tick (see executive.hpp), so a simulated
//    mission runs faster than real time and reproducibly.
#include <atomic>
#include <cstdint>
#include <ctime>

namespace ballast::rt {

using TimeNs = std::int64_t;  ///< a point in time or a duration, in nanoseconds

inline constexpr TimeNs kNsPerUs = 1'000;
inline constexpr TimeNs kNsPerMs = 1'000'000;
inline constexpr TimeNs kNsPerS = 1'000'000'000;

/// CLOCK_MONOTONIC now, in nanoseconds. Through the vDSO: no system call, no allocation (≈ 20–50 ns).
inline TimeNs monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + static_cast<TimeNs>(ts.tv_nsec);
}

inline timespec to_timespec(TimeNs t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  return ts;
}

/// What tasks read the time from. now() is callable from any thread, never blocks, never allocates.
class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual TimeNs now() const noexcept = 0;
};

class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] TimeNs now() const noexcept override { return monotonic_now_ns(); }
};

/// Simulated time. One writer advances it (under a lockstep Executive that writer is the executive:
/// harnesses call Executive::advance_to, not VirtualClock::advance_to); any thread may read it.
class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(TimeNs start_ns = 0) noexcept : now_ns_(start_ns) {}
  [[nodiscard]] TimeNs now() const noexcept override { return now_ns_.load(std::memory_order_acquire); }
  /// Moves time forward to t_ns. Returns false (and leaves the clock alone) if t_ns is in the past:
  /// virtual time never runs backwards.
  bool advance_to(TimeNs t_ns) noexcept {
    if (t_ns < now_ns_.load(std::memory_order_relaxed)) return false;
    now_ns_.store(t_ns, std::memory_order_release);
    return true;
  }

 private:
  std::atomic<TimeNs> now_ns_;
};

}  // namespace ballast::rt
