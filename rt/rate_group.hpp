#pragma once
// Rate groups: the task table's rows grouped by (period, core class, priority), each group one thread
// in real-time mode and one slot in the lockstep tick order. See executive.hpp for the whole picture.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "rt/clock.hpp"
#include "rt/expected.hpp"
#include "rt/task.hpp"
#include "rt/task_stats.hpp"

namespace ballast::rt {

/// A validated group: which table rows it runs (in table order), how often, where, at what priority.
struct RateGroupPlan {
  std::uint32_t divisor = 1;  ///< runs on base ticks n with n % divisor == 0
  TimeNs period_ns = 0;       ///< divisor · base period
  CoreClass core_class = CoreClass::any;
  int priority = 1;
  std::uint32_t max_periods = 1;
  std::vector<std::size_t> tasks;  ///< indices into the table, ascending
};

/// Checks the table and groups it. Errors name the offending row: an empty or duplicate name, a rate
/// that does not divide the base tick, a budget ≤ 0, a priority outside 1..99, max_periods 0.
/// Groups come out ordered by their first row.
[[nodiscard]] Expected<std::vector<RateGroupPlan>> plan_rate_groups(std::span<const TaskSpec> table,
                                                                    TimeNs base_period_ns);

/// The run-time state of one task: the table row's reference, its budget and its statistics.
struct TaskSlot {
  explicit TaskSlot(const TaskSpec& spec) : name(spec.name), task(spec.task), budget_ns(spec.budget_us * kNsPerUs) {}
  std::string name;
  TaskRef task;
  TimeNs budget_ns;
  TaskStats stats;
};

/// Runs the cycles of one group. Not thread-safe by itself: one thread (the group's own, or the lockstep
/// harness's) calls the run_* functions; stats() may be read from anywhere.
class RateGroup {
 public:
  RateGroup(RateGroupPlan plan, std::span<TaskSlot* const> slots)
      : plan_(std::move(plan)), slots_(slots.begin(), slots.end()) {}

  /// Real-time cycle released at `release_ns` (CLOCK_MONOTONIC): runs every task in order, records
  /// jitter/execution/overrun/slip, and returns the next release time. A cycle that ends after later
  /// releases skips them (keeping the phase, so there is no drift) and counts them; it is a slip when
  /// it ends past release + max_periods · period. Allocation-free.
  TimeNs run_real_time_cycle(TimeNs release_ns) noexcept;

  /// Lockstep cycle at virtual time `release_ns`: the same task calls in the same order; jitter,
  /// overruns and slips are 0 by construction (virtual time does not move while a task runs), execution
  /// times are measured on the host. Allocation-free.
  void run_lockstep_cycle(TimeNs release_ns) noexcept;

  [[nodiscard]] const RateGroupPlan& plan() const noexcept { return plan_; }
  [[nodiscard]] GroupStatsSnapshot stats() const noexcept { return stats_.snapshot(); }

 private:
  RateGroupPlan plan_;
  std::vector<TaskSlot*> slots_;
  GroupStats stats_;
};

}  // namespace ballast::rt
