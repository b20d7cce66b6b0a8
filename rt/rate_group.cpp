#include "rt/rate_group.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ballast::rt {
namespace {

std::string format_hz(double hz) {
  std::ostringstream out;
  out << hz;
  return out.str();
}

Expected<std::uint32_t> divisor_of(const TaskSpec& spec, TimeNs base_period_ns) {
  const std::string who = "task '" + std::string(spec.name) + "': ";
  if (spec.rate.divisor > 0) return spec.rate.divisor;
  if (!(spec.rate.rate_hz > 0.0) || !std::isfinite(spec.rate.rate_hz)) {
    return Error{who + "rate must be Rate::hz(f) with f > 0 or Rate::every_ticks(n) with n >= 1"};
  }
  const double base_hz = 1e9 / static_cast<double>(base_period_ns);
  const double ratio = base_hz / spec.rate.rate_hz;
  const double rounded = std::round(ratio);
  if (rounded < 1.0 || std::abs(ratio - rounded) > 1e-6 * rounded || rounded > 1e9) {
    return Error{who + format_hz(spec.rate.rate_hz) + " Hz is not the " + format_hz(base_hz) +
                 " Hz base tick divided by a whole number (" + format_hz(base_hz) + " / " + format_hz(ratio) + ")"};
  }
  return static_cast<std::uint32_t>(rounded);
}

}  // namespace

Expected<std::vector<RateGroupPlan>> plan_rate_groups(std::span<const TaskSpec> table, TimeNs base_period_ns) {
  if (base_period_ns <= 0) return Error{"base tick: period must be > 0 ns, got " + std::to_string(base_period_ns)};
  if (table.empty()) return Error{"task table is empty"};
  std::vector<RateGroupPlan> groups;
  for (std::size_t i = 0; i < table.size(); ++i) {
    const TaskSpec& spec = table[i];
    if (spec.name.empty()) return Error{"task table row " + std::to_string(i) + ": name is empty"};
    const std::string who = "task '" + std::string(spec.name) + "': ";
    for (std::size_t j = 0; j < i; ++j) {
      if (table[j].name == spec.name)
        return Error{who + "name used twice (rows " + std::to_string(j) + " and " + std::to_string(i) + ")"};
    }
    if (spec.budget_us <= 0) return Error{who + "budget_us must be > 0, got " + std::to_string(spec.budget_us)};
    if (spec.priority < 1 || spec.priority > 99) {
      return Error{who + "priority must be a SCHED_FIFO priority 1..99, got " + std::to_string(spec.priority)};
    }
    if (spec.max_periods == 0) return Error{who + "max_periods must be >= 1"};
    auto divisor = divisor_of(spec, base_period_ns);
    if (!divisor) return divisor.error();
    const TimeNs period_ns = base_period_ns * static_cast<TimeNs>(*divisor);
    const bool alone = spec.max_periods > 1;
    auto same = std::find_if(groups.begin(), groups.end(), [&](const RateGroupPlan& g) {
      return !alone && g.max_periods == 1 && g.divisor == *divisor && g.core_class == spec.core_class &&
             g.priority == spec.priority;
    });
    if (same == groups.end()) {
      groups.push_back(RateGroupPlan{*divisor, period_ns, spec.core_class, spec.priority, spec.max_periods, {}});
      same = groups.end() - 1;
    }
    same->tasks.push_back(i);
  }
  return groups;
}

TimeNs RateGroup::run_real_time_cycle(TimeNs release_ns) noexcept {
  const TimeNs period_ns = plan_.period_ns;
  const TimeNs deadline_ns = release_ns + static_cast<TimeNs>(plan_.max_periods) * period_ns;
  TimeNs end_ns = release_ns;
  for (TaskSlot* slot : slots_) {
    const TimeNs start_ns = monotonic_now_ns();
    slot->task.run(release_ns);
    end_ns = monotonic_now_ns();
    const TimeNs exec_ns = end_ns - start_ns;
    const bool slip = start_ns <= deadline_ns && end_ns > deadline_ns;
    slot->stats.record(exec_ns, start_ns - release_ns, exec_ns > slot->budget_ns, slip);
  }
  TimeNs next_ns = release_ns + period_ns;
  std::uint64_t skipped = 0;
  if (end_ns > next_ns) {
    // Releases strictly before the end are gone; a release at exactly end_ns can still start on time.
    skipped = static_cast<std::uint64_t>((end_ns - next_ns + period_ns - 1) / period_ns);
    next_ns += static_cast<TimeNs>(skipped) * period_ns;
  }
  stats_.record_cycle(end_ns - release_ns, end_ns > deadline_ns, skipped);
  return next_ns;
}

void RateGroup::run_lockstep_cycle(TimeNs release_ns) noexcept {
  TimeNs cycle_ns = 0;
  for (TaskSlot* slot : slots_) {
    const TimeNs start_ns = monotonic_now_ns();
    slot->task.run(release_ns);
    const TimeNs exec_ns = monotonic_now_ns() - start_ns;
    cycle_ns += exec_ns;
    slot->stats.record(exec_ns, 0, false, false);
  }
  stats_.record_cycle(cycle_ns, false, 0);
}

}  // namespace ballast::rt
