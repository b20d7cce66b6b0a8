#include "mission/guidance/path_guard.hpp"

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

Path line(std::initializer_list<Eigen::Vector3d> points) {
  Path p;
  for (const auto& x : points) {
    Waypoint w;
    w.position_enu_m = x;
    p.push_back(w);
  }
  return p;
}

// Returns on a plate: the rectangle centre ± half_a · a ± half_b · b every `step`, each point moved along the
// plate's normal by Gaussian-like noise of σ (a fixed sequence: the test is deterministic).
std::vector<Eigen::Vector3f> plate(const Eigen::Vector3d& centre, const Eigen::Vector3d& a, double half_a,
                                   const Eigen::Vector3d& b, double half_b, double step, double sigma = 0.0) {
  std::vector<Eigen::Vector3f> out;
  const Eigen::Vector3d n = a.cross(b).normalized();
  std::uint32_t k = 12345;
  for (double u = -half_a; u <= half_a + 1e-9; u += step) {
    for (double v = -half_b; v <= half_b + 1e-9; v += step) {
      double g = 0.0;  // sum of 4 uniforms in [-0.5, 0.5): σ = 1/√3 ≈ 0.58, scaled to `sigma`
      for (int i = 0; i < 4; ++i) {
        k = k * 1664525U + 1013904223U;
        g += static_cast<double>(k >> 8) / 16777216.0 - 0.5;
      }
      out.push_back((centre + u * a + v * b + sigma * g / 0.577 * n).cast<float>());
    }
  }
  return out;
}

const Pose kIdentity{};

TEST(PathGuard, APlateAcrossThePathAheadStopsTheFlight) {
  const PathGuardConfig c;
  const Path path = line({{0, 0, 1}, {3, 0, 1}});
  // A plate across the path at x = 0.6 m: within the 0.8 m sweep from the vehicle at x = 0.
  const auto points = plate({0.6, 0, 1}, Eigen::Vector3d::UnitY(), 0.5, Eigen::Vector3d::UnitZ(), 0.5, 0.02);
  const PathGuardVerdict v = check_path_ahead(c, path, 0.0, 0.5, 0.0, points, kIdentity);
  EXPECT_TRUE(v.blocked);
  EXPECT_GE(v.points, c.min_points);
  // The first body position that holds a return: its front face (0.19 − 0.015 m ahead of its centre) at the plate.
  EXPECT_NEAR(v.ahead_m, 0.6 - (0.19 - c.allowance_m), c.sample_step_m + 1e-9);
  EXPECT_NEAR(v.point_m.x(), 0.6, 1e-6);
  EXPECT_NEAR(v.lookahead_m, 0.8, 1e-12);
}

TEST(PathGuard, APlateBeyondTheSweepOrBehindTheVehicleDoesNotStopIt) {
  const PathGuardConfig c;
  const Path path = line({{0, 0, 1}, {3, 0, 1}});
  const auto far = plate({1.2, 0, 1}, Eigen::Vector3d::UnitY(), 0.5, Eigen::Vector3d::UnitZ(), 0.5, 0.02);
  // At 0.5 m/s the sweep reaches 0.8 m: the plate's returns at 1.2 m lie 0.21 m beyond the last body's front.
  EXPECT_FALSE(check_path_ahead(c, path, 0.0, 0.5, 0.0, far, kIdentity).blocked);
  // Faster, the vehicle needs longer to stop, and the same plate is in its way: 2 m/s, 0.3 + 2.0 = 2.3 m.
  EXPECT_NEAR(path_guard_lookahead_m(c, 2.0), 2.3, 1e-12);
  EXPECT_TRUE(check_path_ahead(c, path, 0.0, 2.0, 0.0, far, kIdentity).blocked);
  // The vehicle already past a plate (1.5 m along: the plate at 1.2 m lies 0.3 m behind its centre).
  EXPECT_FALSE(check_path_ahead(c, path, 1.5, 0.5, 0.0, far, kIdentity).blocked);
}

TEST(PathGuard, AWallBesideThePathWithRangeNoiseDoesNotStopIt) {
  const PathGuardConfig c;
  const Path path = line({{0, 0, 1}, {3, 0, 1}});
  // A wall parallel to the path 0.22 m from its axis (0.03 m from the body's side), with 1 cm range noise:
  // some returns fall up to ≈ 0.02 m inside the wall's plane, none 0.045 m inside (past the allowance).
  const auto wall = plate({1.5, 0.22, 1}, Eigen::Vector3d::UnitX(), 1.5, Eigen::Vector3d::UnitZ(), 0.6, 0.01, 0.01);
  const PathGuardVerdict v = check_path_ahead(c, path, 0.0, 1.0, 0.0, wall, kIdentity);
  EXPECT_FALSE(v.blocked);
  EXPECT_EQ(v.points, 0U);
  // The same wall 0.15 m from the axis is in the body's way (the planner's map had lost it).
  const auto closer = plate({1.5, 0.15, 1}, Eigen::Vector3d::UnitX(), 1.5, Eigen::Vector3d::UnitZ(), 0.6, 0.01, 0.01);
  EXPECT_TRUE(check_path_ahead(c, path, 0.0, 1.0, 0.0, closer, kIdentity).blocked);
}

TEST(PathGuard, AFewStrayReturnsDoNotStopItAndTheLimitIsConfigurable) {
  PathGuardConfig c;
  const Path path = line({{0, 0, 1}, {3, 0, 1}});
  const std::vector<Eigen::Vector3f> stray = {{0.5f, 0.0f, 1.0f}, {0.6f, 0.05f, 1.02f}};
  PathGuardVerdict v = check_path_ahead(c, path, 0.0, 0.5, 0.0, stray, kIdentity);
  EXPECT_FALSE(v.blocked);
  EXPECT_EQ(v.points, 2U);
  c.min_points = 2;
  v = check_path_ahead(c, path, 0.0, 0.5, 0.0, stray, kIdentity);
  EXPECT_TRUE(v.blocked);
  // No returns (NaN pixels only) never block.
  const std::vector<Eigen::Vector3f> none(100, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
  EXPECT_FALSE(check_path_ahead(c, path, 0.0, 0.5, 0.0, none, kIdentity).blocked);
}

TEST(PathGuard, TheBodyBoxTurnsWithTheYaw) {
  PathGuardConfig c;
  c.min_points = 1;
  const Path path = line({{0, 0, 1}, {0.001, 0, 1}});  // a hover: the body where it is
  // A return 0.22 m to the side: outside the square body at yaw 0 (0.175 m), inside it at 45° (its corner
  // reaches 0.247 m along the diagonal).
  const std::vector<Eigen::Vector3f> p = {{0.0f, 0.22f, 1.0f}};
  EXPECT_FALSE(check_path_ahead(c, path, 0.0, 0.0, 0.0, p, kIdentity).blocked);
  EXPECT_TRUE(check_path_ahead(c, path, 0.0, 0.0, 0.25 * std::numbers::pi, p, kIdentity).blocked);
}

TEST(PathGuard, ReturnsAreMappedToTheWorldByTheSensorPoseAndTheClimbIsSwept) {
  PathGuardConfig c;
  // The seed-42 geometry: along y at 2.58 m, then up 0.2 m under a bulb whose lower edge is at 2.86 m.
  const Path path = line({{6.695, 4.63, 2.58}, {6.695, 4.28, 2.58}, {6.695, 4.28, 2.78}, {6.695, 4.28, 2.58}});
  // The bulb's underside seen from a sensor at (6.695, 4.6, 2.7), rolled and turned: the points are given in
  // the sensor's frame.
  const auto bulb_world =
      plate({6.695, 4.27, 2.86}, Eigen::Vector3d::UnitX(), 0.6, Eigen::Vector3d::UnitY(), 0.02, 0.01);
  Pose sensor;
  sensor.position = {6.695, 4.6, 2.7};
  sensor.orientation =
      Eigen::AngleAxisd(-1.3, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX());
  std::vector<Eigen::Vector3f> bulb_sensor;
  const Pose inv = sensor.inverse();
  for (const auto& q : bulb_world) bulb_sensor.push_back(inv.transform(q.cast<double>()).cast<float>());
  // The vehicle 0.03 m along (y 4.60), the climb 0.32–0.52 m ahead: in the sweep.
  const PathGuardVerdict v = check_path_ahead(c, path, 0.03, 0.6, -0.5 * std::numbers::pi, bulb_sensor, sensor);
  EXPECT_TRUE(v.blocked);
  EXPECT_GT(v.body_m.z(), 2.58 + 0.1);  // found on the climb, not on the level leg under it
  EXPECT_NEAR(v.point_m.z(), 2.86, 1e-4);
  // Past the climb and on the way down, the bulb is behind: not blocked.
  EXPECT_FALSE(check_path_ahead(c, path, 0.65, 0.6, -0.5 * std::numbers::pi, bulb_sensor, sensor).blocked);
}

TEST(PathGuard, ChecksWithoutAllocating) {
  const PathGuardConfig c;
  const Path path = line({{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {2, 1, 1.5}});
  const auto points = plate({0.6, 0, 1}, Eigen::Vector3d::UnitY(), 0.5, Eigen::Vector3d::UnitZ(), 0.5, 0.02);
  const test::AllocationWindow window;
  std::uint32_t blocked = 0;
  for (int i = 0; i < 10; ++i) {
    blocked += check_path_ahead(c, path, 0.1 * i, 1.0, 0.0, points, kIdentity).blocked ? 1U : 0U;
  }
  EXPECT_EQ(window.allocations(), 0U);
  EXPECT_GT(blocked, 0U);
}

TEST(PathGuard, ValidateNamesTheBadField) {
  PathGuardConfig c;
  EXPECT_TRUE(validate(c).ok());
  c.allowance_m = 0.2;
  ASSERT_FALSE(validate(c).ok());
  EXPECT_NE(validate(c).error().message.find("path_guard.allowance_m"), std::string::npos);
  c = {};
  c.min_points = 0;
  EXPECT_NE(validate(c).error().message.find("path_guard.min_points"), std::string::npos);
  c = {};
  c.brake_accel_mps2 = 0.0;
  EXPECT_NE(validate(c).error().message.find("path_guard.brake_accel_mps2"), std::string::npos);
  c = {};
  c.body_half_m.y() = -1.0;
  EXPECT_NE(validate(c).error().message.find("path_guard.body_half_m"), std::string::npos);
  c = {};
  c.sample_step_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(validate(c).error().message.find("path_guard.sample_step_m"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission
