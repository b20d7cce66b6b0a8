// The global graph G_G on a known pillar room: sub-sampled poses, routes home / to a point / into a box that stay
// clear of occupied and unknown space (checked independently), stale edges, and the battery-aware homing rule.
#include "mission/explore/global_graph.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "mission/explore/path_ops.hpp"
#include "support/alloc_counter.hpp"
#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

using Eigen::Vector3d;

std::vector<Vector3d> points_of(const Path& path) {
  std::vector<Vector3d> out;
  for (const Waypoint& w : path) out.push_back(w.position_enu_m);
  return out;
}

class GlobalGraphTest : public ::testing::Test {
 protected:
  void SetUp() override { test::paint_world(map_, world_); }

  GlobalGraph make_graph(const GlobalGraphConfig& config = {}) {
    auto g = GlobalGraph::create(config, robot_);
    EXPECT_TRUE(g.ok()) << (g.ok() ? "" : g.error().message);
    return std::move(g).value();
  }

  /// A flight round the pillar ([2.6, 3.2] × [1.4, 2.0]): from home at (0.8, 0.6) east under it, north past its
  /// east side, west above it, reported every 5 cm as the odometry would be.
  std::vector<Vector3d> flight() const {
    const std::vector<Vector3d> corners{{0.8, 0.6, 1.2}, {3.6, 0.6, 1.2}, {3.6, 2.9, 1.5}, {1.2, 2.9, 1.5}};
    std::vector<Vector3d> out;
    for (std::size_t i = 1; i < corners.size(); ++i) {
      const Vector3d d = corners[i] - corners[i - 1];
      const int n = static_cast<int>(std::ceil(d.norm() / 0.05));
      for (int k = 0; k < n; ++k) out.push_back(corners[i - 1] + d * (static_cast<double>(k) / n));
    }
    out.push_back(corners.back());
    return out;
  }

  test::explore::BoxWorld world_ = test::explore::pillar_room();
  map::VoxelMap map_ = test::make_map(test::explore::room_map_config(world_, 0.1));
  map::RobotBox robot_{};
};

TEST_F(GlobalGraphTest, SubSamplesPosesAndRoutesHomeToTheStart) {
  GlobalGraph g = make_graph();
  const std::vector<Vector3d> poses = flight();
  for (const Vector3d& p : poses) g.add_position(map_, p);
  const double flown = polyline_length_m(poses);
  // One vertex per 0.5 m (± the corners).
  EXPECT_NEAR(static_cast<double>(g.graph().size()), flown / 0.5, 3.0);
  for (std::size_t i = 1; i < g.graph().size(); ++i) {
    EXPECT_GT(g.graph().degree(static_cast<VertexId>(i)), 0U) << "vertex " << i << " is isolated";
  }
  ASSERT_EQ(g.plan_home(map_, poses.back()), RouteStatus::kOk);
  const std::vector<Vector3d> route = points_of(g.route());
  EXPECT_LE((route.back() - poses.front()).norm(), 0.3);
  EXPECT_LT((route.back() - poses.front()).norm(), 1e-9);  // exactly home
  EXPECT_TRUE(route.front().isApprox(poses.back()));
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, route));
  EXPECT_LT(g.route_length_m(), flown);  // shortcut where free: west of the pillar instead of round it
  EXPECT_TRUE(g.route().back().stop);
  EXPECT_NEAR(g.distance_home_m(map_, poses.back()), g.route_length_m(), 1e-12);
}

TEST_F(GlobalGraphTest, RoutesNeverCrossUnknownSpace) {
  // The west half of the room beyond x < 2.2 between y 1.2 and 2.4 was never seen: a route home from the north-west
  // end must go back round the way it came, not through the unknown block.
  map::VoxelMap m = test::make_map(test::explore::room_map_config(world_, 0.1));
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
    const Vector3d c = m.grid().center_of(v);
    if (c.x() < 2.2 && c.y() > 1.2 && c.y() < 2.4) continue;  // left unknown
    m.set_log_odds(v, map_.log_odds(v));
  }
  GlobalGraph g = make_graph();
  const std::vector<Vector3d> poses = flight();
  for (const Vector3d& p : poses) g.add_position(m, p);
  ASSERT_EQ(g.plan_home(m, poses.back()), RouteStatus::kOk);
  const std::vector<Vector3d> route = points_of(g.route());
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(m, robot_, route));
  for (const Vector3d& p : route) EXPECT_FALSE(p.x() < 2.2 && p.y() > 1.2 && p.y() < 2.4);
  EXPECT_GT(g.route_length_m(), 5.0);  // the long way round
}

TEST_F(GlobalGraphTest, DropsAnEdgeThatIsNoLongerFree) {
  GlobalGraph g = make_graph();
  const std::vector<Vector3d> poses = flight();
  for (const Vector3d& p : poses) g.add_position(map_, p);
  // A plate appears across the southern leg of the flight (x 2.0–2.1, y 0–1.2): the graph's edges there are stale.
  for (map::VoxelIndex v = 0; v < map_.voxel_count(); ++v) {
    const Vector3d c = map_.grid().center_of(v);
    if (c.x() > 2.0 && c.x() < 2.1 && c.y() < 1.3) map_.set_log_odds(v, map_.clamp_max_log_odds());
  }
  // From the south-east corner, home is now only reachable the long way round (north of the pillar).
  const Vector3d from(3.6, 0.6, 1.2);
  ASSERT_EQ(g.plan_home(map_, from), RouteStatus::kOk);
  EXPECT_GT(g.edges_invalidated(), 0U);
  const std::vector<Vector3d> route = points_of(g.route());
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, route));
  EXPECT_LT((route.back() - poses.front()).norm(), 1e-9);
}

TEST(GlobalGraph, ARobotWhoseFullMarginLinksLeadNowhereLeavesWithTheBareBox) {
  // A wall at x 2.0–2.2 with a door: the bare box (0.38 m) passes, the box with its margin (0.58 m) does not.
  // The robot stands west of it on a vertex of its own that has no edges (e.g. added where it stopped, its edges
  // blocked by what the map learnt in flight); the graph goes on east of the door. The only full-box link from
  // the robot is that dead end, which must not hide the way out through the door: with half the margin where the
  // door is 0.5 m wide (the box with half its margin is 0.48 m), the bare box all along where it is 0.42 m.
  const map::RobotBox robot{};
  map::RobotBox half = robot;
  half.margin_m = 0.5 * robot.margin_m;
  map::RobotBox bare = robot;
  bare.margin_m = 0.0;
  for (const double door_m : {0.5, 0.42}) {
    SCOPED_TRACE(door_m);
    test::explore::BoxWorld world;
    world.room = {{0.0, 0.0, 0.0}, {4.0, 3.5, 3.0}};
    const double south = 1.75 - 0.5 * door_m, north = 1.75 + 0.5 * door_m;
    world.obstacles.push_back({{2.0, 0.0, 0.0}, {2.2, south, 3.0}});
    world.obstacles.push_back({{2.0, north, 0.0}, {2.2, 3.5, 3.0}});
    world.obstacles.push_back({{2.0, south, 0.0}, {2.2, north, 0.8}});
    world.obstacles.push_back({{2.0, south, 1.7}, {2.2, north, 3.0}});
    map::VoxelMap m = test::make_map(test::explore::room_map_config(world, 0.05));
    test::paint_world(m, world);
    auto made = GlobalGraph::create({}, robot);
    ASSERT_TRUE(made.ok());
    GlobalGraph g = std::move(made).value();
    const Vector3d robot_at(1.5, 1.75, 1.25);
    const Vector3d east(2.7, 1.75, 1.25);
    const Vector3d target(3.3, 1.75, 1.25);
    ASSERT_EQ(map::segment_collision(m, robot_at, east, robot), map::CollisionStatus::kOccupied);
    ASSERT_EQ(map::segment_collision(m, robot_at, east, bare), map::CollisionStatus::kFree);
    const bool half_passes = door_m > 0.48;
    ASSERT_EQ(map::segment_collision(m, robot_at, east, half) == map::CollisionStatus::kFree, half_passes);
    ASSERT_NE(g.add_position(m, robot_at), kNoVertex);  // home: no edges (nothing else yet, and the door is narrow)
    ASSERT_NE(g.add_position(m, east), kNoVertex);
    ASSERT_NE(g.add_position(m, target), kNoVertex);
    ASSERT_EQ(g.plan_to_point(m, robot_at, target), RouteStatus::kOk);
    const std::vector<Vector3d> route = points_of(g.route());
    ASSERT_GE(route.size(), 2U);
    EXPECT_LT((route.back() - target).norm(), 1e-9);
    EXPECT_TRUE(test::explore::polyline_clear_by_sampling(m, half_passes ? half : bare, route));
    // No route keeps the margin 0.3 m beyond the robot: these are the fallbacks, and counted.
    EXPECT_EQ(g.half_margin_routes(), half_passes ? 1U : 0U);
    EXPECT_EQ(g.whole_bare_routes(), half_passes ? 0U : 1U);
  }
}

TEST(GlobalGraph, ARobotWithinItsMarginLeavesWithTheBareBoxOnlyNearItNotThroughASlotFurtherOn) {
  // The robot stands 0.06 m from a plate along the south wall (y < 0.2, west of x 2.0): no link out of it keeps
  // the margin. East of it a wall at x 2.0–2.2 has a slot 0.5 m wide in line with it (the bare box passes, the box
  // with its margin does not) and a wide opening in the north (y > 2.6). The target beyond the wall is 1.7 m away
  // through the slot, and 7 m round by the opening. A link free for the bare box all along took the slot (an exp3
  // run's way home, 0.023 m from a web frame's edge); it must keep the margin beyond bare_link_reach_m.
  test::explore::BoxWorld world;
  world.room = {{0.0, 0.0, 0.0}, {4.0, 4.0, 3.0}};
  world.obstacles.push_back({{0.0, 0.0, 0.0}, {2.0, 0.2, 3.0}});  // the plate beside the robot
  world.obstacles.push_back({{2.0, 0.0, 0.0}, {2.2, 0.2, 3.0}});  // the wall: south of the slot
  world.obstacles.push_back({{2.0, 0.7, 0.0}, {2.2, 2.6, 3.0}});  // north of the slot, to the opening
  world.obstacles.push_back({{2.0, 0.2, 0.0}, {2.2, 0.7, 0.8}});  // below the slot
  world.obstacles.push_back({{2.0, 0.2, 1.7}, {2.2, 0.7, 3.0}});  // above it
  map::VoxelMap m = test::make_map(test::explore::room_map_config(world, 0.1));
  test::paint_world(m, world);
  const map::RobotBox robot{};
  map::RobotBox bare = robot;
  bare.margin_m = 0.0;
  const Vector3d robot_at(1.0, 0.45, 1.25);
  const Vector3d target(2.7, 0.45, 1.25);
  ASSERT_EQ(map::box_collision(m, robot_at, robot), map::CollisionStatus::kOccupied);
  ASSERT_EQ(map::segment_collision(m, robot_at, target, bare), map::CollisionStatus::kFree);  // through the slot
  ASSERT_EQ(map::segment_collision(m, Vector3d(1.3, 0.45, 1.25), target, robot), map::CollisionStatus::kOccupied);
  // The flights so far: north from beside the robot, east through the opening, south to the target.
  const std::vector<Vector3d> flown{{1.0, 0.75, 1.25}, {1.0, 2.0, 1.25}, {1.0, 3.3, 1.25}, {1.85, 3.3, 1.25},
                                    {2.7, 3.3, 1.25},  {2.7, 2.3, 1.25}, {2.7, 1.2, 1.25}, target};
  auto route_of = [&](double reach_m, std::size_t* whole_bare) {
    GlobalGraphConfig config;
    config.bare_link_reach_m = reach_m;
    auto made = GlobalGraph::create(config, robot);
    EXPECT_TRUE(made.ok());
    GlobalGraph g = std::move(made).value();
    for (const Vector3d& p : flown) EXPECT_NE(g.add_position(m, p), kNoVertex) << p.transpose();
    EXPECT_EQ(g.plan_to_point(m, robot_at, target), RouteStatus::kOk);
    *whole_bare = g.half_margin_routes() + g.whole_bare_routes();
    return points_of(g.route());
  };
  std::size_t whole_bare = 0;
  // Any bare link (0: before session 21): straight through the slot.
  const std::vector<Vector3d> through = route_of(0.0, &whole_bare);
  ASSERT_GE(through.size(), 2U);
  double north_m = 0.0;
  for (const Vector3d& p : through) north_m = std::max(north_m, p.y());
  EXPECT_LT(north_m, 1.0);
  // Bare only within 0.3 m of the robot: round by the opening, with the margin everywhere beyond.
  const std::vector<Vector3d> round = route_of(0.3, &whole_bare);
  ASSERT_GE(round.size(), 3U);
  EXPECT_EQ(whole_bare, 0U);
  EXPECT_LT((round.back() - target).norm(), 1e-9);
  north_m = 0.0;
  for (const Vector3d& p : round) north_m = std::max(north_m, p.y());
  EXPECT_GT(north_m, 2.6);
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(m, bare, round));
  const Vector3d out = round[0] + (round[1] - round[0]).normalized() * 0.3;
  std::vector<Vector3d> beyond{out};
  beyond.insert(beyond.end(), round.begin() + 1, round.end());
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(m, robot, beyond));
}

TEST_F(GlobalGraphTest, PlansIntoABoxAtItsCentreOrTheNearestFreePoint) {
  GlobalGraph g = make_graph();
  for (const Vector3d& p : flight()) g.add_position(map_, p);
  const Vector3d from(1.2, 2.9, 1.5);
  // A free box: its centre.
  const map::Aabb free_box{{3.2, 0.3, 0.8}, {3.8, 0.9, 1.6}};
  ASSERT_EQ(g.plan_to_box(map_, from, free_box), RouteStatus::kOk);
  EXPECT_TRUE(g.route().back().position_enu_m.isApprox(Vector3d(3.5, 0.6, 1.2)));
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, points_of(g.route())));
  // A box centred on the pillar: the free point nearest its centre, inside the box.
  const map::Aabb pillar_box{{2.0, 0.9, 1.0}, {3.8, 2.5, 1.6}};
  ASSERT_EQ(g.plan_to_box(map_, from, pillar_box), RouteStatus::kOk);
  const Vector3d end = g.route().back().position_enu_m;
  EXPECT_TRUE(pillar_box.contains(end));
  EXPECT_EQ(map::box_collision(map_, end, robot_), map::CollisionStatus::kFree);
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, points_of(g.route())));
  // A box inside the pillar has no free point.
  EXPECT_EQ(g.plan_to_box(map_, from, {{2.7, 1.5, 1.0}, {3.1, 1.9, 1.5}}), RouteStatus::kNoFreeTarget);
  // The height cap clips the box: the target stays under it.
  ASSERT_EQ(g.plan_to_box(map_, from, free_box, 1.0), RouteStatus::kOk);
  EXPECT_LE(g.route().back().position_enu_m.z(), 1.0 + 1e-9);
}

TEST_F(GlobalGraphTest, PlansToAnyPointAlongTheGraph) {
  // E.g. a manhole's approach point: from west of the pillar to a point east of it, where the straight segment
  // crosses the pillar. The route leaves the robot, follows G_G round the pillar and ends exactly at the point.
  GlobalGraph g = make_graph();
  for (const Vector3d& p : flight()) g.add_position(map_, p);
  const Vector3d from(1.6, 1.7, 1.2);
  const Vector3d target(3.7, 1.7, 1.3);
  ASSERT_NE(map::segment_collision(map_, from, target, robot_), map::CollisionStatus::kFree);
  ASSERT_EQ(g.plan_to_point(map_, from, target), RouteStatus::kOk);
  const std::vector<Vector3d> route = points_of(g.route());
  ASSERT_GE(route.size(), 3U);
  EXPECT_TRUE(route.front().isApprox(from));
  EXPECT_LT((route.back() - target).norm(), 1e-12);
  EXPECT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, route));
  EXPECT_GT(g.route_length_m(), (target - from).norm());
  EXPECT_NEAR(g.route_length_m(), polyline_length_m(route), 1e-9);
  // Waypoints between the two ends are vertices of G_G.
  for (std::size_t i = 1; i + 1 < route.size(); ++i) {
    EXPECT_LT((g.graph().position(g.graph().nearest(route[i])) - route[i]).norm(), 1e-9) << "waypoint " << i;
  }
}

TEST_F(GlobalGraphTest, ReportsWhatCannotBeLinked) {
  GlobalGraph g = make_graph();
  EXPECT_EQ(g.plan_home(map_, {1.0, 1.0, 1.0}), RouteStatus::kEmptyGraph);
  EXPECT_TRUE(std::isinf(g.distance_home_m(map_, {1.0, 1.0, 1.0})));
  g.add_position(map_, {0.8, 0.6, 1.2});
  g.add_position(map_, {1.3, 0.6, 1.2});
  // A start inside the pillar links to nothing; so does a target there.
  EXPECT_EQ(g.plan_to_point(map_, {2.9, 1.7, 1.2}, {1.0, 0.6, 1.2}), RouteStatus::kStartNotLinked);
  EXPECT_EQ(g.plan_to_point(map_, {1.3, 3.2, 1.2}, {2.9, 1.7, 1.2}), RouteStatus::kTargetNotLinked);
  EXPECT_TRUE(g.route().empty());
}

TEST_F(GlobalGraphTest, AddingAndRoutingDoNotAllocate) {
  GlobalGraph g = make_graph();
  const std::vector<Vector3d> poses = flight();
  g.add_position(map_, poses.front());
  ASSERT_EQ(g.plan_home(map_, poses.front()), RouteStatus::kOk);
  const test::AllocationWindow window;
  for (const Vector3d& p : poses) g.add_position(map_, p);
  EXPECT_EQ(g.plan_home(map_, poses.back()), RouteStatus::kOk);
  EXPECT_EQ(g.plan_to_box(map_, poses.back(), {{3.2, 0.3, 0.8}, {3.8, 0.9, 1.6}}), RouteStatus::kOk);
  EXPECT_EQ(window.allocations(), 0U);
}

TEST(Homing, ReturnsWhenTheEnduranceNoLongerCoversTheFlightHome) {
  // 30 m home at 1 m/s = 30 s; 20 s margin.
  EXPECT_FALSE(homing_check(30.0, 1.0, 60.0, 20.0).return_now);
  EXPECT_FALSE(homing_check(30.0, 1.0, 50.0, 20.0).return_now);  // exactly enough
  const HomingDecision d = homing_check(30.0, 1.0, 49.9, 20.0);
  EXPECT_TRUE(d.return_now);
  EXPECT_DOUBLE_EQ(d.time_home_s, 30.0);
  EXPECT_NEAR(d.time_available_s, 29.9, 1e-12);
  EXPECT_DOUBLE_EQ(homing_check(17.0, 0.85, 100.0, 0.0).time_home_s, 20.0);
  // No route home: raise it (the mission's failsafe decides what to do).
  EXPECT_TRUE(homing_check(std::numeric_limits<double>::infinity(), 1.0, 1e6, 0.0).return_now);
}

TEST(GlobalGraphConfigTest, ValidationNamesTheField) {
  EXPECT_TRUE(validate(GlobalGraphConfig{}).ok());
  GlobalGraphConfig c;
  c.pose_spacing_m = 0.0;
  ASSERT_FALSE(validate(c).ok());
  EXPECT_NE(validate(c).error().message.find("global_graph.pose_spacing_m must be > 0"), std::string::npos);
  c = GlobalGraphConfig{};
  c.bare_link_reach_m = -0.1;
  ASSERT_FALSE(validate(c).ok());
  EXPECT_NE(validate(c).error().message.find("global_graph.bare_link_reach_m must be >= 0"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission
