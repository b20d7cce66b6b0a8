// DTW, the direction similarity Z, the exploration gain Λ_VE and the path post-processing (truncation,
// shortcutting, corner smoothing) against hand-computed values and an independent clearance check.
#include "mission/explore/path_ops.hpp"

#include <array>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

using Eigen::Vector3d;
using Points = std::vector<Vector3d>;

double dtw(const Points& a, const Points& b) {
  std::vector<double> scratch(2 * (b.size() + 1));
  return dtw_distance(a, b, scratch);
}

double similarity(const Points& sigma, const Vector3d& direction, double step = 0.25) {
  std::vector<Vector3d> points(256);
  std::vector<double> scratch(260);
  return direction_similarity(sigma, direction, step, points, scratch);
}

TEST(Dtw, IsZeroForIdenticalSequences) {
  const Points a{{0, 0, 0}, {1, 0, 0}, {1, 2, 0}};
  EXPECT_DOUBLE_EQ(dtw(a, a), 0.0);
}

TEST(Dtw, MatchesAHandComputedAlignment) {
  // 1-D: a = 0, 1, 2 against b = 0, 2. Best alignment (0,0) (1,0) (2,2) or (0,0) (1,2) (2,2): cost 1.
  const Points a{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const Points b{{0, 0, 0}, {2, 0, 0}};
  EXPECT_DOUBLE_EQ(dtw(a, b), 1.0);
  EXPECT_DOUBLE_EQ(dtw(b, a), 1.0);  // symmetric for the Euclidean cost
}

TEST(Dtw, HandlesEmptySequences) {
  const Points a{{0, 0, 0}};
  EXPECT_DOUBLE_EQ(dtw({}, {}), 0.0);
  EXPECT_TRUE(std::isinf(dtw(a, {})));
  EXPECT_TRUE(std::isinf(dtw({}, a)));
}

TEST(Resample, PlacesPointsAtTheStepAndKeepsTheEnd) {
  std::array<Vector3d, 16> out{};
  const Points straight{{0, 0, 0}, {1.1, 0, 0}};
  ASSERT_EQ(resample_polyline(straight, 0.25, out), 6U);  // 0, .25, .5, .75, 1.0, 1.1
  EXPECT_NEAR(out[4].x(), 1.0, 1e-12);
  EXPECT_NEAR(out[5].x(), 1.1, 1e-12);
  const Points bent{{0, 0, 0}, {0.5, 0, 0}, {0.5, 0.5, 0}};
  ASSERT_EQ(resample_polyline(bent, 0.25, out), 5U);
  EXPECT_TRUE(out[2].isApprox(Vector3d(0.5, 0, 0)));
  EXPECT_TRUE(out[3].isApprox(Vector3d(0.5, 0.25, 0)));
  EXPECT_EQ(resample_polyline(Points{{1, 2, 3}}, 0.25, out), 1U);
}

TEST(DirectionSimilarity, IsZeroAlongTheDirectionAndGrowsWithTheTurn) {
  const Points forward{{0, 0, 1}, {1, 0, 1}, {2, 0, 1}};
  const Points sideways{{0, 0, 1}, {0, 1, 1}, {0, 2, 1}};
  const Points backward{{0, 0, 1}, {-1, 0, 1}, {-2, 0, 1}};
  const Vector3d east(1, 0, 0);
  EXPECT_NEAR(similarity(forward, east), 0.0, 1e-12);
  const double z_side = similarity(sideways, east);
  const double z_back = similarity(backward, east);
  EXPECT_GT(z_side, 0.5);
  EXPECT_GT(z_back, z_side);
  // No direction (the first iteration): no penalty.
  EXPECT_DOUBLE_EQ(similarity(backward, Vector3d::Zero()), 0.0);
}

TEST(DirectionSimilarity, IsNearlyIndependentOfThePathLength) {
  // Normalised by L²: DTW sums ≈ L / step aligned distances that each scale with L, so the same shape at twice the
  // size scores almost the same (the one sample more than L / step makes short paths score a little higher) and long
  // and short paths compete on their direction, not their length.
  const Points l_shape{{0, 0, 1}, {1, 0, 1}, {1, 1, 1}};
  Points twice;
  for (const Vector3d& p : l_shape) twice.push_back(Vector3d(0, 0, 1) + 2.0 * (p - Vector3d(0, 0, 1)));
  const double z1 = similarity(l_shape, {1, 0, 0});
  const double z2 = similarity(twice, {1, 0, 0});
  EXPECT_GT(z1, 0.0);
  EXPECT_NEAR(z2 / z1, 1.0, 0.15);
}

TEST(DirectionSimilarity, DistinguishesDirectionsWhereACollapsedReferenceCannot) {
  // GBPlanner's reference collapsed to the path's first point: every straight path of the same length is then
  // equally "similar", whatever its direction. The straight reference of the same length tells them apart.
  const Points forward{{0, 0, 1}, {2, 0, 1}};
  const Points backward{{0, 0, 1}, {-2, 0, 1}};
  auto collapsed = [](const Points& sigma) {
    std::vector<Vector3d> samples(64);
    const std::size_t n = resample_polyline(sigma, 0.25, samples);
    samples.resize(n);
    const Points reference(n, sigma.front());
    const double length = polyline_length_m(sigma);
    return dtw(samples, reference) / (length * length);
  };
  EXPECT_DOUBLE_EQ(collapsed(forward), collapsed(backward));
  EXPECT_LT(similarity(forward, {1, 0, 0}), similarity(backward, {1, 0, 0}));
}

TEST(DirectionSimilarity, ResamplesCoarserWhenTheBuffersAreSmall) {
  const Points longpath{{0, 0, 0}, {0, 20, 0}};
  std::vector<Vector3d> points(8);
  std::vector<double> scratch(10);
  const double z = direction_similarity(longpath, {1, 0, 0}, 0.25, points, scratch);
  EXPECT_TRUE(std::isfinite(z));
  EXPECT_GT(z, 0.0);
}

TEST(ExplorationGain, MatchesTheFormula) {
  const std::array<double, 3> gains{10.0, 20.0, 30.0};
  const std::array<double, 3> dist{0.0, 1.0, 2.0};
  const double z = 2.0;
  const double want = std::exp(-0.1 * z) * (10.0 + 20.0 * std::exp(-0.04) + 30.0 * std::exp(-0.08));
  EXPECT_DOUBLE_EQ(exploration_gain(gains, dist, z, 0.1, 0.04), want);
  // ζ = μ = 0: the plain sum.
  EXPECT_DOUBLE_EQ(exploration_gain(gains, dist, z, 0.0, 0.0), 60.0);
}

TEST(Truncate, CutsAtTheMaximumLength) {
  const Points p{{0, 0, 0}, {2, 0, 0}, {2, 2, 0}};
  std::array<Vector3d, 8> out{};
  ASSERT_EQ(truncate_polyline(p, 3.0, out), 3U);
  EXPECT_TRUE(out[2].isApprox(Vector3d(2, 1, 0)));
  ASSERT_EQ(truncate_polyline(p, 5.0, out), 3U);
  EXPECT_TRUE(out[2].isApprox(Vector3d(2, 2, 0)));
  ASSERT_EQ(truncate_polyline(p, 2.0, out), 2U);  // exactly at a vertex: no zero-length tail
  EXPECT_NEAR(polyline_length_m({out.data(), 2}), 2.0, 1e-12);
}

class PathSmoothing : public ::testing::Test {
 protected:
  void SetUp() override { test::paint_world(map_, world_); }
  test::explore::BoxWorld world_ = test::explore::pillar_room();
  map::VoxelMap map_ = test::make_map(test::explore::room_map_config(world_, 0.1));
  map::RobotBox robot_{};  // 0.38 × 0.38 × 0.24 m + 0.1 m margin
};

/// Points every `step` along the polyline (its vertices included).
Points densify(const Points& p, double step) {
  Points out{p.front()};
  for (std::size_t i = 1; i < p.size(); ++i) {
    const Vector3d d = p[i] - p[i - 1];
    const int n = static_cast<int>(std::ceil(d.norm() / step));
    for (int k = 1; k <= n; ++k) out.push_back(p[i - 1] + d * (static_cast<double>(k) / n));
  }
  return out;
}

TEST_F(PathSmoothing, ShortcutKeepsOnlyTheCornerTheObstacleForces) {
  // Round the pillar ([2.6, 3.2] × [1.4, 2.0]) from below-left to above-right via its lower-right side.
  const Points around = densify({{1.0, 0.7, 1.5}, {3.6, 0.7, 1.5}, {3.6, 3.0, 1.5}}, 0.2);
  ASSERT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, around));
  Points out(around.size());
  const std::size_t n = shortcut_polyline(map_, robot_, around, out);
  out.resize(n);
  EXPECT_LT(n, around.size());
  EXPECT_GE(n, 3U);  // the straight line through the pillar is not free
  EXPECT_TRUE(out.front().isApprox(around.front()));
  EXPECT_TRUE(out.back().isApprox(around.back()));
  EXPECT_LE(polyline_length_m(out), polyline_length_m(around) + 1e-9);
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, out));
}

TEST_F(PathSmoothing, ShortcutOfAFreeStraightRunIsTwoPoints) {
  const Points run = densify({{0.6, 0.6, 1.0}, {2.0, 0.6, 1.2}, {2.0, 0.7, 1.4}}, 0.1);
  Points out(run.size());
  EXPECT_EQ(shortcut_polyline(map_, robot_, run, out), 2U);
}

TEST_F(PathSmoothing, SmoothingCutsFreeCornersAndNeverLosesClearance) {
  const Points corner{{0.8, 0.6, 1.5}, {2.0, 0.6, 1.5}, {2.0, 3.0, 1.5}};
  for (const double f : {0.1, 0.25, 0.5}) {
    Points out(2 * corner.size());
    const std::size_t n = smooth_corners(map_, robot_, corner, f, out);
    out.resize(n);
    EXPECT_EQ(n, 4U) << "fraction " << f;  // the corner was cut
    EXPECT_LT(polyline_length_m(out), polyline_length_m(corner));
    EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, out)) << "fraction " << f;
  }
}

TEST_F(PathSmoothing, SmoothingKeepsACornerThatHugsTheObstacle) {
  // Up the pillar's left side and round its top-left corner, 0.31–0.33 m from its faces (the box needs 0.29).
  const Points hug{{2.29, 0.6, 1.5}, {2.29, 2.31, 1.5}, {3.6, 2.31, 1.5}};
  ASSERT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, hug));
  for (const double f : {0.1, 0.25, 0.5}) {
    Points out(2 * hug.size());
    const std::size_t n = smooth_corners(map_, robot_, hug, f, out);
    out.resize(n);
    EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, out)) << "fraction " << f;
  }
  Points out(2 * hug.size());
  const std::size_t n = smooth_corners(map_, robot_, hug, 0.5, out);
  ASSERT_EQ(n, 3U);  // the chord would cut through the pillar's corner
  EXPECT_TRUE(out[1].isApprox(hug[1]));
}

TEST_F(PathSmoothing, UnknownSpaceIsNotFree) {
  // Make a slab across the room unknown (as if never seen): a path through it is not free, and shortcutting a path
  // that goes round it never cuts through it.
  map::VoxelMap m = test::make_map(test::explore::room_map_config(world_, 0.1));
  test::paint_world(m, world_);
  map::VoxelMap unknown_slab = test::make_map(test::explore::room_map_config(world_, 0.1));
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Vector3d c = m.grid().center_of(v);
    if (c.x() > 1.4 && c.x() < 1.8 && c.z() < 2.2) continue;  // stays unknown in the copy below
    unknown_slab.set_log_odds(v, m.log_odds(v));
  }
  const Points through{{0.8, 1.0, 1.0}, {2.4, 1.0, 1.0}};
  EXPECT_FALSE(polyline_free(unknown_slab, robot_, through));
  const Points over = densify({{0.8, 1.0, 1.0}, {0.8, 1.0, 2.6}, {2.4, 1.0, 2.6}, {2.4, 1.0, 1.0}}, 0.2);
  ASSERT_TRUE(polyline_free(unknown_slab, robot_, over));
  Points out(over.size());
  const std::size_t n = shortcut_polyline(unknown_slab, robot_, over, out);
  out.resize(n);
  EXPECT_GE(n, 3U);
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(unknown_slab, robot_, out));
}

}  // namespace
}  // namespace ballast::mission
