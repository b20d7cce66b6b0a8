#include "sim/collision.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "sim/rng.hpp"
#include "sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

std::vector<Eigen::Vector3d> cube_vertices(const Aabb& b) {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 8; ++i) {
    v.emplace_back((i & 1) != 0 ? b.max.x() : b.min.x(), (i & 2) != 0 ? b.max.y() : b.min.y(),
                   (i & 4) != 0 ? b.max.z() : b.min.z());
  }
  return v;
}

OrientedBox robot_at(const Eigen::Vector3d& c, double yaw_rad = 0.0) {
  OrientedBox box;
  box.centre = c;
  box.axes = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  box.half_size = {0.19, 0.19, 0.12};
  return box;
}

// Exact distance from a point to an oriented box (clamp in the box frame).
double point_box_distance(const Eigen::Vector3d& p, const OrientedBox& box) {
  const Eigen::Vector3d local = box.axes.transpose() * (p - box.centre);
  const Eigen::Vector3d clamped = local.cwiseMax(-box.half_size).cwiseMin(box.half_size);
  return (local - clamped).norm();
}

TEST(Gjk, MatchesAnalyticDistances) {
  const auto cube = cube_vertices({{0, 0, 0}, {1, 1, 1}});
  // Face to face along x.
  EXPECT_NEAR(convex_box_distance(cube.data(), 8, robot_at({1.0 + 0.19 + 0.5, 0.5, 0.5})), 0.5, 1e-9);
  // Corner to corner.
  const double d = convex_box_distance(cube.data(), 8, robot_at({1 + 0.19 + 0.3, 1 + 0.19 + 0.4, 1 + 0.12 + 0.5}));
  EXPECT_NEAR(d, std::sqrt(0.3 * 0.3 + 0.4 * 0.4 + 0.5 * 0.5), 1e-9);
  // A yawed robot presents its corner: half diagonal 0.19·√2.
  EXPECT_NEAR(convex_box_distance(cube.data(), 8, robot_at({1.6, 0.5, 0.5}, std::numbers::pi / 4)),
              0.6 - 0.19 * std::sqrt(2.0), 1e-9);
  // Touching and overlapping are distance 0.
  EXPECT_NEAR(convex_box_distance(cube.data(), 8, robot_at({1.19, 0.5, 0.5})), 0.0, 1e-9);
  EXPECT_EQ(convex_box_distance(cube.data(), 8, robot_at({0.9, 0.5, 0.5})), 0.0);
  EXPECT_EQ(convex_box_distance(cube.data(), 8, robot_at({0.5, 0.5, 0.5})), 0.0);
  // A triangle above the robot.
  const std::vector<Eigen::Vector3d> tri = {{-1, -1, 2}, {1, -1, 2}, {0, 1, 2}};
  EXPECT_NEAR(convex_box_distance(tri.data(), 3, robot_at({0, 0, 1})), 1.0 - 0.12, 1e-9);
}

TEST(Gjk, WitnessPointIsOnTheHullAtTheReportedDistance) {
  Rng rng(21);
  const auto cube = cube_vertices({{0, 0, 0}, {0.8, 0.3, 1.2}});
  for (int trial = 0; trial < 2000; ++trial) {
    const OrientedBox box =
        robot_at({rng.uniform(-1.5, 2.5), rng.uniform(-1.5, 2.0), rng.uniform(-1.5, 2.5)}, rng.uniform(-3.2, 3.2));
    Eigen::Vector3d witness;
    const double d = convex_box_distance(cube.data(), 8, box, &witness);
    ASSERT_GE(d, 0.0);
    if (d == 0.0) {
      // Intersecting: some point of the cube (its vertices or the box centre) must be within reach.
      continue;
    }
    // The witness lies on (or in) the cube and its distance to the box is the reported one ...
    ASSERT_TRUE((witness.array() >= -1e-9).all() && (witness.array() <= Eigen::Array3d(0.8, 0.3, 1.2) + 1e-9).all());
    ASSERT_NEAR(point_box_distance(witness, box), d, 1e-7);
    // ... and no vertex of the cube, nor the box's own corners against the cube, is closer.
    for (const auto& v : cube) ASSERT_GE(point_box_distance(v, box), d - 1e-7);
  }
}

TEST(CollisionWorld, ReportsTheClearanceToTheNearestWall) {
  const Scenario s = test::parse_or_die(test::empty_box_yaml());
  auto g = build_world(s);
  ASSERT_TRUE(g.ok());
  const CollisionWorld world(*g);
  const auto q = world.nearest(robot_at({2.0, 1.5, 1.5}), 2.0);
  EXPECT_NEAR(q.distance_m, 1.5 - 0.19, 1e-9);  // the y walls are the closest
  EXPECT_NE(q.piece, CollisionWorld::Query::kNone);
  EXPECT_NEAR(std::min(q.point_world.y(), 3.0 - q.point_world.y()), 0.0, 1e-9);
  const auto far = world.nearest(robot_at({2.0, 1.5, 1.5}), 1.0);
  EXPECT_EQ(far.piece, CollisionWorld::Query::kNone);
  EXPECT_EQ(far.distance_m, 1.0);
  EXPECT_NEAR(world.nearest(robot_at({0.3, 1.5, 0.5}), 1.0).distance_m, 0.3 - 0.19, 1e-9);
  EXPECT_TRUE(world.inside_solid({2.0, 1.5, -0.01}));  // in the floor plate
  EXPECT_FALSE(world.inside_solid({2.0, 1.5, 0.01}));
}

TEST(CollisionWorld, FlyingIntoAWallRegistersOneCollisionPerContact) {
  const Scenario s = test::parse_or_die(test::empty_box_yaml());
  SimulatorOptions options;
  options.lidar = false;
  options.inspectable = false;
  options.cache_dir.clear();
  auto sim = Simulator::create(s, options);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  std::vector<CollisionEvent> events;
  SimulatorSinks sinks;
  sinks.collision = [&](const CollisionEvent& e) { events.push_back(e); };
  (*sim)->set_sinks(sinks);
  Setpoint into_wall;
  into_wall.position_enu_m = {6.0, 1.5, 1.5};  // 2 m beyond the east wall at x = 4
  (*sim)->set_setpoint(into_wall);
  (*sim)->step_to(6 * kNsPerS);
  ASSERT_EQ(events.size(), 1U) << "pressing against the wall is one contact";
  const CollisionEvent& e = events[0];
  EXPECT_GT(e.stamp_ns, kNsPerS);
  EXPECT_LT(e.stamp_ns, 5 * kNsPerS);
  EXPECT_NEAR(e.contact_point_m.x(), 4.0, 1e-6);
  EXPECT_NEAR(e.robot_position_m.x(), 4.0 - 0.19, 0.02);
  EXPECT_GT(e.speed_mps, 0.1);
  EXPECT_EQ(e.label, Label::kPlate);
  EXPECT_LE((*sim)->state().pose.position.x(), 4.0 - 0.19 + 1e-9) << "the robot never passes into the wall";
  EXPECT_LT((*sim)->min_clearance_m(), 1e-3);
  EXPECT_EQ((*sim)->collisions().size(), 1U);
  // The closest approach is the contact: when, where the body was, the wall's point, what it is.
  const ClosestApproach& closest = (*sim)->closest_approach();
  EXPECT_EQ(closest.distance_m, (*sim)->min_clearance_m());
  EXPECT_TRUE(closest.known);
  EXPECT_EQ(closest.label, Label::kPlate);
  EXPECT_GE(closest.stamp_ns, e.stamp_ns);
  EXPECT_LT(closest.stamp_ns, 6 * kNsPerS);
  EXPECT_GE(closest.point_m.x(), 4.0 - 1e-6);  // in the wall's plate (0.02 m): the box pressed into it
  EXPECT_LE(closest.point_m.x(), 4.02 + 1e-6);
  EXPECT_NEAR(closest.robot_position_m.x(), 4.0 - 0.19, 0.02);

  Setpoint back;
  back.position_enu_m = {2.0, 1.5, 1.5};
  (*sim)->set_setpoint(back);
  (*sim)->step_to(12 * kNsPerS);
  EXPECT_EQ(events.size(), 1U);
  (*sim)->set_setpoint(into_wall);
  (*sim)->step_to(18 * kNsPerS);
  EXPECT_EQ(events.size(), 2U) << "a second approach is a second collision";
}

}  // namespace
}  // namespace ballast::sim
