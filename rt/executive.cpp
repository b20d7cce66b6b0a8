#include "rt/executive.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <numeric>

namespace ballast::rt {

namespace {
// Longest single sleep, so stop() is prompt even for a 1 Hz group. The last sleep of a period is still
// one clock_nanosleep to the exact absolute release time, so precision is unaffected.
constexpr TimeNs kMaxSleepChunkNs = 50 * kNsPerMs;
// Time between the threads reporting ready and the first release, so every group starts in phase.
constexpr TimeNs kFirstReleaseDelayNs = 2 * kNsPerMs;
}  // namespace

struct Executive::Thread {
  Executive* executive = nullptr;
  std::size_t group = 0;
  pthread_t handle{};
  bool joinable = false;
  std::vector<std::string> setup_errors;  // written by the thread before it reports ready
  std::string fifo_error;                 // SCHED_FIFO refusal, merged across groups by start()
};

Expected<std::unique_ptr<Executive>> Executive::create(const ExecutiveConfig& config, std::span<const TaskSpec> table) {
  auto plans = plan_rate_groups(table, config.base_period_ns);
  if (!plans) return plans.error();
  if (config.clock_mode == ClockMode::lockstep && config.virtual_clock == nullptr) {
    return Error{"executive: lockstep mode needs config.virtual_clock"};
  }
  if (config.clock_mode == ClockMode::real_time &&
      config.prefault_stack_bytes + 64 * 1024 > config.thread_stack_bytes) {
    return Error{"executive: prefault_stack_bytes (" + std::to_string(config.prefault_stack_bytes) +
                 ") must leave at least 64 KiB of the thread stack (" + std::to_string(config.thread_stack_bytes) +
                 ")"};
  }
  return std::unique_ptr<Executive>(new Executive(config, std::move(plans).value(), table));
}

Executive::Executive(const ExecutiveConfig& config, std::vector<RateGroupPlan> plans, std::span<const TaskSpec> table)
    : config_(config), group_of_task_(table.size(), 0) {
  slots_.reserve(table.size());
  for (const TaskSpec& spec : table) slots_.push_back(std::make_unique<TaskSlot>(spec));
  groups_.reserve(plans.size());
  for (std::size_t g = 0; g < plans.size(); ++g) {
    std::vector<TaskSlot*> members;
    for (std::size_t task : plans[g].tasks) {
      members.push_back(slots_[task].get());
      group_of_task_[task] = g;
    }
    groups_.push_back(std::make_unique<RateGroup>(std::move(plans[g]), members));
  }
  lockstep_order_.resize(groups_.size());
  std::iota(lockstep_order_.begin(), lockstep_order_.end(), std::size_t{0});
  // Groups are already in order of their first row; a stable sort keeps that as the tie-break.
  std::stable_sort(lockstep_order_.begin(), lockstep_order_.end(), [&](std::size_t a, std::size_t b) {
    return groups_[a]->plan().priority > groups_[b]->plan().priority;
  });
}

Executive::~Executive() { stop(); }

const Clock& Executive::clock() const noexcept {
  if (config_.clock_mode == ClockMode::lockstep) return *config_.virtual_clock;
  return monotonic_;
}

std::optional<std::size_t> Executive::find_task(std::string_view name) const noexcept {
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    if (slots_[i]->name == name) return i;
  }
  return std::nullopt;
}

GroupInfo Executive::group_info(std::size_t group) const noexcept {
  const RateGroupPlan& plan = groups_[group]->plan();
  return GroupInfo{plan.period_ns, plan.divisor, plan.core_class, plan.priority, plan.max_periods, plan.tasks};
}

// ── lockstep ─────────────────────────────────────────────────────────────────────────────────────────

TimeNs Executive::next_tick_ns() const noexcept {
  return epoch_ns_ + static_cast<TimeNs>(ticks_ + 1) * config_.base_period_ns;
}

TimeNs Executive::run_tick() noexcept {
  if (config_.clock_mode != ClockMode::lockstep || !started_)
    return epoch_ns_ + static_cast<TimeNs>(ticks_) * config_.base_period_ns;
  ++ticks_;
  const TimeNs tick_ns = epoch_ns_ + static_cast<TimeNs>(ticks_) * config_.base_period_ns;
  config_.virtual_clock->advance_to(tick_ns);
  for (std::size_t g : lockstep_order_) {
    RateGroup& group = *groups_[g];
    if (ticks_ % group.plan().divisor == 0) group.run_lockstep_cycle(tick_ns);
  }
  return tick_ns;
}

std::uint64_t Executive::advance_to(TimeNs t_ns) noexcept {
  if (config_.clock_mode != ClockMode::lockstep || !started_) return 0;
  std::uint64_t ran = 0;
  while (next_tick_ns() <= t_ns) {
    run_tick();
    ++ran;
  }
  config_.virtual_clock->advance_to(t_ns);  // refuses (harmlessly) if t_ns is before the last tick
  return ran;
}

// ── start / stop ─────────────────────────────────────────────────────────────────────────────────────

Status Executive::start() {
  if (started_) return Error{"executive: start() called twice"};
  if (config_.clock_mode == ClockMode::lockstep) {
    epoch_ns_ = config_.virtual_clock->now();
    started_ = true;
    return {};
  }

  std::vector<std::string> missing;
  const auto note = [&](std::string message) {
    if (std::find(missing.begin(), missing.end(), message) == missing.end()) missing.push_back(std::move(message));
  };
  if (config_.lock_memory) {
    if (auto status = lock_memory(); !status) note(status.error().message);
  }
  for (const auto& group : groups_) {
    const RateGroupPlan& plan = group->plan();
    if (plan.core_class != CoreClass::any && config_.cores.cpus(plan.core_class).empty()) {
      note("core classes: task '" + slots_[plan.tasks.front()]->name + "' wants " +
           std::string(to_string(plan.core_class)) + " cores but the core map has none (" + config_.cores.describe() +
           "); detect them with detect_core_map() or configure the CPU lists");
    }
  }
  // Even when something is already missing, the threads are created and try their own set-up, so a
  // flight-mode refusal lists everything that is missing at once; they never reach their first cycle.
  stop_.store(false, std::memory_order_relaxed);
  go_ = false;
  threads_ready_ = 0;
  threads_.clear();
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    auto thread = std::make_unique<Thread>();
    thread->executive = this;
    thread->group = g;
    threads_.push_back(std::move(thread));
  }
  std::size_t created = 0;
  std::string create_error;
  for (auto& thread : threads_) {
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setstacksize(&attr, config_.thread_stack_bytes);
    const int error = pthread_create(&thread->handle, &attr, &Executive::thread_main, thread.get());
    pthread_attr_destroy(&attr);
    if (error != 0) {
      create_error = "executive: pthread_create failed for group " + std::to_string(thread->group) + " (errno " +
                     std::to_string(error) + ")";
      break;
    }
    thread->joinable = true;
    std::string name = "rt-" + slots_[groups_[thread->group]->plan().tasks.front()]->name;
    name.resize(std::min<std::size_t>(name.size(), 15));  // the kernel's comm limit
    pthread_setname_np(thread->handle, name.c_str());
    ++created;
  }

  {
    std::unique_lock lock(startup_mutex_);
    startup_cv_.wait(lock, [&] { return threads_ready_ == created; });
  }
  // One item for every refused priority: the highest one (its grant also covers the lower ones),
  // naming all the groups' priorities.
  std::size_t worst = created;
  std::string refused_priorities;
  for (std::size_t i = 0; i < created; ++i) {
    if (threads_[i]->fifo_error.empty()) continue;
    const int priority = groups_[threads_[i]->group]->plan().priority;
    refused_priorities += (refused_priorities.empty() ? "" : ", ") + std::to_string(priority);
    if (worst == created || priority > groups_[threads_[worst]->group]->plan().priority) worst = i;
  }
  if (worst != created) {
    note(threads_[worst]->fifo_error + " (needed by the rate groups at priorities " + refused_priorities + ")");
  }
  for (std::size_t i = 0; i < created; ++i) {
    for (auto& m : threads_[i]->setup_errors) note(std::move(m));
  }
  const bool refuse = !create_error.empty() || (config_.realtime_mode == RealtimeMode::flight && !missing.empty());
  {
    std::lock_guard lock(startup_mutex_);
    if (refuse) stop_.store(true, std::memory_order_relaxed);
    real_time_epoch_ns_ = monotonic_now_ns() + kFirstReleaseDelayNs;
    go_ = true;
  }
  startup_cv_.notify_all();
  started_ = true;
  if (refuse) {
    stop();
    started_ = false;
    if (!create_error.empty()) return Error{create_error};
    std::string message = "flight mode refuses to start without real-time guarantees:";
    for (const auto& m : missing) message += "\n  - " + m;
    return Error{message};
  }
  missing_ = std::move(missing);
  realtime_granted_ = missing_.empty();
  if (!missing_.empty() && config_.notice != nullptr) {
    std::string line = "rt: development mode: running without real-time guarantees (not for flight):";
    for (const auto& m : missing_) line += " [" + m + "]";
    config_.notice(line);
  }
  return {};
}

void Executive::stop() {
  if (config_.clock_mode == ClockMode::lockstep) return;
  stop_.store(true, std::memory_order_release);
  {
    // Threads still waiting for the start signal must not wait forever.
    std::lock_guard lock(startup_mutex_);
    go_ = true;
  }
  startup_cv_.notify_all();
  for (auto& thread : threads_) {
    if (thread->joinable) {
      pthread_join(thread->handle, nullptr);
      thread->joinable = false;
    }
  }
}

void* Executive::thread_main(void* arg) {
  auto* thread = static_cast<Thread*>(arg);
  thread->executive->run_group_thread(thread->group);
  return nullptr;
}

void Executive::run_group_thread(std::size_t group_index) {
  Thread& self = *threads_[group_index];
  RateGroup& group = *groups_[group_index];
  const RateGroupPlan& plan = group.plan();
  // Set-up: affinity first (so the stack pages are faulted on the right node), then priority, then
  // the stack. Errors are collected for start() to judge (flight: refuse; development: notice).
  if (plan.core_class != CoreClass::any) {
    if (auto status = pin_current_thread(config_.cores.cpus(plan.core_class)); !status) {
      self.setup_errors.push_back(status.error().message);
    }
  }
  if (auto status = set_fifo_priority(plan.priority); !status) self.fifo_error = status.error().message;
  prefault_stack(config_.prefault_stack_bytes);

  TimeNs epoch_ns = 0;
  {
    std::unique_lock lock(startup_mutex_);
    ++threads_ready_;
    startup_cv_.notify_all();
    startup_cv_.wait(lock, [&] { return go_; });
    epoch_ns = real_time_epoch_ns_;
  }
  // From here on: no allocation, no locks, no exceptions.
  TimeNs next_ns = epoch_ns + plan.period_ns;
  for (;;) {
    sleep_until(next_ns);
    if (stop_.load(std::memory_order_acquire)) break;
    next_ns = group.run_real_time_cycle(next_ns);
  }
}

void Executive::sleep_until(TimeNs t_ns) const noexcept {
  for (;;) {
    if (stop_.load(std::memory_order_acquire)) return;
    const TimeNs now_ns = monotonic_now_ns();
    if (now_ns >= t_ns) return;
    const TimeNs wake_ns = t_ns - now_ns > kMaxSleepChunkNs ? now_ns + kMaxSleepChunkNs : t_ns;
    const timespec wake = to_timespec(wake_ns);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR) {
    }
    if (wake_ns == t_ns) return;
  }
}

// ── report ───────────────────────────────────────────────────────────────────────────────────────────

std::string Executive::report() const {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-16s %5s %9s %4s %-6s %9s %9s %9s %9s %9s %8s %6s %11s %8s\n", "task", "group",
                "rate_hz", "prio", "core", "runs", "exec_min", "exec_mean", "exec_max", "budget", "overruns", "slips",
                "jitter_max", "jit_p99");
  out += line;
  for (std::size_t i = 0; i < slots_.size(); ++i) {
    const TaskStatsSnapshot s = task_stats(i);
    const RateGroupPlan& plan = groups_[group_of_task_[i]]->plan();
    std::snprintf(line, sizeof(line),
                  "%-16.16s %5zu %9.3f %4d %-6s %9llu %7lldus %7lldus %7lldus %7lldus %8llu %6llu %9lldus %6lldus\n",
                  slots_[i]->name.c_str(), group_of_task_[i], 1e9 / static_cast<double>(plan.period_ns), plan.priority,
                  std::string(to_string(plan.core_class)).c_str(), static_cast<unsigned long long>(s.runs),
                  static_cast<long long>(s.exec_min_ns / kNsPerUs), static_cast<long long>(s.exec_mean_ns() / kNsPerUs),
                  static_cast<long long>(s.exec_max_ns / kNsPerUs),
                  static_cast<long long>(slots_[i]->budget_ns / kNsPerUs), static_cast<unsigned long long>(s.overruns),
                  static_cast<unsigned long long>(s.slips), static_cast<long long>(s.jitter_max_ns / kNsPerUs),
                  static_cast<long long>(s.jitter_quantile_upper_us(0.99)));
    out += line;
  }
  for (std::size_t g = 0; g < groups_.size(); ++g) {
    const GroupStatsSnapshot s = group_stats(g);
    std::snprintf(line, sizeof(line), "group %zu: cycles %llu, slips %llu, skipped releases %llu, max cycle %lldus\n",
                  g, static_cast<unsigned long long>(s.cycles), static_cast<unsigned long long>(s.slips),
                  static_cast<unsigned long long>(s.skipped_releases),
                  static_cast<long long>(s.cycle_max_ns / kNsPerUs));
    out += line;
  }
  return out;
}

}  // namespace ballast::rt
