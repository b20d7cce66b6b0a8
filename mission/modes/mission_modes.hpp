#pragma once
// The mission's mode machine (DESIGN §1, issue 8): one compartment at a time,
//
//   idle ─start─► explore ─explored─► inspect ─inspected─► (next compartment?)
//                   ▲                                        │ yes: reachable through mapped free space
//                   │                                        ├──────────► transit ─arrived─┐
//                   │                                        │ yes: behind a wall           │
//                   │                                        ├─► manhole_approach ─confirmed─► manhole_traverse
//                   │                                        │        │ not confirmed (retry, then give up)
//                   └─────────────── traversed / arrived ◄───┘        ▼
//                                                            │ no: every compartment done or unreachable
//                                                            └──────────► return_home ─arrived─► land ─landed─► done
//
// battery at reserve preempts any flying mode into return_home; a fatal fault (sensor silent, link lost,
// repeated overruns) preempts into land. Every transition is recorded with its time, its event and a
// reason; an event a mode does not expect is counted and recorded as ignored, never silently dropped.
//
// The machine decides only *what* to do; the planners (VE, GVI, manhole detector, global graph) decide
// *how*, and report back through events. It is pure: no clocks, no I/O, no allocation after construction.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/time.hpp"

namespace ballast::mission {

enum class Mode : std::uint8_t {
  kIdle,
  kExplore,          ///< VE in the current compartment
  kInspect,          ///< flying the GVI path of the current compartment
  kTransit,          ///< global-graph path into the target compartment (large opening: already mapped free)
  kManholeApproach,  ///< to the wall facing the target; detect and confirm its manhole
  kManholeTraverse,  ///< the straight, slow, centred path through the manhole
  kReturnHome,       ///< global-graph path back to the start
  kLand,
  kDone,
};

enum class Event : std::uint8_t {
  kStart,
  kExplored,             ///< VE found no vertex with gain above the minimum
  kExploreStalled,       ///< VE found no collision-free path (or its time budget ran out repeatedly)
  kInspected,            ///< the GVI path was flown to its end
  kInspectionFailed,     ///< no GVI plan could be made (e.g. no viewpoint reachable)
  kArrived,              ///< the current transit / return-home path was flown to its end
  kNoPath,               ///< the global graph has no path to the current goal
  kManholeConfirmed,     ///< the detector confirmed an opening the robot fits through
  kManholeNotConfirmed,  ///< no opening confirmed within the approach budget
  kTraversed,            ///< through the manhole and stable beyond it
  kTraversalAborted,     ///< re-confirmation failed or tracking error beyond the clearance budget: backed out
  kBatteryReserve,       ///< remaining endurance minus margin is below the time to fly home
  kFatalFault,           ///< a failsafe that requires landing now
  kLanded,
};

const char* to_string(Mode mode);
const char* to_string(Event event);

/// Why a transition happened, beyond the event itself (for the report and events.jsonl).
enum class Reason : std::uint8_t {
  kNone,
  kNextCompartmentOpen,  ///< the next compartment is reachable through mapped free space
  kNextCompartmentBehindWall,
  kAllCompartmentsDone,
  kRemainingUnreachable,  ///< compartments are left, but none is reachable
  kRetryManhole,
  kOpenedIntoNext,       ///< the approach found a large opening and flew through it: no manhole to traverse
  kGaveUpOnCompartment,  ///< too many failed manhole attempts: the compartment is marked unreachable
  kBatteryReserve,
  kFatalFault,
  kNoPathHome,
  kIgnoredEvent,  ///< the event does not apply to the current mode (recorded, not acted on)
};

const char* to_string(Reason reason);

struct Transition {
  TimeNs stamp_ns = 0;
  Mode from = Mode::kIdle;
  Mode to = Mode::kIdle;
  Event event = Event::kStart;
  Reason reason = Reason::kNone;
  std::int32_t compartment = -1;         ///< the current compartment after the transition
  std::int32_t target_compartment = -1;  ///< the compartment being moved to, or -1
};

/// kInspectionFailed: explored, but no inspection path could be planned or flown there (the reason is in the
/// mission's events); the mission goes on but does not count it as inspected.
enum class CompartmentState : std::uint8_t { kUnvisited, kExplored, kInspected, kUnreachable, kInspectionFailed };

/// What the machine needs to choose the next compartment, provided by the planners each time.
struct NextCompartmentQuery {
  /// Global-graph distance (m) from the robot to each compartment (by index); +inf where no path is known
  /// yet. A compartment whose prior lies behind a wall (no mapped path) has +inf here.
  std::span<const double> graph_distance_m;
  /// Straight-line distance (m) from the robot to each compartment's prior centre (the fallback order for
  /// compartments behind walls: the closest is tried first through its manhole).
  std::span<const double> straight_distance_m;
};

struct MissionModesConfig {
  std::size_t compartment_count = 1;
  std::int32_t start_compartment = 0;
  /// Manhole approaches (detect + traverse) tried per compartment before giving it up. Default 3.
  std::uint32_t max_manhole_attempts = 3;
  /// Transitions kept in the log (oldest overwritten; the counters keep the totals).
  std::size_t log_capacity = 1024;
};

class MissionModes {
 public:
  explicit MissionModes(const MissionModesConfig& config);

  /// Feeds one event. `next` is consulted when the machine has to choose the next compartment (after an
  /// inspection, or after giving up on a target). Returns the transition (from == to for an ignored event).
  Transition handle(Event event, TimeNs now_ns, const NextCompartmentQuery& next = {});

  /// After a sortie ended on the ground (kDone) with work left (work_left()): a new sortie from home after
  /// a battery swap. A compartment explored but not inspected goes back to unvisited (its map is kept, so
  /// exploring it again is short); the robot is in the start compartment; the next target is chosen as after
  /// an inspection. From any other mode the call is an ignored event.
  Transition begin_sortie(TimeNs now_ns, const NextCompartmentQuery& next);
  /// A resumed mission (an earlier run's log): the compartments' states and the manholes traversed; the machine
  /// is put on the ground at home (kDone), so that begin_sortie() starts the next sortie. False (and no change)
  /// when the number of states differs from the configuration's.
  bool restore(std::span<const CompartmentState> states, std::uint32_t manholes_traversed);
  /// A compartment given up (kUnreachable) back to kUnvisited, its manhole attempts reset: the robot has since
  /// reached a new neighbour of it, whose wall nobody has looked at yet. True when the state changed. It is
  /// bounded: a compartment is reached for the first time at most once, so each can reopen its neighbours once.
  bool reopen(std::size_t compartment);
  /// Some compartment is neither inspected nor given up.
  [[nodiscard]] bool work_left() const;

  [[nodiscard]] Mode mode() const { return mode_; }
  [[nodiscard]] std::int32_t compartment() const { return compartment_; }
  [[nodiscard]] std::int32_t target_compartment() const { return target_; }
  [[nodiscard]] CompartmentState state(std::size_t compartment) const { return states_[compartment]; }
  [[nodiscard]] std::size_t compartment_count() const { return states_.size(); }
  [[nodiscard]] std::size_t inspected_count() const;
  [[nodiscard]] std::uint32_t manholes_traversed() const { return manholes_traversed_; }
  [[nodiscard]] std::uint32_t ignored_events() const { return ignored_events_; }
  /// True in a mode where the robot flies (preemptions apply).
  [[nodiscard]] bool flying() const;
  [[nodiscard]] bool finished() const { return mode_ == Mode::kDone; }

  /// Transitions in order, oldest first (at most log_capacity; total_transitions() counts them all).
  [[nodiscard]] std::size_t logged_transitions() const;
  [[nodiscard]] const Transition& logged(std::size_t i) const;
  [[nodiscard]] std::uint64_t total_transitions() const { return total_transitions_; }

 private:
  Transition go(TimeNs now_ns, Event event, Mode to, Reason reason);
  /// Picks the next target; `override_reason` (if not kNone) replaces the reason in the record.
  Transition choose_next(TimeNs now_ns, Event event, const NextCompartmentQuery& next,
                         Reason override_reason = Reason::kNone);
  Transition give_up_or_retry(TimeNs now_ns, Event event, const NextCompartmentQuery& next);

  MissionModesConfig config_;
  Mode mode_ = Mode::kIdle;
  std::int32_t compartment_ = -1;
  std::int32_t target_ = -1;
  std::vector<CompartmentState> states_;
  std::vector<std::uint32_t> manhole_attempts_;
  std::uint32_t manholes_traversed_ = 0;
  std::uint32_t ignored_events_ = 0;
  std::vector<Transition> log_;
  std::size_t log_next_ = 0;
  std::uint64_t total_transitions_ = 0;
};

}  // namespace ballast::mission
