// Confirmation of manhole detections over scans, and the choice of the manhole to fly through.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "mission/manhole/manhole_tracker.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

OpeningCandidate candidate(const Eigen::Vector3d& centre, double width_m = 0.6, double height_m = 0.8) {
  OpeningCandidate c;
  c.centre_enu = centre;
  c.normal_enu = Eigen::Vector3d::UnitX();
  c.width_axis_enu = Eigen::Vector3d::UnitY();
  c.width_m = width_m;
  c.height_m = height_m;
  return c;
}

DetectionReport report_with(const std::vector<OpeningCandidate>& candidates) {
  DetectionReport r;
  r.status = DetectionStatus::kOk;
  r.candidates = candidates;
  return r;
}

TEST(ManholeTracker, ConfirmsAfterTheConfiguredNumberOfConsistentHits) {
  ManholeTrackerParams params;
  params.confirm_hits = 4;
  ManholeTracker tracker(params);
  const Eigen::Vector3d centre(5.0, 1.0, 0.9);
  for (int i = 0; i < 4; ++i) {
    const std::vector<OpeningCandidate> c = {candidate(centre + Eigen::Vector3d(0.0, 0.01 * (i % 2), 0.0))};
    tracker.update(report_with(c));
    ASSERT_EQ(tracker.tracks().size(), 1U);
    EXPECT_EQ(tracker.tracks()[0].hits, static_cast<std::uint32_t>(i + 1));
    EXPECT_EQ(tracker.tracks()[0].confirmed, i == 3) << "after hit " << i + 1;
  }
}

TEST(ManholeTracker, DoesNotConfirmDetectionsThatDisagree) {
  ManholeTracker tracker(ManholeTrackerParams{});
  const Eigen::Vector3d centre(5.0, 1.0, 0.9);
  for (int i = 0; i < 12; ++i) {  // jumps of ±0.07 m: inside the 0.15 m association gate, beyond the 0.05 m spread
    const std::vector<OpeningCandidate> c = {candidate(centre + Eigen::Vector3d(0.0, i % 2 == 0 ? 0.07 : -0.07, 0.0))};
    tracker.update(c);
  }
  ASSERT_EQ(tracker.tracks().size(), 1U);
  EXPECT_EQ(tracker.tracks()[0].hits, 12U);
  EXPECT_GT(tracker.tracks()[0].centre_spread_m, 0.06);
  EXPECT_FALSE(tracker.tracks()[0].confirmed);
}

TEST(ManholeTracker, AveragesNoisyDetectionsIntoABetterEstimate) {
  ManholeTracker tracker(ManholeTrackerParams{});
  const Eigen::Vector3d truth(5.0, 1.0, 0.9);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 0.015);
  double single_error_sum = 0.0;
  const int n = 16;
  for (int i = 0; i < n; ++i) {
    OpeningCandidate c =
        candidate(truth + Eigen::Vector3d(0.0, noise(rng), noise(rng)), 0.6 + noise(rng), 0.8 + noise(rng));
    c.normal_enu = (Eigen::Vector3d::UnitX() + Eigen::Vector3d(0.0, 0.02 * noise(rng) / 0.015, 0.0)).normalized();
    single_error_sum += (c.centre_enu - truth).norm();
    tracker.update(std::vector<OpeningCandidate>{c});
  }
  const OpeningTrack& t = tracker.tracks()[0];
  EXPECT_TRUE(t.confirmed);
  EXPECT_LT((t.estimate.centre_enu - truth).norm(), 0.5 * single_error_sum / n);
  EXPECT_NEAR(t.estimate.width_m, 0.6, 0.01);
  EXPECT_NEAR(t.estimate.normal_enu.norm(), 1.0, 1e-12);
  EXPECT_NEAR(t.centre_spread_m, 0.015 * std::sqrt(2.0), 0.01);
}

TEST(ManholeTracker, DropsATrackAfterMissedScansOfTheWallOnly) {
  ManholeTrackerParams params;
  params.max_misses = 3;
  ManholeTracker tracker(params);
  const std::vector<OpeningCandidate> seen = {candidate(Eigen::Vector3d(1.0, 2.0, 1.0))};
  for (int i = 0; i < 3; ++i) tracker.update(seen);
  ASSERT_TRUE(tracker.tracks()[0].confirmed);

  DetectionReport no_wall;
  no_wall.status = DetectionStatus::kNoWall;  // the robot looked elsewhere: no evidence either way
  for (int i = 0; i < 10; ++i) tracker.update(no_wall);
  ASSERT_EQ(tracker.tracks().size(), 1U);
  EXPECT_EQ(tracker.tracks()[0].misses, 0U);

  const std::vector<OpeningCandidate> empty;
  for (int i = 0; i < 3; ++i) tracker.update(report_with(empty));
  ASSERT_EQ(tracker.tracks().size(), 1U);
  EXPECT_EQ(tracker.tracks()[0].misses, 3U);
  tracker.update(report_with(empty));
  EXPECT_TRUE(tracker.tracks().empty());
}

TEST(ManholeTracker, KeepsSeparateTracksAndCountsOverflow) {
  ManholeTrackerParams params;
  params.max_tracks = 2;
  ManholeTracker tracker(params);
  const std::vector<OpeningCandidate> three = {candidate(Eigen::Vector3d(0, 0, 1)),
                                               candidate(Eigen::Vector3d(0, 1.0, 1)),
                                               candidate(Eigen::Vector3d(0, 2.0, 1))};
  tracker.update(three);
  tracker.update(three);
  ASSERT_EQ(tracker.tracks().size(), 2U);
  EXPECT_EQ(tracker.tracks()[0].hits, 2U);
  EXPECT_EQ(tracker.tracks()[1].hits, 2U);
  EXPECT_NEAR(tracker.tracks()[1].estimate.centre_enu.y(), 1.0, 1e-12);
  EXPECT_EQ(tracker.dropped_for_capacity(), 2U);
  // A candidate of another size at the same place is another opening.
  ManholeTracker sizes(ManholeTrackerParams{});
  sizes.update(std::vector<OpeningCandidate>{candidate(Eigen::Vector3d(0, 0, 1), 0.6, 0.8)});
  sizes.update(std::vector<OpeningCandidate>{candidate(Eigen::Vector3d(0, 0, 1), 0.6, 1.3)});
  EXPECT_EQ(sizes.tracks().size(), 2U);
}

TEST(ManholeTracker, DoesNotAllocateWhenUpdating) {
  ManholeTracker tracker(ManholeTrackerParams{});
  const std::vector<OpeningCandidate> two = {candidate(Eigen::Vector3d(0, 0, 1)),
                                             candidate(Eigen::Vector3d(0, 1.0, 1))};
  const std::vector<OpeningCandidate> empty;
  test::AllocationWindow window;
  for (int i = 0; i < 100; ++i)
    tracker.update(i % 10 < 7 ? std::span<const OpeningCandidate>(two) : std::span<const OpeningCandidate>(empty));
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_EQ(tracker.tracks().size(), 2U);
}

TEST(ChooseManhole, PicksTheConfirmedOpeningNearestTheNextCompartmentThatTheRobotFits) {
  ManholeTracker tracker(ManholeTrackerParams{});
  const std::vector<OpeningCandidate> seen = {
      candidate(Eigen::Vector3d(0, -1.2, 0.9), 0.6, 0.8),  // fits, farther
      candidate(Eigen::Vector3d(0, 0.0, 0.9), 0.42, 0.6),  // nearest, but 0.42 < 0.38 + 2·0.05
      candidate(Eigen::Vector3d(0, 0.9, 0.9), 0.5, 0.7),   // fits, nearer than the first
  };
  const Eigen::Vector3d next_centre(2.4, 0.0, 1.5);
  const RobotClearance robot;
  for (int i = 0; i < 2; ++i) tracker.update(seen);
  EXPECT_FALSE(choose_manhole(tracker.tracks(), next_centre, robot).has_value()) << "nothing confirmed yet";
  tracker.update(seen);
  const auto chosen = choose_manhole(tracker.tracks(), next_centre, robot);
  ASSERT_TRUE(chosen.has_value());
  EXPECT_NEAR(tracker.tracks()[*chosen].estimate.centre_enu.y(), 0.9, 1e-9);
  RobotClearance small_robot;
  small_robot.width_m = 0.3;
  const auto for_small = choose_manhole(tracker.tracks(), next_centre, small_robot);
  ASSERT_TRUE(for_small.has_value());
  EXPECT_NEAR(tracker.tracks()[*for_small].estimate.centre_enu.y(), 0.0, 1e-9);
}

TEST(ManholeTrackerParams, BadValuesNameTheField) {
  EXPECT_TRUE(ManholeTrackerParams{}.validate().ok());
  ManholeTrackerParams p;
  p.confirm_hits = 0;
  EXPECT_NE(p.validate().error().message.find("confirm_hits"), std::string::npos);
  p = {};
  p.gate_centre_m = -0.1;
  EXPECT_NE(p.validate().error().message.find("gate_centre_m"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission
