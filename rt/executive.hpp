#pragma once
// The executive: runs the task table as fixed-rate groups off one base tick (DESIGN §3), in one of two
// clock modes that share the table, the task calls, their order and the statistics.
//
// ── Real-time mode (flight program, HIL rig) ───────────────────────────────────────────────────────
// start() locks memory, then starts one thread per rate group; each thread pins itself to its core
// class (CoreMap), takes its SCHED_FIFO priority, pre-faults its stack, and then loops
//     clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, next);  run the group's tasks;  next += period;
// so releases never drift. In flight mode any refused permission stops start() with an Error naming
// what is missing and how to grant it; in development mode start() carries on without it and reports
// once, through config.notice, what it is running without.
//
// ── Lockstep mode (software-in-the-loop mission, simulator): the integration contract ──────────────
//     rt::VirtualClock clock;                          // shared with the simulator, which reads it
//     rt::ExecutiveConfig config;  config.clock_mode = rt::ClockMode::lockstep;  config.virtual_clock = &clock;
//     auto exec = rt::Executive::create(config, table).value();   // the same table as the flight program
//     exec->start();                                   // no threads, no real-time set-up, no notice
//     while (...) {
//       sim.step_to(t);                                // the harness produces inputs up to time t
//       exec->advance_to(t);                           // runs every base tick with tick time <= t
//     }
//  1. Base ticks are at epoch + n · base_period_ns for n = 1, 2, ... where epoch = clock.now() at
//     start(). A group of divisor d runs on the ticks with n % d == 0: in 10 virtual seconds a 100 Hz
//     task runs exactly 1000 times.
//  2. For each tick, in tick order: the virtual clock is set to the tick time, then every due group runs
//     to completion, in descending priority, ties in table order; within a group, tasks run in table
//     order. Each task's run(now) receives the tick time — the same `now` real-time mode passes (the
//     scheduled release time), never a host time.
//  3. Everything runs on the caller's thread, as fast as the tasks allow. Virtual time does not advance
//     while a task runs, so a task that "may take several periods" (planning) completes within its tick
//     and its outputs are visible to tasks of later ticks (and of lower-priority groups of the same
//     tick). Same table, same inputs, same sequence of advance_to/run_tick calls → the same task calls
//     in the same order with the same `now` → identical outputs.
//  4. After advance_to(t) returns, the clock reads t (or the last tick time, if t was earlier). The
//     executive is the only writer of the virtual clock; a harness must not advance it itself.
//  5. Statistics are the same structures as in real-time mode: runs and execution times (measured on
//     the host, for profiling; nondeterministic, so no task logic may depend on them), start jitter,
//     overruns and slips, which are 0 by construction so failsafes reading them stay deterministic.
//  6. advance_to/run_tick must be called from one thread at a time; statistics may be read from any
//     thread meanwhile. Neither call allocates.
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <pthread.h>

#include "rt/clock.hpp"
#include "rt/core_class.hpp"
#include "rt/expected.hpp"
#include "rt/rate_group.hpp"
#include "rt/realtime.hpp"
#include "rt/task.hpp"
#include "rt/task_stats.hpp"

namespace ballast::rt {

enum class ClockMode { real_time, lockstep };

struct ExecutiveConfig {
  TimeNs base_period_ns = 10 * kNsPerMs;  ///< the base tick; every task's period is a multiple of it
  ClockMode clock_mode = ClockMode::real_time;
  VirtualClock* virtual_clock = nullptr;  ///< lockstep only, required there; must outlive the executive
  RealtimeMode realtime_mode = RealtimeMode::development;  ///< real-time mode only
  CoreMap cores;            ///< from detect_core_map(); big/little groups are pinned to these
  bool lock_memory = true;  ///< mlockall at start() (real-time mode)
  std::size_t thread_stack_bytes = 512 * 1024;
  std::size_t prefault_stack_bytes = 128 * 1024;  ///< touched at thread start; < thread_stack_bytes
  NoticeSink notice = &write_notice_to_stderr;    ///< the one development-mode notice
};

/// What a rate group is, for reports and telemetry.
struct GroupInfo {
  TimeNs period_ns = 0;
  std::uint32_t divisor = 1;
  CoreClass core_class = CoreClass::any;
  int priority = 1;
  std::uint32_t max_periods = 1;
  std::span<const std::size_t> tasks;  ///< task indices (table order)
};

class Executive {
 public:
  /// Validates the table (see plan_rate_groups) and the configuration. The task objects referenced by
  /// the table must outlive the executive. Allocates everything the executive will ever need.
  [[nodiscard]] static Expected<std::unique_ptr<Executive>> create(const ExecutiveConfig& config,
                                                                   std::span<const TaskSpec> table);
  ~Executive();
  Executive(const Executive&) = delete;
  Executive& operator=(const Executive&) = delete;

  /// Real-time mode: sets up and starts the group threads (see the top of this file); returns once they
  /// run, or with the flight-mode error (then nothing is left running). Lockstep: records the epoch.
  /// Calling start() twice is an error.
  [[nodiscard]] Status start();
  /// Real-time mode: stops and joins the threads (within ~50 ms, whatever the periods). Idempotent;
  /// the destructor calls it. Lockstep: nothing to do.
  void stop();

  // ── lockstep (see the contract above) ──
  /// Runs every base tick with tick time <= t_ns, then sets the clock to t_ns. Returns the ticks run.
  std::uint64_t advance_to(TimeNs t_ns) noexcept;
  /// Runs the next base tick and returns its time.
  TimeNs run_tick() noexcept;
  /// The time of the next base tick advance_to would run.
  [[nodiscard]] TimeNs next_tick_ns() const noexcept;
  /// Base ticks run so far.
  [[nodiscard]] std::uint64_t ticks() const noexcept { return ticks_; }

  // ── both modes ──
  /// The clock tasks should read: the virtual clock in lockstep, CLOCK_MONOTONIC otherwise.
  [[nodiscard]] const Clock& clock() const noexcept;
  [[nodiscard]] ClockMode clock_mode() const noexcept { return config_.clock_mode; }
  /// Real-time mode after start(): true when every real-time request (memory lock, priorities,
  /// affinities) was granted. Always false in lockstep.
  [[nodiscard]] bool realtime_granted() const noexcept { return realtime_granted_; }
  /// What development mode is running without (empty when everything was granted).
  [[nodiscard]] const std::vector<std::string>& missing_realtime() const noexcept { return missing_; }

  [[nodiscard]] std::size_t task_count() const noexcept { return slots_.size(); }
  [[nodiscard]] std::string_view task_name(std::size_t task) const noexcept { return slots_[task]->name; }
  [[nodiscard]] std::optional<std::size_t> find_task(std::string_view name) const noexcept;
  /// Any thread, lock-free, allocation-free.
  [[nodiscard]] TaskStatsSnapshot task_stats(std::size_t task) const noexcept { return slots_[task]->stats.snapshot(); }
  [[nodiscard]] TimeNs task_budget_ns(std::size_t task) const noexcept { return slots_[task]->budget_ns; }

  [[nodiscard]] std::size_t group_count() const noexcept { return groups_.size(); }
  [[nodiscard]] std::size_t group_of_task(std::size_t task) const noexcept { return group_of_task_[task]; }
  [[nodiscard]] GroupInfo group_info(std::size_t group) const noexcept;
  /// Any thread, lock-free, allocation-free.
  [[nodiscard]] GroupStatsSnapshot group_stats(std::size_t group) const noexcept { return groups_[group]->stats(); }

  /// A fixed-width table of every task's statistics (ArduPilot's "print the task table at any time").
  /// Allocates: for logs and reports, not for a real-time task.
  [[nodiscard]] std::string report() const;

 private:
  Executive(const ExecutiveConfig& config, std::vector<RateGroupPlan> plans, std::span<const TaskSpec> table);
  struct Thread;
  static void* thread_main(void* arg);
  void run_group_thread(std::size_t group);
  void sleep_until(TimeNs t_ns) const noexcept;

  ExecutiveConfig config_;
  MonotonicClock monotonic_;
  std::vector<std::unique_ptr<TaskSlot>> slots_;
  std::vector<std::unique_ptr<RateGroup>> groups_;
  std::vector<std::size_t> group_of_task_;
  std::vector<std::size_t> lockstep_order_;  ///< group indices: priority descending, then table order
  bool started_ = false;
  bool realtime_granted_ = false;
  std::vector<std::string> missing_;

  // lockstep
  TimeNs epoch_ns_ = 0;
  std::uint64_t ticks_ = 0;

  // real-time threads and their start-up handshake (set-up only; the loops use the atomics)
  std::vector<std::unique_ptr<Thread>> threads_;
  std::mutex startup_mutex_;
  std::condition_variable startup_cv_;
  std::size_t threads_ready_ = 0;
  bool go_ = false;
  std::atomic<bool> stop_{false};
  TimeNs real_time_epoch_ns_ = 0;
};

}  // namespace ballast::rt
