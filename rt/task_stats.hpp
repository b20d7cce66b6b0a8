#pragma once
// Per-task and per-group timing statistics (F Prime rate-group slips and max cycle time, PX4 perf
// counters, ArduPilot's per-task overrun/slip counts): always on, written by the thread that runs the
// task, read by any thread (telemetry, health, a test) without locks.
//
// Cost per run: two clock reads (taken by the executive) and one record() — a dozen release stores
// under a sequence counter (the fence-free seqlock of latest_value.hpp), no division, no allocation. A
// reader's snapshot() retries only while a record() is in flight, so it always returns a consistent set
// (runs, totals and histogram agree).
//
// Definitions:
//  - execution time: CLOCK_MONOTONIC from just before run() to just after it returns (host time, in
//    both modes);
//  - start jitter: how late the task started after its cycle's scheduled release time (wake-up latency
//    plus the tasks before it in its group); 0 by construction in lockstep;
//  - overrun: a run whose execution time exceeded the task's budget_us (real-time mode only);
//  - slip: a run during which the cycle's deadline (release + max_periods · period) passed, i.e. the
//    group missed at least one whole period because of this task (real-time mode only).
#include <array>
#include <atomic>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "rt/clock.hpp"

namespace ballast::rt {

/// Start-jitter histogram: bucket 0 holds [0, 1) µs, bucket k ≥ 1 holds [2^(k−1), 2^k) µs, the last
/// bucket everything from 2^(kJitterBuckets−2) µs (≈ 1.05 s) up.
inline constexpr std::size_t kJitterBuckets = 22;

[[nodiscard]] constexpr std::size_t jitter_bucket(TimeNs jitter_ns) noexcept {
  if (jitter_ns < kNsPerUs) return 0;
  const auto us = static_cast<std::uint64_t>(jitter_ns / kNsPerUs);
  const auto bucket = static_cast<std::size_t>(std::bit_width(us));  // us in [2^(b-1), 2^b)
  return bucket < kJitterBuckets ? bucket : kJitterBuckets - 1;
}
/// Exclusive upper bound of a bucket in µs (the last bucket is unbounded: max of int64).
[[nodiscard]] constexpr std::int64_t jitter_bucket_upper_us(std::size_t bucket) noexcept {
  if (bucket + 1 >= kJitterBuckets) return std::numeric_limits<std::int64_t>::max();
  return std::int64_t{1} << bucket;
}

struct TaskStatsSnapshot {
  std::uint64_t runs = 0;
  TimeNs exec_min_ns = 0;  ///< 0 before the first run
  TimeNs exec_max_ns = 0;
  TimeNs exec_total_ns = 0;
  TimeNs jitter_max_ns = 0;
  std::uint64_t overruns = 0;
  std::uint64_t slips = 0;
  std::array<std::uint64_t, kJitterBuckets> jitter_histogram{};

  [[nodiscard]] TimeNs exec_mean_ns() const noexcept {
    return runs == 0 ? 0 : exec_total_ns / static_cast<TimeNs>(runs);
  }
  /// Upper bound (µs, bucket resolution) below which `fraction` of the start jitters fall; 0 if no runs.
  [[nodiscard]] std::int64_t jitter_quantile_upper_us(double fraction) const noexcept {
    if (runs == 0) return 0;
    const auto wanted = static_cast<std::uint64_t>(fraction * static_cast<double>(runs) + 0.5);
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kJitterBuckets; ++b) {
      seen += jitter_histogram[b];
      if (seen >= wanted && seen > 0) return jitter_bucket_upper_us(b);
    }
    return jitter_bucket_upper_us(kJitterBuckets - 1);
  }
};

/// Written by one thread (the one running the task), read by any.
class TaskStats {
 public:
  void record(TimeNs exec_ns, TimeNs jitter_ns, bool overrun, bool slip) noexcept {
    if (jitter_ns < 0) jitter_ns = 0;
    const std::uint32_t seq = sequence_.load(std::memory_order_relaxed);
    sequence_.store(seq + 1, std::memory_order_relaxed);
    bump(runs_, 1);
    bump(exec_total_ns_, exec_ns);
    if (exec_ns < exec_min_ns_.load(std::memory_order_relaxed)) exec_min_ns_.store(exec_ns, std::memory_order_release);
    if (exec_ns > exec_max_ns_.load(std::memory_order_relaxed)) exec_max_ns_.store(exec_ns, std::memory_order_release);
    if (jitter_ns > jitter_max_ns_.load(std::memory_order_relaxed)) {
      jitter_max_ns_.store(jitter_ns, std::memory_order_release);
    }
    bump(histogram_[jitter_bucket(jitter_ns)], 1);
    if (overrun) bump(overruns_, 1);
    if (slip) bump(slips_, 1);
    sequence_.store(seq + 2, std::memory_order_release);
  }

  [[nodiscard]] TaskStatsSnapshot snapshot() const noexcept {
    TaskStatsSnapshot s;
    for (;;) {
      const std::uint32_t before = sequence_.load(std::memory_order_acquire);
      if ((before & 1U) == 0) {
        s.runs = runs_.load(std::memory_order_acquire);
        s.exec_total_ns = exec_total_ns_.load(std::memory_order_acquire);
        s.exec_min_ns = s.runs == 0 ? 0 : exec_min_ns_.load(std::memory_order_acquire);
        s.exec_max_ns = exec_max_ns_.load(std::memory_order_acquire);
        s.jitter_max_ns = jitter_max_ns_.load(std::memory_order_acquire);
        s.overruns = overruns_.load(std::memory_order_acquire);
        s.slips = slips_.load(std::memory_order_acquire);
        for (std::size_t b = 0; b < kJitterBuckets; ++b)
          s.jitter_histogram[b] = histogram_[b].load(std::memory_order_acquire);
        if (sequence_.load(std::memory_order_relaxed) == before) return s;
      }
    }
  }

 private:
  template <class V>
  static void bump(std::atomic<V>& counter, std::type_identity_t<V> by) noexcept {
    // Single writer: a load and a store, not a locked read-modify-write.
    counter.store(counter.load(std::memory_order_relaxed) + by, std::memory_order_release);
  }

  std::atomic<std::uint32_t> sequence_{0};
  std::atomic<std::uint64_t> runs_{0};
  std::atomic<TimeNs> exec_total_ns_{0};
  std::atomic<TimeNs> exec_min_ns_{std::numeric_limits<TimeNs>::max()};
  std::atomic<TimeNs> exec_max_ns_{0};
  std::atomic<TimeNs> jitter_max_ns_{0};
  std::atomic<std::uint64_t> overruns_{0};
  std::atomic<std::uint64_t> slips_{0};
  std::array<std::atomic<std::uint64_t>, kJitterBuckets> histogram_{};
};

struct GroupStatsSnapshot {
  std::uint64_t cycles = 0;            ///< cycles run
  std::uint64_t slips = 0;             ///< cycles that ended past their deadline (missed ≥ 1 whole period)
  std::uint64_t skipped_releases = 0;  ///< releases not run because the group was still busy (slips and
                                       ///< the periods a long task is allowed to span)
  TimeNs cycle_max_ns = 0;             ///< worst release-to-end time of a cycle (F Prime's max time)
};

/// Written by the group's thread, read by any.
class GroupStats {
 public:
  void record_cycle(TimeNs cycle_ns, bool slip, std::uint64_t skipped_releases) noexcept {
    const std::uint32_t seq = sequence_.load(std::memory_order_relaxed);
    sequence_.store(seq + 1, std::memory_order_relaxed);
    cycles_.store(cycles_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    if (slip) slips_.store(slips_.load(std::memory_order_relaxed) + 1, std::memory_order_release);
    skipped_.store(skipped_.load(std::memory_order_relaxed) + skipped_releases, std::memory_order_release);
    if (cycle_ns > cycle_max_ns_.load(std::memory_order_relaxed))
      cycle_max_ns_.store(cycle_ns, std::memory_order_release);
    sequence_.store(seq + 2, std::memory_order_release);
  }
  [[nodiscard]] GroupStatsSnapshot snapshot() const noexcept {
    GroupStatsSnapshot s;
    for (;;) {
      const std::uint32_t before = sequence_.load(std::memory_order_acquire);
      if ((before & 1U) == 0) {
        s.cycles = cycles_.load(std::memory_order_acquire);
        s.slips = slips_.load(std::memory_order_acquire);
        s.skipped_releases = skipped_.load(std::memory_order_acquire);
        s.cycle_max_ns = cycle_max_ns_.load(std::memory_order_acquire);
        if (sequence_.load(std::memory_order_relaxed) == before) return s;
      }
    }
  }

 private:
  std::atomic<std::uint32_t> sequence_{0};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> slips_{0};
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<TimeNs> cycle_max_ns_{0};
};

}  // namespace ballast::rt
