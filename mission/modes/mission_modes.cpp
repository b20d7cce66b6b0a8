#include "mission/modes/mission_modes.hpp"

#include <algorithm>
#include <cassert>
#include <limits>

namespace ballast::mission {

const char* to_string(Mode mode) {
  switch (mode) {
    case Mode::kIdle:
      return "idle";
    case Mode::kExplore:
      return "explore";
    case Mode::kInspect:
      return "inspect";
    case Mode::kTransit:
      return "transit";
    case Mode::kManholeApproach:
      return "manhole_approach";
    case Mode::kManholeTraverse:
      return "manhole_traverse";
    case Mode::kReturnHome:
      return "return_home";
    case Mode::kLand:
      return "land";
    case Mode::kDone:
      return "done";
  }
  return "?";
}

const char* to_string(Event event) {
  switch (event) {
    case Event::kStart:
      return "start";
    case Event::kExplored:
      return "explored";
    case Event::kExploreStalled:
      return "explore_stalled";
    case Event::kInspected:
      return "inspected";
    case Event::kInspectionFailed:
      return "inspection_failed";
    case Event::kArrived:
      return "arrived";
    case Event::kNoPath:
      return "no_path";
    case Event::kManholeConfirmed:
      return "manhole_confirmed";
    case Event::kManholeNotConfirmed:
      return "manhole_not_confirmed";
    case Event::kTraversed:
      return "traversed";
    case Event::kTraversalAborted:
      return "traversal_aborted";
    case Event::kBatteryReserve:
      return "battery_reserve";
    case Event::kFatalFault:
      return "fatal_fault";
    case Event::kLanded:
      return "landed";
  }
  return "?";
}

const char* to_string(Reason reason) {
  switch (reason) {
    case Reason::kNone:
      return "";
    case Reason::kNextCompartmentOpen:
      return "next compartment reachable through mapped free space";
    case Reason::kNextCompartmentBehindWall:
      return "next compartment behind a wall: look for its manhole";
    case Reason::kAllCompartmentsDone:
      return "every compartment inspected";
    case Reason::kRemainingUnreachable:
      return "the remaining compartments are unreachable";
    case Reason::kRetryManhole:
      return "manhole not passed: trying again";
    case Reason::kOpenedIntoNext:
      return "a large opening, flown through: the next compartment is reached";
    case Reason::kGaveUpOnCompartment:
      return "too many failed manhole attempts: compartment unreachable";
    case Reason::kBatteryReserve:
      return "battery at reserve: returning home";
    case Reason::kFatalFault:
      return "fatal fault: landing";
    case Reason::kNoPathHome:
      return "no path home: landing where it is";
    case Reason::kIgnoredEvent:
      return "event does not apply to this mode";
  }
  return "?";
}

MissionModes::MissionModes(const MissionModesConfig& config)
    : config_(config),
      states_(config.compartment_count, CompartmentState::kUnvisited),
      manhole_attempts_(config.compartment_count, 0),
      log_(config.log_capacity == 0 ? 1 : config.log_capacity) {
  assert(config.compartment_count > 0);
  assert(config.start_compartment >= 0 && static_cast<std::size_t>(config.start_compartment) < states_.size());
}

bool MissionModes::flying() const {
  switch (mode_) {
    case Mode::kExplore:
    case Mode::kInspect:
    case Mode::kTransit:
    case Mode::kManholeApproach:
    case Mode::kManholeTraverse:
    case Mode::kReturnHome:
    case Mode::kLand:
      return true;
    case Mode::kIdle:
    case Mode::kDone:
      return false;
  }
  return false;
}

std::size_t MissionModes::inspected_count() const {
  std::size_t n = 0;
  for (const CompartmentState s : states_) n += s == CompartmentState::kInspected ? 1 : 0;
  return n;
}

std::size_t MissionModes::logged_transitions() const {
  return total_transitions_ < log_.size() ? static_cast<std::size_t>(total_transitions_) : log_.size();
}

const Transition& MissionModes::logged(std::size_t i) const {
  assert(i < logged_transitions());
  const std::size_t oldest = total_transitions_ < log_.size() ? 0 : log_next_;
  return log_[(oldest + i) % log_.size()];
}

Transition MissionModes::go(TimeNs now_ns, Event event, Mode to, Reason reason) {
  const Mode from = mode_;
  mode_ = to;
  const Transition t{now_ns, from, to, event, reason, compartment_, target_};
  log_[log_next_] = t;
  log_next_ = (log_next_ + 1) % log_.size();
  ++total_transitions_;
  return t;
}

Transition MissionModes::choose_next(TimeNs now_ns, Event event, const NextCompartmentQuery& next,
                                     Reason override_reason) {
  auto reason = [override_reason](Reason r) { return override_reason == Reason::kNone ? r : override_reason; };
  constexpr double kInf = std::numeric_limits<double>::infinity();
  auto distance = [](std::span<const double> d, std::size_t i) { return i < d.size() ? d[i] : kInf; };
  std::int32_t open_best = -1;
  std::int32_t wall_best = -1;
  double open_best_m = kInf;
  double wall_best_m = kInf;
  bool any_unreachable = false;
  for (std::size_t i = 0; i < states_.size(); ++i) {
    any_unreachable = any_unreachable || states_[i] == CompartmentState::kUnreachable;
    if (states_[i] != CompartmentState::kUnvisited) continue;
    const double graph_m = distance(next.graph_distance_m, i);
    const double straight_m = distance(next.straight_distance_m, i);
    if (graph_m < open_best_m) {
      open_best_m = graph_m;
      open_best = static_cast<std::int32_t>(i);
    }
    // Ties and unknown straight distances fall back to index order: deterministic.
    if (wall_best < 0 || straight_m < wall_best_m) {
      wall_best_m = straight_m;
      wall_best = static_cast<std::int32_t>(i);
    }
  }
  if (open_best >= 0) {
    target_ = open_best;
    return go(now_ns, event, Mode::kTransit, reason(Reason::kNextCompartmentOpen));
  }
  if (wall_best >= 0) {
    target_ = wall_best;
    return go(now_ns, event, Mode::kManholeApproach, reason(Reason::kNextCompartmentBehindWall));
  }
  target_ = -1;
  return go(now_ns, event, Mode::kReturnHome,
            reason(any_unreachable ? Reason::kRemainingUnreachable : Reason::kAllCompartmentsDone));
}

Transition MissionModes::give_up_or_retry(TimeNs now_ns, Event event, const NextCompartmentQuery& next) {
  assert(target_ >= 0);
  const auto t = static_cast<std::size_t>(target_);
  ++manhole_attempts_[t];
  if (manhole_attempts_[t] < config_.max_manhole_attempts) {
    return go(now_ns, event, Mode::kManholeApproach, Reason::kRetryManhole);
  }
  states_[t] = CompartmentState::kUnreachable;
  return choose_next(now_ns, event, next, Reason::kGaveUpOnCompartment);
}

bool MissionModes::restore(std::span<const CompartmentState> states, std::uint32_t manholes_traversed) {
  if (states.size() != states_.size()) return false;
  std::copy(states.begin(), states.end(), states_.begin());
  manholes_traversed_ = manholes_traversed;
  compartment_ = config_.start_compartment;
  target_ = -1;
  mode_ = Mode::kDone;
  return true;
}

bool MissionModes::reopen(std::size_t compartment) {
  if (compartment >= states_.size() || states_[compartment] != CompartmentState::kUnreachable) return false;
  states_[compartment] = CompartmentState::kUnvisited;
  manhole_attempts_[compartment] = 0;
  return true;
}

bool MissionModes::work_left() const {
  for (const CompartmentState c : states_) {
    if (c == CompartmentState::kUnvisited || c == CompartmentState::kExplored) return true;
  }
  return false;
}

Transition MissionModes::begin_sortie(TimeNs now_ns, const NextCompartmentQuery& next) {
  if (mode_ != Mode::kDone || !work_left()) {
    ++ignored_events_;
    return go(now_ns, Event::kStart, mode_, Reason::kIgnoredEvent);
  }
  for (CompartmentState& c : states_) {
    if (c == CompartmentState::kExplored) c = CompartmentState::kUnvisited;
  }
  compartment_ = config_.start_compartment;
  target_ = -1;
  return choose_next(now_ns, Event::kStart, next);
}

Transition MissionModes::handle(Event event, TimeNs now_ns, const NextCompartmentQuery& next) {
  // Preemptions first: they apply in every flying mode they can improve on.
  if (event == Event::kFatalFault && flying() && mode_ != Mode::kLand) {
    return go(now_ns, event, Mode::kLand, Reason::kFatalFault);
  }
  if (event == Event::kBatteryReserve && flying() && mode_ != Mode::kReturnHome && mode_ != Mode::kLand) {
    target_ = -1;
    return go(now_ns, event, Mode::kReturnHome, Reason::kBatteryReserve);
  }

  switch (mode_) {
    case Mode::kIdle:
      if (event == Event::kStart) {
        compartment_ = config_.start_compartment;
        return go(now_ns, event, Mode::kExplore, Reason::kNone);
      }
      break;
    case Mode::kExplore:
      if (event == Event::kExplored || event == Event::kExploreStalled) {
        states_[static_cast<std::size_t>(compartment_)] = CompartmentState::kExplored;
        return go(now_ns, event, Mode::kInspect, Reason::kNone);
      }
      break;
    case Mode::kInspect:
      if (event == Event::kInspected || event == Event::kInspectionFailed) {
        states_[static_cast<std::size_t>(compartment_)] =
            event == Event::kInspected ? CompartmentState::kInspected : CompartmentState::kInspectionFailed;
        return choose_next(now_ns, event, next);
      }
      break;
    case Mode::kTransit:
      if (event == Event::kArrived) {
        compartment_ = target_;
        target_ = -1;
        return go(now_ns, event, Mode::kExplore, Reason::kNone);
      }
      if (event == Event::kNoPath) {
        return go(now_ns, event, Mode::kManholeApproach, Reason::kNextCompartmentBehindWall);
      }
      break;
    case Mode::kManholeApproach:
      if (event == Event::kManholeConfirmed) return go(now_ns, event, Mode::kManholeTraverse, Reason::kNone);
      if (event == Event::kArrived) {  // the wall had a large opening, and the approach flew through it
        compartment_ = target_;
        target_ = -1;
        return go(now_ns, event, Mode::kExplore, Reason::kOpenedIntoNext);
      }
      if (event == Event::kManholeNotConfirmed || event == Event::kNoPath) {
        return give_up_or_retry(now_ns, event, next);
      }
      break;
    case Mode::kManholeTraverse:
      if (event == Event::kTraversed) {
        ++manholes_traversed_;
        compartment_ = target_;
        target_ = -1;
        return go(now_ns, event, Mode::kExplore, Reason::kNone);
      }
      if (event == Event::kTraversalAborted) return give_up_or_retry(now_ns, event, next);
      break;
    case Mode::kReturnHome:
      if (event == Event::kArrived) return go(now_ns, event, Mode::kLand, Reason::kNone);
      if (event == Event::kNoPath) return go(now_ns, event, Mode::kLand, Reason::kNoPathHome);
      break;
    case Mode::kLand:
      if (event == Event::kLanded) return go(now_ns, event, Mode::kDone, Reason::kNone);
      break;
    case Mode::kDone:
      break;
  }
  ++ignored_events_;
  return go(now_ns, event, mode_, Reason::kIgnoredEvent);
}

}  // namespace ballast::mission
