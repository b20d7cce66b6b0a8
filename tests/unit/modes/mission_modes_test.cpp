#include "mission/modes/mission_modes.hpp"

#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

MissionModes make(std::size_t n, std::uint32_t attempts = 3, std::size_t log = 64) {
  return MissionModes(
      {.compartment_count = n, .start_compartment = 0, .max_manhole_attempts = attempts, .log_capacity = log});
}

// Distances for a row of compartments 0..n-1 along x, robot in `here`: every other compartment behind a
// wall (graph distance inf) unless listed in `open`.
struct Distances {
  std::vector<double> graph, straight;
  NextCompartmentQuery query() const { return {graph, straight}; }
};
Distances row(std::size_t n, int here, std::vector<int> open = {}) {
  Distances d{std::vector<double>(n, kInf), std::vector<double>(n, 0.0)};
  for (std::size_t i = 0; i < n; ++i) d.straight[i] = 4.0 * std::abs(static_cast<double>(i) - here);
  for (int i : open) d.graph[static_cast<std::size_t>(i)] = d.straight[static_cast<std::size_t>(i)] + 0.5;
  return d;
}

TEST(MissionModes, StartsExploringTheStartCompartment) {
  MissionModes m = make(3);
  EXPECT_EQ(m.mode(), Mode::kIdle);
  const Transition t = m.handle(Event::kStart, 5);
  EXPECT_EQ(t.from, Mode::kIdle);
  EXPECT_EQ(t.to, Mode::kExplore);
  EXPECT_EQ(t.stamp_ns, 5);
  EXPECT_EQ(m.compartment(), 0);
}

TEST(MissionModes, ExploredThenInspectedGoesThroughTheManholeOfTheClosestCompartment) {
  MissionModes m = make(3);
  m.handle(Event::kStart, 0);
  EXPECT_EQ(m.handle(Event::kExplored, 1).to, Mode::kInspect);
  EXPECT_EQ(m.state(0), CompartmentState::kExplored);
  const Transition t = m.handle(Event::kInspected, 2, row(3, 0).query());
  EXPECT_EQ(t.to, Mode::kManholeApproach);
  EXPECT_EQ(t.reason, Reason::kNextCompartmentBehindWall);
  EXPECT_EQ(m.target_compartment(), 1);
  EXPECT_EQ(m.state(0), CompartmentState::kInspected);
  EXPECT_EQ(m.handle(Event::kManholeConfirmed, 3).to, Mode::kManholeTraverse);
  const Transition through = m.handle(Event::kTraversed, 4);
  EXPECT_EQ(through.to, Mode::kExplore);
  EXPECT_EQ(m.compartment(), 1);
  EXPECT_EQ(m.target_compartment(), -1);
  EXPECT_EQ(m.manholes_traversed(), 1U);
}

TEST(MissionModes, AnApproachThatFindsALargeOpeningAndFliesThroughExploresTheNextCompartment) {
  MissionModes m = make(3);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  ASSERT_EQ(m.handle(Event::kInspected, 2, row(3, 0).query()).to, Mode::kManholeApproach);
  const Transition t = m.handle(Event::kArrived, 3);
  EXPECT_EQ(t.to, Mode::kExplore);
  EXPECT_EQ(t.reason, Reason::kOpenedIntoNext);
  EXPECT_EQ(m.compartment(), 1);
  EXPECT_EQ(m.target_compartment(), -1);
  EXPECT_EQ(m.manholes_traversed(), 0U);  // an opening is not a manhole
  EXPECT_EQ(m.ignored_events(), 0U);
}

TEST(MissionModes, PrefersACompartmentReachableThroughMappedFreeSpace) {
  MissionModes m = make(3);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  // Compartment 2 is farther but open (large opening, already mapped): transit, not a manhole search.
  const Transition t = m.handle(Event::kInspected, 2, row(3, 0, {2}).query());
  EXPECT_EQ(t.to, Mode::kTransit);
  EXPECT_EQ(t.reason, Reason::kNextCompartmentOpen);
  EXPECT_EQ(m.target_compartment(), 2);
  EXPECT_EQ(m.handle(Event::kArrived, 3).to, Mode::kExplore);
  EXPECT_EQ(m.compartment(), 2);
  EXPECT_EQ(m.manholes_traversed(), 0U);
}

TEST(MissionModes, TransitWithNoPathFallsBackToTheManholeSearch) {
  MissionModes m = make(2);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  m.handle(Event::kInspected, 2, row(2, 0, {1}).query());
  const Transition t = m.handle(Event::kNoPath, 3);
  EXPECT_EQ(t.to, Mode::kManholeApproach);
  EXPECT_EQ(m.target_compartment(), 1);
}

TEST(MissionModes, ExplorationThatStallsStillInspectsWhatWasMapped) {
  MissionModes m = make(1);
  m.handle(Event::kStart, 0);
  EXPECT_EQ(m.handle(Event::kExploreStalled, 1).to, Mode::kInspect);
  const Transition t = m.handle(Event::kInspectionFailed, 2, row(1, 0).query());
  EXPECT_EQ(t.to, Mode::kReturnHome);
  EXPECT_EQ(t.reason, Reason::kAllCompartmentsDone);
  // Done with, but not inspected: the report must not count it.
  EXPECT_EQ(m.state(0), CompartmentState::kInspectionFailed);
  EXPECT_EQ(m.inspected_count(), 0U);
}

TEST(MissionModes, AFullMissionOfThreeCompartmentsEndsHomeAndLanded) {
  MissionModes m = make(3);
  m.handle(Event::kStart, 0);
  for (int c = 0; c < 3; ++c) {
    m.handle(Event::kExplored, 10 * c + 1);
    const Transition t = m.handle(Event::kInspected, 10 * c + 2, row(3, c).query());
    if (c < 2) {
      ASSERT_EQ(t.to, Mode::kManholeApproach);
      ASSERT_EQ(m.target_compartment(), c + 1);
      m.handle(Event::kManholeConfirmed, 10 * c + 3);
      m.handle(Event::kTraversed, 10 * c + 4);
    } else {
      ASSERT_EQ(t.to, Mode::kReturnHome);
    }
  }
  EXPECT_EQ(m.inspected_count(), 3U);
  EXPECT_EQ(m.handle(Event::kArrived, 40).to, Mode::kLand);
  EXPECT_EQ(m.handle(Event::kLanded, 41).to, Mode::kDone);
  EXPECT_TRUE(m.finished());
  EXPECT_EQ(m.manholes_traversed(), 2U);
  EXPECT_EQ(m.ignored_events(), 0U);
}

TEST(MissionModes, AManholeNeverConfirmedIsRetriedThenTheCompartmentIsGivenUp) {
  MissionModes m = make(3, /*attempts=*/2);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  m.handle(Event::kInspected, 2, row(3, 0).query());
  ASSERT_EQ(m.target_compartment(), 1);
  const Transition retry = m.handle(Event::kManholeNotConfirmed, 3, row(3, 0).query());
  EXPECT_EQ(retry.to, Mode::kManholeApproach);
  EXPECT_EQ(retry.reason, Reason::kRetryManhole);
  EXPECT_EQ(m.target_compartment(), 1);
  // Second failure: compartment 1 is unreachable; compartment 2 is tried next.
  const Transition give_up = m.handle(Event::kManholeNotConfirmed, 4, row(3, 0).query());
  EXPECT_EQ(give_up.reason, Reason::kGaveUpOnCompartment);
  EXPECT_EQ(give_up.to, Mode::kManholeApproach);
  EXPECT_EQ(m.state(1), CompartmentState::kUnreachable);
  EXPECT_EQ(m.target_compartment(), 2);
  // Compartment 2 fails too: nothing left, go home, and say the rest was unreachable.
  m.handle(Event::kManholeNotConfirmed, 5, row(3, 0).query());
  const Transition home = m.handle(Event::kManholeNotConfirmed, 6, row(3, 0).query());
  EXPECT_EQ(home.to, Mode::kReturnHome);
  EXPECT_EQ(home.reason, Reason::kGaveUpOnCompartment);
  EXPECT_EQ(m.inspected_count(), 1U);
}

TEST(MissionModes, ACompartmentGivenUpIsReopenedWithFreshAttemptsAndIsTargetedAgain) {
  MissionModes m = make(3, /*attempts=*/2);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  m.handle(Event::kInspected, 2, row(3, 0).query());
  ASSERT_EQ(m.target_compartment(), 1);
  m.handle(Event::kManholeNotConfirmed, 3, row(3, 0).query());
  m.handle(Event::kManholeNotConfirmed, 4, row(3, 0).query());  // 1 given up: 2 is next
  ASSERT_EQ(m.state(1), CompartmentState::kUnreachable);
  ASSERT_EQ(m.target_compartment(), 2);
  EXPECT_FALSE(m.reopen(0));   // inspected: not given up, nothing to reopen
  EXPECT_FALSE(m.reopen(2));   // unvisited already
  EXPECT_FALSE(m.reopen(99));  // no such compartment
  m.handle(Event::kManholeConfirmed, 5);
  m.handle(Event::kTraversed, 6);  // in 2, a new neighbour of 1
  EXPECT_TRUE(m.reopen(1));
  EXPECT_FALSE(m.reopen(1));  // once
  EXPECT_EQ(m.state(1), CompartmentState::kUnvisited);
  EXPECT_TRUE(m.work_left());
  m.handle(Event::kExplored, 7);
  const Transition next = m.handle(Event::kInspected, 8, row(3, 2).query());
  EXPECT_EQ(next.to, Mode::kManholeApproach);
  EXPECT_EQ(m.target_compartment(), 1);
  // Its attempts start again from zero: one failure is a retry, not a give-up.
  const Transition retry = m.handle(Event::kManholeNotConfirmed, 9, row(3, 2).query());
  EXPECT_EQ(retry.reason, Reason::kRetryManhole);
  EXPECT_EQ(m.state(1), CompartmentState::kUnvisited);
  m.handle(Event::kManholeConfirmed, 10);
  m.handle(Event::kTraversed, 11);
  m.handle(Event::kExplored, 12);
  const Transition home = m.handle(Event::kInspected, 13, row(3, 1).query());
  EXPECT_EQ(home.to, Mode::kReturnHome);
  EXPECT_EQ(home.reason, Reason::kAllCompartmentsDone);
  EXPECT_EQ(m.inspected_count(), 3U);
}

TEST(MissionModes, TraversalAbortCountsAsAFailedAttempt) {
  MissionModes m = make(2, /*attempts=*/2);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  m.handle(Event::kInspected, 2, row(2, 0).query());
  m.handle(Event::kManholeConfirmed, 3);
  const Transition back = m.handle(Event::kTraversalAborted, 4, row(2, 0).query());
  EXPECT_EQ(back.from, Mode::kManholeTraverse);
  EXPECT_EQ(back.to, Mode::kManholeApproach);
  EXPECT_EQ(back.reason, Reason::kRetryManhole);
  m.handle(Event::kManholeConfirmed, 5);
  const Transition gave_up = m.handle(Event::kTraversalAborted, 6, row(2, 0).query());
  EXPECT_EQ(gave_up.to, Mode::kReturnHome);
  EXPECT_EQ(m.state(1), CompartmentState::kUnreachable);
  EXPECT_EQ(m.manholes_traversed(), 0U);
}

TEST(MissionModes, BatteryReservePreemptsEveryFlyingModeIntoReturnHome) {
  for (int stop = 0; stop < 5; ++stop) {
    MissionModes m = make(3);
    m.handle(Event::kStart, 0);                                        // explore
    if (stop >= 1) m.handle(Event::kExplored, 1);                      // inspect
    if (stop >= 2) m.handle(Event::kInspected, 2, row(3, 0).query());  // manhole approach
    if (stop >= 3) m.handle(Event::kManholeConfirmed, 3);              // traverse
    if (stop >= 4) m.handle(Event::kTraversed, 4);                     // explore compartment 1
    const Mode before = m.mode();
    const Transition t = m.handle(Event::kBatteryReserve, 10);
    EXPECT_EQ(t.from, before);
    EXPECT_EQ(t.to, Mode::kReturnHome) << to_string(before);
    EXPECT_EQ(t.reason, Reason::kBatteryReserve);
    EXPECT_EQ(m.target_compartment(), -1);
  }
  // Already going home: the reserve changes nothing (recorded as ignored).
  MissionModes m = make(1);
  m.handle(Event::kStart, 0);
  m.handle(Event::kBatteryReserve, 1);
  const Transition again = m.handle(Event::kBatteryReserve, 2);
  EXPECT_EQ(again.to, Mode::kReturnHome);
  EXPECT_EQ(again.reason, Reason::kIgnoredEvent);
  EXPECT_EQ(m.ignored_events(), 1U);
}

TEST(MissionModes, FatalFaultLandsFromAnyFlyingModeIncludingReturnHome) {
  MissionModes m = make(2);
  m.handle(Event::kStart, 0);
  m.handle(Event::kBatteryReserve, 1);
  const Transition t = m.handle(Event::kFatalFault, 2);
  EXPECT_EQ(t.from, Mode::kReturnHome);
  EXPECT_EQ(t.to, Mode::kLand);
  EXPECT_EQ(t.reason, Reason::kFatalFault);
  EXPECT_EQ(m.handle(Event::kLanded, 3).to, Mode::kDone);
}

TEST(MissionModes, NoPathHomeLandsWhereItIs) {
  MissionModes m = make(1);
  m.handle(Event::kStart, 0);
  m.handle(Event::kBatteryReserve, 1);
  const Transition t = m.handle(Event::kNoPath, 2);
  EXPECT_EQ(t.to, Mode::kLand);
  EXPECT_EQ(t.reason, Reason::kNoPathHome);
}

TEST(MissionModes, EventsThatDoNotApplyAreCountedAndLoggedNotActedOn) {
  MissionModes m = make(2);
  const Transition before_start = m.handle(Event::kExplored, 0);
  EXPECT_EQ(before_start.to, Mode::kIdle);
  EXPECT_EQ(before_start.reason, Reason::kIgnoredEvent);
  EXPECT_EQ(m.handle(Event::kBatteryReserve, 0).to, Mode::kIdle);  // not flying: nothing to preempt
  m.handle(Event::kStart, 1);
  EXPECT_EQ(m.handle(Event::kTraversed, 2).to, Mode::kExplore);
  EXPECT_EQ(m.manholes_traversed(), 0U);
  EXPECT_EQ(m.ignored_events(), 3U);
  EXPECT_EQ(m.logged_transitions(), 4U);
  EXPECT_EQ(m.logged(3).event, Event::kTraversed);
  EXPECT_EQ(m.logged(3).reason, Reason::kIgnoredEvent);
}

TEST(MissionModes, LogKeepsTheNewestTransitionsWithoutAllocating) {
  MissionModes m = make(2, 3, /*log=*/4);
  m.handle(Event::kStart, 0);
  test::AllocationWindow window;
  for (int i = 1; i <= 10; ++i) m.handle(Event::kLanded, i);  // ignored in explore
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(m.total_transitions(), 11U);
  ASSERT_EQ(m.logged_transitions(), 4U);
  EXPECT_EQ(m.logged(0).stamp_ns, 7);
  EXPECT_EQ(m.logged(3).stamp_ns, 10);
}

TEST(MissionModes, ANewSortieAfterABatteryLandingGoesBackToTheUnfinishedCompartment) {
  MissionModes m = make(3);
  m.handle(Event::kStart, 0);
  m.handle(Event::kExplored, 1);
  m.handle(Event::kInspected, 2, row(3, 0).query());  // compartment 0 done, off to 1
  m.handle(Event::kManholeConfirmed, 3);
  m.handle(Event::kTraversed, 4);  // in 1
  m.handle(Event::kExplored, 5);   // 1 explored, inspection interrupted:
  m.handle(Event::kBatteryReserve, 6);
  m.handle(Event::kArrived, 7);
  m.handle(Event::kLanded, 8);
  ASSERT_TRUE(m.finished());
  EXPECT_TRUE(m.work_left());
  EXPECT_EQ(m.state(1), CompartmentState::kExplored);
  // From home (compartment 0): 1 is the nearest not finished, behind its wall.
  const Transition t = m.begin_sortie(9, row(3, 0).query());
  EXPECT_EQ(t.from, Mode::kDone);
  EXPECT_EQ(t.to, Mode::kManholeApproach);
  EXPECT_EQ(m.target_compartment(), 1);
  EXPECT_EQ(m.state(1), CompartmentState::kUnvisited);
  EXPECT_EQ(m.state(0), CompartmentState::kInspected);
  EXPECT_EQ(m.manholes_traversed(), 1U);
}

TEST(MissionModes, BeginSortieIsIgnoredWhenFlyingOrWhenNothingIsLeft) {
  MissionModes m = make(1);
  m.handle(Event::kStart, 0);
  EXPECT_EQ(m.begin_sortie(1, {}).reason, Reason::kIgnoredEvent);  // flying
  EXPECT_EQ(m.mode(), Mode::kExplore);
  m.handle(Event::kExplored, 2);
  m.handle(Event::kInspected, 3, row(1, 0).query());
  m.handle(Event::kArrived, 4);
  m.handle(Event::kLanded, 5);
  ASSERT_TRUE(m.finished());
  EXPECT_FALSE(m.work_left());
  EXPECT_EQ(m.begin_sortie(6, row(1, 0).query()).reason, Reason::kIgnoredEvent);
  EXPECT_TRUE(m.finished());
}

TEST(MissionModes, RestoreFromALogPutsTheMachineOnTheGroundReadyForASortie) {
  MissionModes m = make(3);
  const std::vector<CompartmentState> saved = {CompartmentState::kInspected, CompartmentState::kInspected,
                                               CompartmentState::kUnvisited};
  EXPECT_FALSE(m.restore(std::vector<CompartmentState>(2), 0));  // wrong size: refused, unchanged
  EXPECT_EQ(m.mode(), Mode::kIdle);
  ASSERT_TRUE(m.restore(saved, 1));
  EXPECT_TRUE(m.finished());
  EXPECT_EQ(m.inspected_count(), 2U);
  EXPECT_EQ(m.manholes_traversed(), 1U);
  const Transition t = m.begin_sortie(0, row(3, 0).query());
  EXPECT_EQ(t.to, Mode::kManholeApproach);
  EXPECT_EQ(m.target_compartment(), 2);
}

TEST(MissionModes, EveryModeEventAndReasonHasAName) {
  for (int i = 0; i <= static_cast<int>(Mode::kDone); ++i) EXPECT_STRNE(to_string(static_cast<Mode>(i)), "?");
  for (int i = 0; i <= static_cast<int>(Event::kLanded); ++i) EXPECT_STRNE(to_string(static_cast<Event>(i)), "?");
  for (int i = 1; i <= static_cast<int>(Reason::kIgnoredEvent); ++i) {
    EXPECT_STRNE(to_string(static_cast<Reason>(i)), "?");
  }
}

}  // namespace
}  // namespace ballast::mission
