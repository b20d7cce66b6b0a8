// Manhole traversal: approach, re-confirmation, alignment, the straight centred path, and abort.
#include "mission/manhole/traversal.hpp"

#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

constexpr TimeNs kScanNs = 100 * kNsPerMs;  // 10 Hz

OpeningCandidate opening(double width_m = 0.6, double height_m = 0.8) {
  OpeningCandidate c;
  c.centre_enu = Eigen::Vector3d(4.0, -1.0, 0.9);
  // A wall at 30° to the world axes: nothing in the traversal assumes axis-aligned walls.
  const double a = std::numbers::pi / 6.0;
  c.normal_enu = Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
  c.width_axis_enu = Eigen::Vector3d::UnitZ().cross(c.normal_enu);
  c.width_m = width_m;
  c.height_m = height_m;
  return c;
}

/// A pose `along` the normal from the opening's centre, offset sideways/vertically, yawed by `yaw_error_deg`.
Pose on_axis(const OpeningCandidate& o, double along_m, double lateral_m = 0.0, double vertical_m = 0.0,
             double yaw_error_deg = 0.0) {
  const Eigen::Vector3d p = o.centre_enu + along_m * o.normal_enu + lateral_m * o.width_axis_enu +
                            vertical_m * o.normal_enu.cross(o.width_axis_enu);
  return Pose::from_position_yaw(
      p, std::atan2(o.normal_enu.y(), o.normal_enu.x()) + yaw_error_deg * std::numbers::pi / 180.0);
}

/// Drives a traversal to the start of the through phase: arrive, three re-detections, align.
TimeNs to_through(ManholeTraversal& t, const OpeningCandidate& o) {
  TimeNs now = 0;
  EXPECT_EQ(t.begin(o, now), TraversalPhase::kApproach);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -3.0)), TraversalPhase::kApproach) << "not there yet";
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75)), TraversalPhase::kReconfirm);
  const std::vector<OpeningCandidate> seen = {o};
  for (int i = 0; i < 3; ++i) {
    t.observe(now += kScanNs, seen);
    t.update(now, on_axis(o, -1.75));
  }
  EXPECT_EQ(t.phase(), TraversalPhase::kAlign);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75, 0.0, 0.0, 20.0)), TraversalPhase::kAlign) << "yaw not aligned";
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75)), TraversalPhase::kThrough);
  return now;
}

TEST(ManholeTraversal, PlansAStraightCentredSlowPathAlongTheNormal) {
  const TraversalParams params;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  ASSERT_EQ(t.begin(o, 0), TraversalPhase::kApproach);
  EXPECT_LT((t.approach_pose().position - (o.centre_enu - 1.75 * o.normal_enu)).norm(), 1e-9);
  EXPECT_LT((t.exit_pose().position - (o.centre_enu + 1.75 * o.normal_enu)).norm(), 1e-9);
  EXPECT_NEAR(t.approach_pose().yaw_rad(), std::numbers::pi / 6.0, 1e-9);
  const auto path = t.through_path();
  ASSERT_GE(path.size(), 15U);
  EXPECT_LT((path.front().position_enu - t.approach_pose().position).norm(), 1e-9);
  EXPECT_LT((path.back().position_enu - t.exit_pose().position).norm(), 1e-9);
  for (std::size_t i = 0; i < path.size(); ++i) {
    const Eigen::Vector3d rel = path[i].position_enu - o.centre_enu;
    EXPECT_LT((rel - rel.dot(o.normal_enu) * o.normal_enu).norm(), 1e-9) << "waypoint " << i << " off the axis";
    EXPECT_NEAR(path[i].yaw_rad, std::numbers::pi / 6.0, 1e-12);
    EXPECT_DOUBLE_EQ(path[i].speed_mps, params.through_speed_mps);
    if (i > 0) {
      EXPECT_LE((path[i].position_enu - path[i - 1].position_enu).norm(), params.waypoint_spacing_m + 1e-9);
    }
  }
  EXPECT_LT(params.through_speed_mps, 1.0) << "slower than the nominal 1.0 m/s";
}

TEST(ManholeTraversal, BackOutLegsRegainTheAxisThenGoToTheStart) {
  const Eigen::Vector3d centre(4, -1, 0.9);
  const Eigen::Vector3d n(1, 0, 0);
  const Eigen::Vector3d start = centre - 1.75 * n;
  std::array<Eigen::Vector3d, 2> legs{};
  // In the opening, 0.05 m off sideways and 0.02 m high: onto the axis 0.25 m back, then to the start.
  ASSERT_EQ(back_out_legs(centre, n, centre + Eigen::Vector3d(0.1, 0.05, 0.02), start, 1.75, legs), 2U);
  EXPECT_LT((legs[0] - (centre - 0.15 * n)).norm(), 1e-12);
  EXPECT_LT((legs[1] - start).norm(), 1e-12);
  // Within 0.25 m of the start's plane: the axis point is the start itself (not beyond its plane).
  ASSERT_EQ(back_out_legs(centre, n, centre + Eigen::Vector3d(-1.6, 0.05, 0.0), start, 1.75, legs), 1U);
  EXPECT_LT((legs[0] - start).norm(), 1e-12);
  // Behind the start's plane already: straight to the start.
  ASSERT_EQ(back_out_legs(centre, n, centre + Eigen::Vector3d(-2.0, 0.3, 0.0), start, 1.75, legs), 1U);
  EXPECT_LT((legs[0] - start).norm(), 1e-12);
}

TEST(ManholeTraversal, FliesThroughWhenTrackingStaysInsideTheBudget) {
  ManholeTraversal t(TraversalParams{});
  const OpeningCandidate o = opening();
  TimeNs now = to_through(t, o);
  // Budget for 0.6 m and the 0.38 m robot: (0.6 − 0.38)/2 − 0.03 = 0.08 m. Wobble at 0.07 m.
  for (double along = -1.75; along < 1.5; along += 0.05) {  // done counts from 1.75 − 0.2 m
    const double lateral = 0.07 * std::sin(3.0 * along);
    t.update(now += kScanNs, on_axis(o, along, lateral, -0.05));
    ASSERT_EQ(t.phase(), TraversalPhase::kThrough) << "along " << along;
    EXPECT_NEAR(t.last_error().lateral_budget_m, 0.08, 1e-9);
  }
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 1.7)), TraversalPhase::kDone);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kNone);
}

TEST(ManholeTraversal, AbortsAndBacksOutStraightWhenTheTrackingErrorExceedsTheBudget) {
  const TraversalParams params;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  TimeNs now = to_through(t, o);
  t.update(now += kScanNs, on_axis(o, -0.5, 0.05));
  ASSERT_EQ(t.phase(), TraversalPhase::kThrough);
  const Pose stray = on_axis(o, -0.05, 0.09, 0.0);  // in the opening, 9 cm off: beyond the 8 cm budget
  EXPECT_EQ(t.update(now += kScanNs, stray), TraversalPhase::kBackOut);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kTrackingError);

  const auto back = t.back_out_path();
  ASSERT_GE(back.size(), 3U);
  EXPECT_LT((back.front().position_enu - stray.position).norm(), 1e-9);
  EXPECT_LT((back.back().position_enu - t.approach_pose().position).norm(), 1e-9);
  // Back along the normal and onto the axis: never forward, the offset only shrinking (towards the axis, away from
  // the near rim: a vehicle drifting sideways is pulled back, not left to drift on), on the axis from 0.25 m back.
  double last_along = 1.0;
  double last_lateral = 1.0;
  for (const TraversalWaypoint& w : back) {
    const Eigen::Vector3d rel = w.position_enu - o.centre_enu;
    const double along = rel.dot(o.normal_enu);
    const double lateral = rel.dot(o.width_axis_enu);
    EXPECT_LE(along, -0.05 + 1e-9);
    EXPECT_LE(along, last_along + 1e-9) << "moved towards the wall";
    EXPECT_LE(std::abs(lateral), last_lateral + 1e-9) << "moved away from the axis";
    EXPECT_GE(lateral, -1e-9) << "crossed the axis";
    if (along <= -0.05 - kBackOutRecentreM + 1e-9) {
      EXPECT_NEAR(lateral, 0.0, 1e-9) << "off the axis " << -along << " m in front of the wall";
    }
    last_along = along;
    last_lateral = std::abs(lateral);
    EXPECT_NEAR(w.yaw_rad, std::numbers::pi / 6.0, 1e-12) << "keeps facing the opening";
    EXPECT_DOUBLE_EQ(w.speed_mps, params.back_out_speed_mps);
  }
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.0, 0.09)), TraversalPhase::kBackOut);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75)), TraversalPhase::kAborted);
}

TEST(ManholeTraversal, VerticalErrorAndYawShrinkTheBudget) {
  ManholeTraversal t(TraversalParams{});
  const OpeningCandidate o = opening(0.6, 0.8);
  TimeNs now = to_through(t, o);
  // Vertical budget: (0.8 − 0.24)/2 − 0.03 = 0.25 m.
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 0.0, 0.0, -0.24)), TraversalPhase::kThrough);
  EXPECT_NEAR(t.last_error().vertical_budget_m, 0.25, 1e-9);
  // Yawed 10°, the 0.38 m square is 0.38·(cos 10° + sin 10°) = 0.440 m wide: budget 0.050 m.
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 0.0, 0.045, 0.0, 10.0)), TraversalPhase::kThrough);
  EXPECT_NEAR(t.last_error().lateral_budget_m, 0.5 * (0.6 - 0.38 * (std::cos(0.1745329) + std::sin(0.1745329))) - 0.03,
              1e-6);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 0.0, 0.06, 0.0, 10.0)), TraversalPhase::kBackOut);

  ManholeTraversal low(TraversalParams{});
  now = to_through(low, o);
  EXPECT_EQ(low.update(now += kScanNs, on_axis(o, 0.1, 0.0, 0.26)), TraversalPhase::kBackOut);
  EXPECT_EQ(low.abort_reason(), TraversalAbort::kTrackingError);
}

TEST(ManholeTraversal, DoesNotAbortOnceTheRobotHasClearedTheWall) {
  ManholeTraversal t(TraversalParams{});
  const OpeningCandidate o = opening();
  TimeNs now = to_through(t, o);
  // Rear clear: along > 0.19 + 0.1. Drifting sideways now is harmless; backing out would not be.
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 0.35, 0.25)), TraversalPhase::kThrough);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 1.6, 0.3)), TraversalPhase::kDone);
  // But the budget already holds before the front reaches the wall: 0.75 m + half the robot ahead of it.
  ManholeTraversal early(TraversalParams{});
  now = to_through(early, o);
  EXPECT_EQ(early.update(now += kScanNs, on_axis(o, -1.0, 0.12)), TraversalPhase::kThrough) << "not yet checked";
  EXPECT_EQ(early.update(now += kScanNs, on_axis(o, -0.9, 0.12)), TraversalPhase::kBackOut);
}

TEST(ManholeTraversal, AbortsWhenTheOpeningIsNotReconfirmedInTime) {
  TraversalParams params;
  params.reconfirm_timeout_s = 2.0;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  ASSERT_EQ(t.begin(o, 0), TraversalPhase::kApproach);
  TimeNs now = 10 * kNsPerS;  // the approach flight took 10 s: the budget starts on arrival
  ASSERT_EQ(t.update(now, on_axis(o, -1.75)), TraversalPhase::kReconfirm);
  OpeningCandidate elsewhere = o;  // another opening 0.5 m to the side: no re-confirmation
  elsewhere.centre_enu += 0.5 * o.width_axis_enu;
  const std::vector<OpeningCandidate> wrong = {elsewhere};
  for (int i = 0; i < 19; ++i) {
    t.observe(now += kScanNs,
              i % 2 == 0 ? std::span<const OpeningCandidate>(wrong) : std::span<const OpeningCandidate>{});
    ASSERT_EQ(t.update(now, on_axis(o, -1.75)), TraversalPhase::kReconfirm) << "scan " << i;
  }
  t.observe(now += 2 * kScanNs, {});  // 2.1 s after arrival
  EXPECT_EQ(t.update(now, on_axis(o, -1.75)), TraversalPhase::kBackOut);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kNotReconfirmed);
  ASSERT_FALSE(t.back_out_path().empty());
  EXPECT_LT((t.back_out_path().back().position_enu - t.approach_pose().position).norm(), 1e-9);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75)), TraversalPhase::kAborted);
}

TEST(ManholeTraversal, AbortsWhenTheScanBudgetRunsOut) {
  TraversalParams params;
  params.reconfirm_max_scans = 8;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  t.begin(o, 0);
  t.update(0, on_axis(o, -1.75));
  const std::vector<OpeningCandidate> seen = {o};
  TimeNs now = 0;
  for (int i = 0; i < 7; ++i) {
    t.observe(now += kNsPerMs, i == 3 ? std::span<const OpeningCandidate>(seen) : std::span<const OpeningCandidate>{});
    ASSERT_EQ(t.update(now, on_axis(o, -1.75)), TraversalPhase::kReconfirm);
  }
  t.observe(now += kNsPerMs, seen);  // 8 scans, 2 hits of 3
  EXPECT_EQ(t.update(now, on_axis(o, -1.75)), TraversalPhase::kBackOut);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kNotReconfirmed);
}

TEST(ManholeTraversal, RefinesTheOpeningAndPathFromTheReDetections) {
  ManholeTraversal t(TraversalParams{});
  const OpeningCandidate o = opening();
  t.begin(o, 0);
  t.update(0, on_axis(o, -1.75));
  OpeningCandidate better = o;  // seen from 1.75 m the centre is 6 cm to the side and 3 cm lower
  better.centre_enu += 0.06 * o.width_axis_enu - Eigen::Vector3d(0.0, 0.0, 0.03);
  better.width_m = 0.62;
  const std::vector<OpeningCandidate> seen = {better};
  for (int i = 0; i < 3; ++i) t.observe(kScanNs * (i + 1), seen);
  EXPECT_EQ(t.update(4 * kScanNs, on_axis(o, -1.75)), TraversalPhase::kAlign);
  EXPECT_LT((t.opening().centre_enu - better.centre_enu).norm(), 1e-9);
  EXPECT_NEAR(t.opening().width_m, 0.62, 1e-12);
  EXPECT_LT((t.approach_pose().position - (better.centre_enu - 1.75 * o.normal_enu)).norm(), 1e-9);
  EXPECT_LT((t.through_path().back().position_enu - (better.centre_enu + 1.75 * o.normal_enu)).norm(), 1e-9);
  // Still on the old axis, 6 cm off the refined one: half the budget (0.04 m) is not met, so no start yet.
  EXPECT_EQ(t.update(5 * kScanNs, on_axis(o, -1.75)), TraversalPhase::kAlign);
  EXPECT_EQ(t.update(6 * kScanNs, Pose::from_position_yaw(t.approach_pose().position, std::numbers::pi / 6.0)),
            TraversalPhase::kThrough);
}

TEST(ManholeTraversal, AbortsWhenAlignmentTimesOut) {
  TraversalParams params;
  params.align_timeout_s = 1.0;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  t.begin(o, 0);
  t.update(0, on_axis(o, -1.75));
  const std::vector<OpeningCandidate> seen = {o};
  for (int i = 0; i < 3; ++i) t.observe(0, seen);
  ASSERT_EQ(t.update(0, on_axis(o, -1.75)), TraversalPhase::kAlign);
  EXPECT_EQ(t.update(kNsPerS / 2, on_axis(o, -1.75, 0.1)), TraversalPhase::kAlign);
  EXPECT_EQ(t.update(kNsPerS + kNsPerMs, on_axis(o, -1.75, 0.1)), TraversalPhase::kBackOut);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kAlignTimeout);
}

TEST(ManholeTraversal, RefusesAnOpeningTheRobotDoesNotFit) {
  ManholeTraversal t(TraversalParams{});
  EXPECT_EQ(t.begin(opening(0.46, 0.8), 0), TraversalPhase::kAborted);  // 0.46 < 0.38 + 2 · 0.05
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kNoFit);
  EXPECT_EQ(t.begin(opening(0.5, 0.7), 0), TraversalPhase::kApproach);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kNone);
}

TEST(ManholeTraversal, DoesNotAllocateWhileRunningOrAborting) {
  ManholeTraversal t(TraversalParams{});
  const OpeningCandidate o = opening();
  const std::vector<OpeningCandidate> seen = {o};
  test::AllocationWindow window;
  AxisDistances fitted{1.6, 1.5};
  for (int run = 0; run < 5; ++run) {
    TimeNs now = 0;
    t.begin(o, now);
    t.set_axis_distances(AxisDistances{});  // clamped to the least: re-planned in the buffers
    t.set_axis_distances(fitted);
    fitted.approach_m = 1.75;
    t.update(now, on_axis(o, -1.75));
    for (int i = 0; i < 3; ++i) t.observe(now += kScanNs, seen);
    t.update(now, on_axis(o, -1.75));
    t.update(now += kScanNs, on_axis(o, -1.75));
    for (double along = -1.75; along < 0.0; along += 0.1)
      t.update(now += kScanNs, on_axis(o, along, run == 4 ? 0.1 : 0.0));
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kTrackingError);
}

TEST(ClearanceBudget, AKnownAxisFlownEitherWayIsCheckedOnlyInTheWallsZone) {
  // The rule a known passage is flown under (no traversal object: the opening and the heading are given).
  const TraversalParams p;
  const OpeningCandidate o = opening();
  const double yaw = std::atan2(o.normal_enu.y(), o.normal_enu.x());
  // 0.6 m opening, 0.38 m robot, 0.03 m margin: 0.08 m a side.
  const AxisError centred = axis_error(o, yaw, on_axis(o, -0.2), p);
  EXPECT_NEAR(centred.lateral_budget_m, 0.08, 1e-9);
  EXPECT_FALSE(outside_clearance_budget(centred, p));
  EXPECT_TRUE(outside_clearance_budget(axis_error(o, yaw, on_axis(o, -0.2, 0.09), p), p)) << "off across";
  EXPECT_TRUE(outside_clearance_budget(axis_error(o, yaw, on_axis(o, 0.1, 0.0, -0.27), p), p))
      << "too low: (0.8 - 0.24) / 2 - 0.03 = 0.25 m up or down";
  EXPECT_FALSE(outside_clearance_budget(axis_error(o, yaw, on_axis(o, -1.5, 0.3), p), p))
      << "well in front of the wall: not yet in its zone";
  EXPECT_FALSE(outside_clearance_budget(axis_error(o, yaw, on_axis(o, 0.6, 0.3), p), p)) << "through and clear";
  EXPECT_TRUE(in_wall_zone(centred, p));
  EXPECT_FALSE(in_wall_zone(axis_error(o, yaw, on_axis(o, -1.5), p), p));
  EXPECT_FALSE(in_wall_zone(axis_error(o, yaw, on_axis(o, 0.6), p), p));
  // Backwards (the way home): the opening's normal reversed, the heading turned round. A pose 0.2 m on the
  // far side is 0.2 m in front of the wall in that direction, and 0.09 m across is out of the budget there too.
  OpeningCandidate back = o;
  back.normal_enu = -o.normal_enu;
  const double back_yaw = yaw + std::numbers::pi;
  const Pose far_side = Pose::from_position_yaw(o.centre_enu + 0.2 * o.normal_enu + 0.09 * o.width_axis_enu, back_yaw);
  const AxisError e = axis_error(back, back_yaw, far_side, p);
  EXPECT_NEAR(e.along_m, -0.2, 1e-9);
  EXPECT_NEAR(std::abs(e.lateral_m), 0.09, 1e-9);
  EXPECT_NEAR(e.yaw_error_rad, 0.0, 1e-9);
  EXPECT_TRUE(outside_clearance_budget(e, p));
  // The traversal object applies the same rule to its own opening.
  ManholeTraversal t(p);
  t.begin(o, 0);
  const AxisError same = t.axis_error(on_axis(o, -0.2, 0.05, 0.02, 3.0));
  const AxisError free_fn = axis_error(o, yaw, on_axis(o, -0.2, 0.05, 0.02, 3.0), p);
  EXPECT_EQ(same.lateral_m, free_fn.lateral_m);
  EXPECT_EQ(same.lateral_budget_m, free_fn.lateral_budget_m);
  EXPECT_EQ(same.vertical_budget_m, free_fn.vertical_budget_m);
}

/// The map along the opening's axis as fit_axis_distances sees it: a slab across the axis `from`–`to` m along the
/// normal (negative: in front of the wall), which a stop (a box of half length `stop_half_m`) or a leg (the robot
/// box, `leg_half_m`) must not overlap.
struct AxisSlab {
  OpeningCandidate o;
  double from_m = 0.0;
  double to_m = 0.0;
  double stop_half_m = 0.3;
  double leg_half_m = 0.24;
  double along(const Eigen::Vector3d& p) const { return (p - o.centre_enu).dot(o.normal_enu); }
  bool overlaps(double lo, double hi) const { return hi > from_m && lo < to_m; }
  AxisStopFree stop() const {
    return [this](const Eigen::Vector3d& p) { return !overlaps(along(p) - stop_half_m, along(p) + stop_half_m); };
  }
  AxisLegFree leg() const {
    return [this](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
      return !overlaps(std::min(along(a), along(b)) - leg_half_m, std::max(along(a), along(b)) + leg_half_m);
    };
  }
};

TEST(TraversalAxisFit, NothingOnTheAxisKeepsTheNominalDistances) {
  const TraversalParams p;
  AxisSlab far{opening(), 3.0, 3.2};  // beyond both ends and their boxes
  const AxisDistances d = fit_axis_distances(far.o, p, far.stop(), far.leg());
  EXPECT_DOUBLE_EQ(d.approach_m, 1.75);
  EXPECT_DOUBLE_EQ(d.exit_m, 1.75);
  EXPECT_FALSE(d.approach_shortened || d.exit_shortened || d.blocked());
}

TEST(TraversalAxisFit, AWebFrameBeyondTheWallMovesTheExitInFrontOfIt) {
  // A web frame 1.92–1.93 m behind the wall (as in a random layout's K4): the exit's turning box (0.3 m half
  // length) at 1.75 m reaches it. The largest exit on the 0.05 m walk whose box stays clear: 1.6 m.
  const TraversalParams p;
  AxisSlab web{opening(), 1.92, 1.93};
  const AxisDistances d = fit_axis_distances(web.o, p, web.stop(), web.leg());
  EXPECT_NEAR(d.exit_m, 1.6, 1e-9);
  EXPECT_TRUE(d.exit_shortened);
  EXPECT_DOUBLE_EQ(d.approach_m, 1.75);
  EXPECT_FALSE(d.approach_shortened || d.blocked());
  // In front of the wall, the same: the approach point moves towards the wall.
  AxisSlab in_front{opening(), -1.93, -1.92};
  const AxisDistances a = fit_axis_distances(in_front.o, p, in_front.stop(), in_front.leg());
  EXPECT_NEAR(a.approach_m, 1.6, 1e-9);
  EXPECT_TRUE(a.approach_shortened);
  EXPECT_FALSE(a.exit_shortened || a.blocked());
}

TEST(TraversalAxisFit, StructureAcrossTheWholeLegBlocksThatSideNamingIt) {
  const TraversalParams p;
  // 0.5 m behind the wall: every exit leg (from the wall's zone, 0.29 m, on) meets it, even the least exit (0.49 m).
  AxisSlab behind{opening(), 0.5, 0.52};
  const AxisDistances d = fit_axis_distances(behind.o, p, behind.stop(), behind.leg());
  EXPECT_TRUE(d.exit_blocked);
  EXPECT_FALSE(d.approach_blocked);
  EXPECT_TRUE(d.blocked());
  // 1.2 m in front: the approach can come no closer than the robot's length + check_ahead_m (1.13 m).
  AxisSlab in_front{opening(), -1.2, -1.18};
  const AxisDistances a = fit_axis_distances(in_front.o, p, in_front.stop(), in_front.leg());
  EXPECT_TRUE(a.approach_blocked);
  EXPECT_FALSE(a.exit_blocked);
  // The least distances are tried even where the 0.05 m walk would step past them (1.75 − 0.05 k skips 1.13): a
  // slab that leaves only the least exit free (its stop box 0.3 m: 1.13 + 0.3 = 1.43 < 1.435; at 1.15 m it would
  // reach 1.45). The least exit is the least approach: a known passage flown back starts at the exit.
  AxisSlab tight{opening(), 1.435, 1.46};
  const AxisDistances t = fit_axis_distances(tight.o, p, tight.stop(), tight.leg());
  EXPECT_FALSE(t.blocked());
  EXPECT_NEAR(t.exit_m, p.robot.length_m + p.check_ahead_m, 1e-9);
}

TEST(TraversalAxisFit, AnExitStopThatIsNeverFreeKeepsTheLongestFreeLegAnApproachOneIsBlocked) {
  const TraversalParams p;
  AxisSlab web{opening(), 1.92, 1.93};
  const AxisStopFree never = [](const Eigen::Vector3d&) { return false; };
  const AxisDistances d = fit_axis_distances(web.o, p, never, web.leg());
  EXPECT_NEAR(d.exit_m, 1.65, 1e-9) << "the leg's box (0.24 m) clears the web from 1.68 m down";
  EXPECT_FALSE(d.exit_blocked) << "the robot reaches the exit at the through heading";
  EXPECT_TRUE(d.approach_blocked) << "it turns at the approach point";
}

TEST(TraversalAxisFit, TheLegsStartWhereTheCallerSaysTheWallsVoxelsEnd) {
  const TraversalParams p;
  // A "slab" that is the wall plate's voxels, 0.1 m thick either side of the plane: the legs from the wall's zone
  // (0.29 m behind) with a 0.24 m box reach into it; from the caller's keep-out (0.4 m) they do not.
  AxisSlab plate{opening(), -0.1, 0.1};
  EXPECT_TRUE(fit_axis_distances(plate.o, p, plate.stop(), plate.leg()).exit_blocked);
  const AxisDistances d = fit_axis_distances(plate.o, p, plate.stop(), plate.leg(), 0.4);
  EXPECT_FALSE(d.blocked());
  EXPECT_DOUBLE_EQ(d.exit_m, 1.75);
}

TEST(ManholeTraversal, FliesTheFittedDistancesAndAbortsOnABlockedAxis) {
  const TraversalParams params;
  ManholeTraversal t(params);
  const OpeningCandidate o = opening();
  TimeNs now = 0;
  ASSERT_EQ(t.begin(o, now), TraversalPhase::kApproach);
  AxisDistances fitted{1.5, 1.2};
  fitted.approach_shortened = fitted.exit_shortened = true;
  t.set_axis_distances(fitted);
  EXPECT_LT((t.approach_pose().position - (o.centre_enu - 1.5 * o.normal_enu)).norm(), 1e-9);
  EXPECT_LT((t.exit_pose().position - (o.centre_enu + 1.2 * o.normal_enu)).norm(), 1e-9);
  ASSERT_FALSE(t.through_path().empty());
  EXPECT_LT((t.through_path().front().position_enu - t.approach_pose().position).norm(), 1e-9);
  EXPECT_LT((t.through_path().back().position_enu - t.exit_pose().position).norm(), 1e-9);
  // Arrival, alignment and done at the fitted points; the old 1.75 m approach is no longer "there".
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.75)), TraversalPhase::kApproach);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.5)), TraversalPhase::kReconfirm);
  const std::vector<OpeningCandidate> seen = {o};
  for (int i = 0; i < 3; ++i) {
    t.observe(now += kScanNs, seen);
    t.update(now, on_axis(o, -1.5));
  }
  ASSERT_EQ(t.phase(), TraversalPhase::kAlign) << "the re-detections keep the fitted distances";
  EXPECT_LT((t.approach_pose().position - (o.centre_enu - 1.5 * o.normal_enu)).norm(), 1e-9);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, -1.5)), TraversalPhase::kThrough);
  // Once through is flown the distances are the path's: a later fit is ignored.
  t.set_axis_distances(AxisDistances{1.75, 1.75});
  EXPECT_LT((t.exit_pose().position - (o.centre_enu + 1.2 * o.normal_enu)).norm(), 1e-9);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 0.9)), TraversalPhase::kThrough);
  EXPECT_EQ(t.update(now += kScanNs, on_axis(o, 1.05)), TraversalPhase::kDone) << "within 0.2 m of the 1.2 m exit";

  // Out-of-range distances are clamped to what the checks need; a blocked side aborts where the robot is,
  // with nothing to back out of.
  ASSERT_EQ(t.begin(o, now), TraversalPhase::kApproach);
  t.set_axis_distances(AxisDistances{0.2, 9.0});
  EXPECT_NEAR(t.axis_distances().approach_m, params.robot.length_m + params.check_ahead_m, 1e-12);
  EXPECT_NEAR(t.axis_distances().exit_m, 1.75, 1e-12);
  AxisDistances blocked{1.75, 1.75};
  blocked.exit_blocked = true;
  t.set_axis_distances(blocked);
  EXPECT_EQ(t.phase(), TraversalPhase::kAborted);
  EXPECT_EQ(t.abort_reason(), TraversalAbort::kAxisBlocked);
  EXPECT_TRUE(t.back_out_path().empty());
  EXPECT_NE(std::string(to_string(TraversalAbort::kAxisBlocked)).find("axis"), std::string::npos);
}

TEST(TraversalParams, BadValuesNameTheField) {
  EXPECT_TRUE(TraversalParams{}.validate().ok());
  TraversalParams p;
  p.through_speed_mps = 0.0;
  EXPECT_NE(p.validate().error().message.find("through_speed_mps"), std::string::npos);
  p = {};
  p.approach_distance_m = 0.5;
  EXPECT_NE(p.validate().error().message.find("approach_distance_m"), std::string::npos);
  p = {};
  p.reconfirm_max_scans = 1;
  EXPECT_NE(p.validate().error().message.find("reconfirm_max_scans"), std::string::npos);
  p = {};
  p.exit_distance_m = 0.3;  // done within 0.2 m of it would come with the rear still in the wall
  EXPECT_NE(p.validate().error().message.find("exit_distance_m"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission
