#include "mission/guidance/path_follower.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::mission {
namespace {

// A point-mass vehicle that tracks the setpoint with a first-order lag: enough to exercise guidance.
struct Vehicle {
  Pose pose;
  void step(const GuidanceSetpoint& sp, double dt_s) {
    const double k = 4.0;  // 1/s
    pose.position += dt_s * (sp.velocity_enu_mps + k * (sp.position_enu_m - pose.position));
    const double yaw = pose.yaw_rad() + std::clamp(wrap_angle_rad(sp.yaw_rad - pose.yaw_rad()), -0.1, 0.1);
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  }
};

struct Flight {
  TimeNs duration_ns = 0;
  double max_speed_mps = 0;
  double max_error_m = 0;
  bool finished = false;
};

Flight fly(PathFollower& f, Vehicle& v, TimeNs limit_ns, double* speed_at_corner = nullptr,
           const Eigen::Vector3d& corner = Eigen::Vector3d::Constant(1e9)) {
  Flight out;
  constexpr TimeNs kStep = 20 * kNsPerMs;
  Eigen::Vector3d last = v.pose.position;
  double best_corner_distance = 1e9;
  for (TimeNs t = 0; t <= limit_ns; t += kStep) {
    const GuidanceSetpoint sp = f.update(t, v.pose);
    out.max_speed_mps = std::max(out.max_speed_mps, sp.velocity_enu_mps.norm());
    out.max_error_m = std::max(out.max_error_m, f.tracking_error_m());
    if (speed_at_corner != nullptr && (sp.position_enu_m - corner).norm() < best_corner_distance) {
      best_corner_distance = (sp.position_enu_m - corner).norm();
      *speed_at_corner = sp.velocity_enu_mps.norm();
    }
    v.step(sp, 0.02);
    last = v.pose.position;
    if (f.finished()) {
      out.finished = true;
      out.duration_ns = t;
      return out;
    }
  }
  out.duration_ns = limit_ns;
  return out;
}

Waypoint at(double x, double y, double z = 1.0) { return Waypoint{{x, y, z}}; }

TEST(PathFollower, FliesAStraightLineAtTheNominalSpeedAndStopsAtTheEnd) {
  GuidanceConfig config;
  config.nominal_speed_mps = 1.0;
  PathFollower f(config);
  Vehicle v;
  v.pose.position = {0, 0, 1};
  const Path path{at(10, 0)};
  ASSERT_TRUE(f.set_path(path, v.pose).ok());
  EXPECT_NEAR(f.length_m(), 10.0, 1e-9);
  const Flight flight = fly(f, v, 60 * kNsPerS);
  ASSERT_TRUE(flight.finished);
  EXPECT_NEAR(flight.max_speed_mps, 1.0, 1e-6);
  // 10 m at 1 m/s plus accelerating and braking at 1 m/s² (1 s extra) and settling.
  EXPECT_GT(flight.duration_ns, 10 * kNsPerS);
  EXPECT_LT(flight.duration_ns, 13 * kNsPerS);
  EXPECT_LT((v.pose.position - Eigen::Vector3d(10, 0, 1)).norm(), config.arrival_tolerance_m);
}

TEST(PathFollower, ACrossTrackGainFeedsTheOffsetAcrossThePathForwardAndLeavesTheSpeedAlongIt) {
  // A straight path along x from (0, 0, 1); the vehicle is set beside it, 0.1 m across and 0.05 m up, each step.
  const auto velocity_beside = [](double gain) {
    GuidanceConfig config;
    config.cross_track_gain_per_s = gain;
    PathFollower f(config);
    Pose pose;
    pose.position = {0, 0, 1};
    EXPECT_TRUE(f.set_path(Path{at(10, 0)}, pose).ok());
    GuidanceSetpoint sp;
    for (TimeNs t = 0; t <= 3 * kNsPerS; t += 20 * kNsPerMs) {
      sp = f.update(t, pose);
      pose.position = sp.position_enu_m + Eigen::Vector3d(0.0, 0.1, 0.05);
    }
    return sp.velocity_enu_mps;
  };
  const Eigen::Vector3d plain = velocity_beside(0.0);
  const Eigen::Vector3d stiff = velocity_beside(1.5);
  EXPECT_NEAR(plain.x(), 1.0, 1e-9);  // at cruise after 3 s
  EXPECT_NEAR(plain.y(), 0.0, 1e-12);
  EXPECT_NEAR(plain.z(), 0.0, 1e-12);
  EXPECT_NEAR(stiff.x(), plain.x(), 1e-9);  // along: as without
  EXPECT_NEAR(stiff.y(), -0.15, 1e-9);      // across: 1.5/s × 0.1 m back towards the path
  EXPECT_NEAR(stiff.z(), -0.075, 1e-9);

  GuidanceConfig bad;
  bad.cross_track_gain_per_s = -0.1;
  EXPECT_FALSE(validate(bad).ok());
  bad.cross_track_gain_per_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(validate(bad).ok());
}

TEST(PathFollower, ACrossTrackGainHoldsAVehicleInASteadyCrossWindCloserToThePath) {
  // The test vehicle tracks its setpoint at 4/s; a steady push of 0.2 m/s across leaves it ≈ 0.2/4 m beside the
  // path without the gain and ≈ 0.2/(4 + 2) m with 2/s.
  const auto offset_in_wind = [](double gain) {
    GuidanceConfig config;
    config.cross_track_gain_per_s = gain;
    PathFollower f(config);
    Vehicle v;
    v.pose.position = {0, 0, 1};
    EXPECT_TRUE(f.set_path(Path{at(20, 0)}, v.pose).ok());
    double offset = 0.0;
    for (TimeNs t = 0; t <= 12 * kNsPerS; t += 20 * kNsPerMs) {
      const GuidanceSetpoint sp = f.update(t, v.pose);
      v.step(sp, 0.02);
      v.pose.position.y() += 0.2 * 0.02;
      if (t >= 8 * kNsPerS) offset = std::max(offset, std::abs(v.pose.position.y()));
    }
    return offset;
  };
  const double plain = offset_in_wind(0.0);
  const double stiff = offset_in_wind(2.0);
  EXPECT_NEAR(plain, 0.05, 0.005);
  EXPECT_NEAR(stiff, 0.2 / 6.0, 0.005);
}

// The reference's acceleration along its direction of travel, as fed forward, while it moves at ≥ 0.1 m/s (its last
// step onto a stop drops the last few cm/s at once, whatever the limit; 0 while it holds there).
double along_path_accel(const GuidanceSetpoint& sp) {
  const double speed = sp.velocity_enu_mps.norm();
  return speed >= 0.1 ? sp.acceleration_enu_mps2.dot(sp.velocity_enu_mps / speed) : 0.0;
}

TEST(PathFollower, StopsAreBrakedIntoAtTheStopAccelerationAndEverythingElseAtTheFullOne) {
  // A straight run to a stop at (4, 0), on through a fly-through 30° corner at (7, 0) to the end at (9, 1.2),
  // flown with the reference's own setpoints as the vehicle (the reference's speed profile alone).
  struct Profile {
    double max_accel = 0.0;                // largest speed gain per second
    double brake_into_stop = 0.0;          // hardest braking within 1.5 m before the stop
    double brake_elsewhere = 0.0;          // hardest braking anywhere else
    double speed_at_stop_minus_0_2 = 0.0;  // the reference's speed 0.2 m before the stop
    TimeNs duration_ns = 0;
  };
  const auto profile = [](double stop_accel) {
    GuidanceConfig config;
    config.max_accel_mps2 = 2.0;
    config.stop_accel_mps2 = stop_accel;
    config.corner_sharpness = 0.0;  // the 30° corner flown at full speed: the braking there is the end's
    PathFollower f(config);
    Pose pose;
    pose.position = {0, 0, 1};
    Waypoint stop = at(4, 0);
    stop.stop = true;
    EXPECT_TRUE(f.set_path(Path{stop, at(7, 0), at(9, 1.2)}, pose).ok());
    Profile p;
    constexpr TimeNs kStep = 10 * kNsPerMs;
    for (TimeNs t = 0; t <= 30 * kNsPerS && !f.finished(); t += kStep) {
      const GuidanceSetpoint sp = f.update(t, pose);
      const double speed = sp.velocity_enu_mps.norm();
      const double change = along_path_accel(sp);
      const double x = sp.position_enu_m.x();
      p.max_accel = std::max(p.max_accel, change);
      if (x > 2.5 && x < 4.0 && std::abs(sp.position_enu_m.y()) < 1e-9) {
        p.brake_into_stop = std::max(p.brake_into_stop, -change);
      } else if (x > 4.0) {
        p.brake_elsewhere = std::max(p.brake_elsewhere, -change);
      }
      if (x <= 3.8) p.speed_at_stop_minus_0_2 = speed;
      pose.position = sp.position_enu_m;
      pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(sp.yaw_rad, Eigen::Vector3d::UnitZ()));
      p.duration_ns = t;
    }
    EXPECT_TRUE(f.finished());
    return p;
  };
  const Profile full = profile(0.0);
  const Profile gentle = profile(1.0);
  EXPECT_NEAR(full.max_accel, 2.0, 1e-6);
  EXPECT_NEAR(gentle.max_accel, 2.0, 1e-6);  // still accelerates at the full 2 m/s²
  EXPECT_GT(full.brake_into_stop, 1.5);      // brakes into the stop at 2 m/s²
  EXPECT_LE(gentle.brake_into_stop, 1.05);   // the 10 ms steps brake up to 3 % past the limit
  EXPECT_GT(gentle.brake_into_stop, 0.9);
  // Braking for the path's end, after the stop, is into a stop too; a stop_accel at or above max_accel changes
  // nothing.
  EXPECT_LE(gentle.brake_elsewhere, 1.05);
  EXPECT_GT(full.brake_elsewhere, 1.5);
  // 0.2 m before the stop: √(2 · a · 0.2) at most.
  EXPECT_LE(gentle.speed_at_stop_minus_0_2, std::sqrt(2.0 * 1.0 * 0.2) + 0.03);
  EXPECT_GT(full.speed_at_stop_minus_0_2, std::sqrt(2.0 * 1.0 * 0.2) + 0.1);
  EXPECT_GT(gentle.duration_ns, full.duration_ns);
  const Profile same = profile(2.0);
  EXPECT_EQ(same.duration_ns, full.duration_ns);
  EXPECT_DOUBLE_EQ(same.brake_into_stop, full.brake_into_stop);

  GuidanceConfig bad;
  bad.stop_accel_mps2 = -0.5;
  const Status negative = validate(bad);
  ASSERT_FALSE(negative.ok());
  EXPECT_NE(negative.error().message.find("stop_accel_mps2"), std::string::npos);
  bad.stop_accel_mps2 = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(validate(bad).ok());
}

TEST(PathFollower, GentleStopsBrakeOnlyForStopsNotForASlowCornerBetween) {
  // A sharp-ruled corner flown slowly (not a stop) at (3, 0), the end at (3, 3): the braking into the corner is at
  // the full 2 m/s², into the end at 1 m/s².
  GuidanceConfig config;
  config.max_accel_mps2 = 2.0;
  config.stop_accel_mps2 = 1.0;
  config.corner_sharpness = 1.0;  // 60°: cos = 0.5 → the corner at 0.5 m/s
  PathFollower f(config);
  Pose pose;
  pose.position = {0, 0, 1};
  ASSERT_TRUE(f.set_path(Path{at(3, 0), at(3 + 1.5, 1.5 * std::sqrt(3.0))}, pose).ok());
  double brake_before_corner = 0.0;
  double brake_after_corner = 0.0;
  for (TimeNs t = 0; t <= 30 * kNsPerS && !f.finished(); t += 10 * kNsPerMs) {
    const GuidanceSetpoint sp = f.update(t, pose);
    double& brake = sp.position_enu_m.y() < 1e-9 ? brake_before_corner : brake_after_corner;  // up to the corner
    brake = std::max(brake, -along_path_accel(sp));
    pose.position = sp.position_enu_m;
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(sp.yaw_rad, Eigen::Vector3d::UnitZ()));
  }
  ASSERT_TRUE(f.finished());
  EXPECT_GT(brake_before_corner, 1.5);
  EXPECT_LE(brake_after_corner, 1.05);
  EXPECT_GT(brake_after_corner, 0.9);
}

TEST(PathFollower, StopsAtARightAngleCornerAndSlowsForAShallowOne) {
  GuidanceConfig config;
  PathFollower f(config);
  Vehicle v;
  v.pose.position = {0, 0, 1};
  const Path path{at(5, 0), at(5, 5)};
  ASSERT_TRUE(f.set_path(path, v.pose).ok());
  double corner_speed = -1;
  const Flight flight = fly(f, v, 60 * kNsPerS, &corner_speed, {5, 0, 1});
  ASSERT_TRUE(flight.finished);
  // The sample nearest the corner is up to one control step away from it, where the braking profile
  // allows sqrt(2·a·d): a few cm/s. Straight on it would be 1 m/s.
  EXPECT_LE(corner_speed, 0.05);
  EXPECT_NEAR(flight.max_speed_mps, config.nominal_speed_mps, 1e-6);

  // 30°: v = cos(30°)^4 = 0.5625 of the nominal speed.
  PathFollower shallow(config);
  Vehicle v2;
  v2.pose.position = {0, 0, 1};
  const Eigen::Vector3d bend(5, 0, 1);
  const Path bent{at(5, 0), Waypoint{bend + 5.0 * Eigen::Vector3d(std::cos(0.5236), std::sin(0.5236), 0)}};
  ASSERT_TRUE(shallow.set_path(bent, v2.pose).ok());
  double bend_speed = -1;
  ASSERT_TRUE(fly(shallow, v2, 60 * kNsPerS, &bend_speed, bend).finished);
  EXPECT_NEAR(bend_speed, 0.5625, 0.06);
}

TEST(PathFollower, StopsAtAViewpointTurnsToItsYawAndDwells) {
  GuidanceConfig config;
  PathFollower f(config);
  Vehicle v;
  v.pose.position = {0, 0, 1};
  Waypoint viewpoint = at(2, 0);
  viewpoint.yaw_mode = YawMode::kFixed;
  viewpoint.yaw_rad = std::numbers::pi / 2;
  viewpoint.stop = true;
  viewpoint.dwell_s = 1.0;
  const Path path{viewpoint, at(4, 0)};
  ASSERT_TRUE(f.set_path(path, v.pose).ok());
  constexpr TimeNs kStep = 20 * kNsPerMs;
  TimeNs arrived = -1, left = -1;
  for (TimeNs t = 0; t < 30 * kNsPerS && !f.finished(); t += kStep) {
    const GuidanceSetpoint sp = f.update(t, v.pose);
    v.step(sp, 0.02);
    const bool near_viewpoint = (v.pose.position - viewpoint.position_enu_m).norm() < config.arrival_tolerance_m;
    if (arrived < 0 && near_viewpoint && std::abs(wrap_angle_rad(v.pose.yaw_rad() - viewpoint.yaw_rad)) < 0.1) {
      arrived = t;
    }
    if (arrived >= 0 && left < 0 && f.target_index() == 2) left = t;
  }
  ASSERT_TRUE(f.finished());
  ASSERT_GE(arrived, 0);
  ASSERT_GE(left, 0);
  EXPECT_GE(left - arrived, 900 * kNsPerMs);  // held for the dwell (minus a control step)
}

TEST(Path, TheNearestAxisHeadingIsAQuarterTurnAndWrapsIntoMinusPiToPi) {
  constexpr double kPi = std::numbers::pi;
  EXPECT_DOUBLE_EQ(nearest_axis_heading(0.3), 0.0);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(-0.3), 0.0);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(0.8), 0.5 * kPi);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(-2.29), -0.5 * kPi);  // the exp3 run's yaw where it passed 0.016 m
  EXPECT_DOUBLE_EQ(nearest_axis_heading(-2.4), kPi);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(3.0), kPi);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(-3.0), kPi);  // π, not −π
  EXPECT_DOUBLE_EQ(nearest_axis_heading(2.0 * kPi + 0.2), 0.0);
  EXPECT_DOUBLE_EQ(nearest_axis_heading(std::numeric_limits<double>::quiet_NaN()), 0.0);
}

TEST(PathFollower, AHeldHeadingFliesADiagonalRouteSquareOnWhereTheYawAlongThePathTurnsTheBodyDiagonal) {
  // A route of the global graph, checked with the axis-aligned robot box: diagonal, then along +y.
  Path route{at(2, 2), at(2, 4)};
  route.back().stop = true;
  // Largest |yaw − the nearest axis heading| over the flight (checked to finish).
  auto fly_route = [&route](const Path& path) {
    GuidanceConfig config;
    PathFollower f(config);
    Vehicle v;
    v.pose.position = {0, 0, 1};
    EXPECT_TRUE(f.set_path(path, v.pose).ok());
    double worst_rad = 0.0;
    constexpr TimeNs kStep = 20 * kNsPerMs;
    for (TimeNs t = 0; t < 30 * kNsPerS && !f.finished(); t += kStep) {
      v.step(f.update(t, v.pose), 0.02);
      const double yaw = v.pose.yaw_rad();
      worst_rad = std::max(worst_rad, std::abs(wrap_angle_rad(yaw - nearest_axis_heading(yaw))));
    }
    EXPECT_TRUE(f.finished());
    EXPECT_LT((v.pose.position - route.back().position_enu_m).norm(), config.arrival_tolerance_m);
    return worst_rad;
  };
  // With the yaw along the path the body turns 45° onto the diagonal: its corners swing out of the box.
  EXPECT_NEAR(fly_route(route), 0.25 * std::numbers::pi, 0.02);
  Path held = route;
  hold_heading(held, nearest_axis_heading(0.1));
  for (const Waypoint& w : held) {
    EXPECT_EQ(w.yaw_mode, YawMode::kFixed);
    EXPECT_EQ(w.yaw_rad, 0.0);
  }
  // Held, it flies the same route square on all the way: the box it was checked with holds it.
  EXPECT_LT(fly_route(held), 1e-6);
}

TEST(PathFollower, TheReferenceWaitsForASlowVehicle) {
  GuidanceConfig config;
  PathFollower f(config);
  Pose stuck;
  stuck.position = {0, 0, 1};
  const Path path{at(10, 0)};
  ASSERT_TRUE(f.set_path(path, stuck).ok());
  GuidanceSetpoint sp;
  for (TimeNs t = 0; t < 20 * kNsPerS; t += 20 * kNsPerMs) sp = f.update(t, stuck);  // the vehicle never moves
  EXPECT_LE((sp.position_enu_m - stuck.position).norm(), config.max_lead_m + 0.05);
  EXPECT_FALSE(f.finished());
}

TEST(PathFollower, WithALagLimitTheReferenceStaysThatCloseAheadOfAStuckVehicle) {
  GuidanceConfig config;
  config.max_lag_m = 0.1;
  PathFollower f(config);
  Pose stuck;
  stuck.position = {0, 0, 1};
  const Path path{at(10, 0)};
  ASSERT_TRUE(f.set_path(path, stuck).ok());
  GuidanceSetpoint sp;
  for (TimeNs t = 0; t < 5 * kNsPerS; t += 20 * kNsPerMs) sp = f.update(t, stuck);
  EXPECT_NEAR(f.progress_m(), 0.1, 1e-9);  // the reference went on to the limit and held there
  EXPECT_NEAR(sp.position_enu_m.x(), 0.1, 1e-9);
  // The speed profile runs on: the velocity fed forward is the cruise speed, which pulls the vehicle along.
  EXPECT_NEAR(sp.velocity_enu_mps.x(), config.nominal_speed_mps, 1e-9);
  EXPECT_NEAR(f.tracking_error_m(), 0.1, 1e-9);
  EXPECT_NEAR(f.cross_track_error_m(), 0.0, 1e-9);
  EXPECT_FALSE(f.finished());
}

// A vehicle that trails a moving reference, as a multirotor with drag does before its velocity integrator has
// caught up: it flies at 80 % of what its position loop (P 1/s, velocity fed forward) asks, answering in 0.1 s.
struct SluggishVehicle {
  Pose pose;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  void step(const GuidanceSetpoint& sp, double dt_s) {
    const Eigen::Vector3d command = 0.8 * (sp.velocity_enu_mps + 1.0 * (sp.position_enu_m - pose.position));
    velocity += (dt_s / 0.1) * (command - velocity);
    pose.position += dt_s * velocity;
    const double yaw = pose.yaw_rad() + std::clamp(wrap_angle_rad(sp.yaw_rad - pose.yaw_rad()), -0.1, 0.1);
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  }
};

struct LagTrace {
  bool finished = false;
  double closest_to_corner_m = 1e9;  // the vehicle's nearest pass of the corner point (the arc: the tolerance)
  double max_cross_track_m = 0.0;
  double max_tracking_m = 0.0;
  TimeNs duration_ns = 0;
};

LagTrace fly_sluggish(const GuidanceConfig& config, const Path& path, const Eigen::Vector3d& corner) {
  PathFollower f(config);
  SluggishVehicle v;
  v.pose.position = {0, 0, 1};
  LagTrace out;
  if (!f.set_path(path, v.pose).ok()) return out;
  for (TimeNs t = 0; t <= 30 * kNsPerS; t += 20 * kNsPerMs) {
    const GuidanceSetpoint sp = f.update(t, v.pose);
    out.max_cross_track_m = std::max(out.max_cross_track_m, f.cross_track_error_m());
    out.max_tracking_m = std::max(out.max_tracking_m, f.tracking_error_m());
    out.closest_to_corner_m = std::min(out.closest_to_corner_m, (v.pose.position - corner).norm());
    v.step(sp, 0.02);
    if (f.finished()) {
      out.finished = true;
      out.duration_ns = t;
      break;
    }
  }
  return out;
}

TEST(PathFollower, ALagLimitKeepsATrailingVehicleOnACornersArc) {
  // A right angle blended at 0.04 m: a vehicle on the arc passes 0.04 m inside the corner point. Trailing the
  // reference, the sluggish vehicle is pulled along the chord to it and cuts farther inside; with the reference
  // held 0.05 m ahead of it along the path it stays near the arc and near its path all the way.
  const Eigen::Vector3d corner(2, 0, 1);
  const Path path{at(2, 0), at(2, 2)};
  GuidanceConfig tracking;
  tracking.corner_blend_m = 0.3;
  tracking.corner_blend_tolerance_m = 0.04;
  GuidanceConfig following = tracking;
  following.max_lag_m = 0.05;
  const LagTrace a = fly_sluggish(tracking, path, corner);
  const LagTrace b = fly_sluggish(following, path, corner);
  ASSERT_TRUE(a.finished);
  ASSERT_TRUE(b.finished);
  // Measured: trailing by up to 0.188 m it passes 0.110 m from the corner point (0.07 m inside the arc) and
  // 0.089 m beside its path; held, 0.049 m and 0.018 m, in 0.7 s more.
  EXPECT_GT(a.max_tracking_m, 0.15);       // it trails
  EXPECT_GT(a.closest_to_corner_m, 0.08);  // and cuts the corner well inside the arc
  EXPECT_LT(b.max_tracking_m, 0.06);       // the lag held at its limit (plus the cross-track part)
  EXPECT_LT(b.closest_to_corner_m, 0.06);  // on the arc within 2 cm
  EXPECT_LT(b.max_cross_track_m, 0.5 * a.max_cross_track_m);
  EXPECT_LT(b.duration_ns, a.duration_ns + 1500 * kNsPerMs);  // not much slower for it
}

TEST(PathFollower, RefusesAPathLongerThanItsStorageOrNotFinite) {
  GuidanceConfig config;
  config.max_waypoints = 4;
  PathFollower f(config);
  Pose p;
  const Path long_path(5, at(1, 1));
  EXPECT_FALSE(f.set_path(long_path, p).ok());
  Path bad{at(1, 0), at(std::nan(""), 0)};
  const Status s = f.set_path(bad, p);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("waypoint 1"), std::string::npos);
  Path wide{at(1, 0), at(1, 1)};
  wide[0].blend_tolerance_m = std::numeric_limits<double>::infinity();  // a corner's own arc tolerance, unbounded
  EXPECT_FALSE(f.set_path(wide, p).ok());
}

TEST(PathFollower, EmptyPathHoldsTheCurrentPose) {
  PathFollower f(GuidanceConfig{});
  Pose p = Pose::from_position_yaw({1, 2, 3}, 0.5);
  ASSERT_TRUE(f.set_path({}, p).ok());
  EXPECT_TRUE(f.finished());
  const GuidanceSetpoint sp = f.update(0, p);
  EXPECT_LT((sp.position_enu_m - p.position).norm(), 1e-12);
  EXPECT_NEAR(sp.yaw_rad, 0.5, 1e-12);
}

// A GVI flight's guidance (autonomy::gvi_guidance with the mission's defaults): arcs 0.04 m inside the corners,
// 2 m/s² along and across, braking into stops at 1 m/s², the cross-track gain.
GuidanceConfig gvi_like() {
  GuidanceConfig g;
  g.corner_blend_m = 0.3;
  g.corner_blend_tolerance_m = 0.04;
  g.max_lateral_accel_mps2 = 2.0;
  g.max_accel_mps2 = 2.0;
  g.stop_accel_mps2 = 1.0;
  g.cross_track_gain_per_s = 2.0;
  return g;
}

TEST(PathFollower, UpdatesWithoutAllocating) {
  GuidanceConfig blended;
  blended.corner_blend_m = 0.3;
  GuidanceConfig stiff;  // a manhole's through flight
  stiff.cross_track_gain_per_s = 2.0;
  for (const GuidanceConfig& config : {GuidanceConfig{}, blended, stiff, gvi_like()}) {
    PathFollower f(config);
    Vehicle v;
    const Path path{at(3, 0), at(3, 3), at(0, 3)};
    test::AllocationWindow window;
    ASSERT_TRUE(f.set_path(path, v.pose).ok());
    for (TimeNs t = 0; t < 20 * kNsPerS; t += 20 * kNsPerMs) v.step(f.update(t, v.pose), 0.02);
    ASSERT_TRUE(f.set_config(config).ok());
    EXPECT_EQ(window.allocations(), 0U) << config.corner_blend_m;
  }
}

// What the setpoints of one flight did at a corner: the closest the reference came to the corner point, its speed
// there, the largest acceleration across the direction of travel, the largest step between two setpoints.
struct CornerTrace {
  double closest_m = 1e9;
  double speed_at_closest_mps = -1.0;
  double max_normal_accel_mps2 = 0.0;
  double max_step_m = 0.0;
  double max_speed_change_mps = 0.0;  ///< the largest change of the speed fed forward between two setpoints near it
  double max_speed_mps = 0.0;
  TimeNs duration_ns = 0;
  bool finished = false;
};

CornerTrace trace_corner(const GuidanceConfig& config, const Path& path, const Eigen::Vector3d& corner) {
  PathFollower f(config);
  Pose pose;
  pose.position = {0, 0, 1};
  CornerTrace out;
  if (!f.set_path(path, pose).ok()) return out;
  Eigen::Vector3d last = pose.position;
  double last_speed = 0.0;
  constexpr TimeNs kStep = 20 * kNsPerMs;
  for (TimeNs t = 0; t <= 60 * kNsPerS; t += kStep) {
    const GuidanceSetpoint sp = f.update(t, pose);
    const double speed = sp.velocity_enu_mps.norm();
    if ((sp.position_enu_m - corner).norm() < 0.5) {  // about the corner (a stop's last tick is not the arc's)
      out.max_speed_change_mps = std::max(out.max_speed_change_mps, std::abs(speed - last_speed));
    }
    last_speed = speed;
    if ((sp.position_enu_m - corner).norm() < out.closest_m) {
      out.closest_m = (sp.position_enu_m - corner).norm();
      out.speed_at_closest_mps = speed;
    }
    if (speed > 1e-6) {
      const Eigen::Vector3d along = sp.velocity_enu_mps / speed;
      const Eigen::Vector3d normal = sp.acceleration_enu_mps2 - sp.acceleration_enu_mps2.dot(along) * along;
      out.max_normal_accel_mps2 = std::max(out.max_normal_accel_mps2, normal.norm());
    }
    out.max_step_m = std::max(out.max_step_m, (sp.position_enu_m - last).norm());
    out.max_speed_mps = std::max(out.max_speed_mps, speed);
    last = sp.position_enu_m;
    pose.position = sp.position_enu_m;  // a vehicle that tracks perfectly: the reference alone
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(sp.yaw_rad, Eigen::Vector3d::UnitZ()));
    if (f.finished()) {
      out.finished = true;
      out.duration_ns = t;
      break;
    }
  }
  return out;
}

TEST(PathFollower, ABlendedCornerIsFlownOnAnArcWithinItsToleranceWithTheCentripetalAccelerationFedForward) {
  // A right angle between 2 m legs. Sharp (the cos⁴ rule), the reference stops on the corner point. Blended with
  // a 0.04 m tolerance the arc's half-width is b = 0.04 / tan(22.5°) = 0.0966 m, its radius R = b / tan 45° = b:
  // the reference brakes to v = √(1 · R) = 0.311 m/s before the arc and keeps it on the arc (1 m/s² across it),
  // passing 0.04 m inside the corner, with no jump in position or velocity.
  const Eigen::Vector3d corner(2, 0, 1);
  const Path path{at(2, 0), at(2, 2)};
  GuidanceConfig sharp;
  const CornerTrace a = trace_corner(sharp, path, corner);
  ASSERT_TRUE(a.finished);
  EXPECT_LT(a.closest_m, 1e-9);
  EXPECT_LT(a.speed_at_closest_mps, 0.1);    // the tick on the corner point: braked to (nearly) rest
  EXPECT_LT(a.max_normal_accel_mps2, 1e-9);  // a polyline: acceleration only along the path

  GuidanceConfig blended;
  blended.corner_blend_m = 0.3;
  blended.corner_blend_tolerance_m = 0.04;
  const CornerTrace b = trace_corner(blended, path, corner);
  ASSERT_TRUE(b.finished);
  EXPECT_NEAR(b.closest_m, 0.04, 2e-3);
  EXPECT_NEAR(b.speed_at_closest_mps, 0.311, 0.01);
  EXPECT_GT(b.max_normal_accel_mps2, 0.9);
  EXPECT_LT(b.max_normal_accel_mps2, 1.0 + 1e-6);
  EXPECT_LT(b.max_step_m, b.max_speed_mps * 0.02 + 1e-6);  // continuous: no setpoint jumps onto or off the arc
  // …and no step in the speed fed forward either: at most the along-path acceleration over one 20 ms tick.
  EXPECT_LT(b.max_speed_change_mps, blended.max_accel_mps2 * 0.02 + 1e-6);
  // Braking to 0.311 m/s instead of to rest (v/a: ≈ 1 s over constant speed) makes the corner ≈ 0.15 s quicker.
  EXPECT_LT(b.duration_ns, a.duration_ns - 100 * kNsPerMs);

  // A tighter tolerance gives a smaller arc, a slower corner; a stop is never blended.
  blended.corner_blend_tolerance_m = 0.01;
  const CornerTrace c = trace_corner(blended, path, corner);
  EXPECT_NEAR(c.closest_m, 0.01, 1e-3);
  EXPECT_LT(c.speed_at_closest_mps, b.speed_at_closest_mps);
  Path with_stop = path;
  with_stop[0].stop = true;
  const CornerTrace d = trace_corner(blended, with_stop, corner);
  ASSERT_TRUE(d.finished);
  EXPECT_LT(d.closest_m, 1e-9);
}

TEST(PathFollower, AWaypointsOwnBlendToleranceWidensItsArcAndTheArcIsTheOneCornerArcDescribes) {
  // The same right angle. The corner waypoint carries 0.1 m (guidance's own 0.04 m): b = min(0.3, 0.1 / tan 22.5°
  // = 0.241) = 0.241 m, R = b: flown at √(1 · 0.241) = 0.491 m/s, 0.1 m inside the corner, quicker than at 0.04 m.
  const Eigen::Vector3d corner(2, 0, 1);
  Path path{at(2, 0), at(2, 2)};
  GuidanceConfig blended;
  blended.corner_blend_m = 0.3;
  blended.corner_blend_tolerance_m = 0.04;
  const CornerTrace own = trace_corner(blended, path, corner);
  path[0].blend_tolerance_m = 0.1;
  const CornerTrace wide = trace_corner(blended, path, corner);
  ASSERT_TRUE(own.finished);
  ASSERT_TRUE(wide.finished);
  EXPECT_NEAR(own.closest_m, 0.04, 2e-3);
  EXPECT_NEAR(wide.closest_m, 0.1, 2e-3);
  EXPECT_NEAR(wide.speed_at_closest_mps, std::sqrt(0.1 / std::tan(0.125 * std::numbers::pi)), 0.01);
  EXPECT_LT(wide.duration_ns, own.duration_ns - 100 * kNsPerMs);
  EXPECT_LT(wide.max_step_m, wide.max_speed_mps * 0.02 + 1e-6);  // still continuous

  // corner_blend_half_width / corner_arc: the geometry guidance flies. The arc starts b before the corner on the
  // incoming leg, ends b after it on the outgoing one, and its middle passes the tolerance inside the corner.
  const Eigen::Vector3d before(0, 0, 1);
  const Eigen::Vector3d after(2, 2, 1);
  const double b = corner_blend_half_width(before, corner, after, 0.3, 0.1);
  EXPECT_NEAR(b, 0.1 / std::tan(0.125 * std::numbers::pi), 1e-9);
  const CornerArc arc = corner_arc(before, corner, after, b);
  EXPECT_LT((arc.point(0.0) - Eigen::Vector3d(2 - b, 0, 1)).norm(), 1e-9);
  EXPECT_LT((arc.point(1.0) - Eigen::Vector3d(2, b, 1)).norm(), 1e-9);
  EXPECT_NEAR((arc.point(0.5) - corner).norm(), 0.1, 1e-9);
  // Held by half a leg, by the blend's own size; none straight on, for a reversal, on a null leg.
  EXPECT_NEAR(corner_blend_half_width(Eigen::Vector3d(1.8, 0, 1), corner, after, 0.3, 0.1), 0.1, 1e-9);
  EXPECT_NEAR(corner_blend_half_width(before, corner, after, 0.2, 0.1), 0.2, 1e-9);
  EXPECT_EQ(corner_blend_half_width(before, corner, Eigen::Vector3d(3, 0, 1), 0.3, 0.1), 0.0);
  EXPECT_EQ(corner_blend_half_width(before, corner, Eigen::Vector3d(1, 0.01, 1), 0.3, 0.1), 0.0);
  EXPECT_EQ(corner_blend_half_width(corner, corner, after, 0.3, 0.1), 0.0);
}

TEST(PathFollower, TheYawSetpointsRateIsFedForward) {
  // A stop 0.05 m away with a heading 1 rad to the left: the turn runs at the 0.8 rad/s limit and the rate fed
  // forward is the setpoint's own (+0.8, counter-clockwise), then 0 once the heading is reached.
  GuidanceConfig config;
  PathFollower f(config);
  Pose pose = Pose::from_position_yaw({0, 0, 1}, 0.0);
  Waypoint turn = at(0.05, 0.0);
  turn.yaw_mode = YawMode::kFixed;
  turn.yaw_rad = 1.0;
  turn.stop = true;
  ASSERT_TRUE(f.set_path(Path{turn}, pose).ok());
  double max_rate = 0.0;
  double last_rate = -1.0;
  for (TimeNs t = 0; t <= 3 * kNsPerS; t += 20 * kNsPerMs) {
    const GuidanceSetpoint sp = f.update(t, pose);
    max_rate = std::max(max_rate, sp.yaw_rate_radps);
    last_rate = sp.yaw_rate_radps;
    pose = Pose::from_position_yaw(sp.position_enu_m, sp.yaw_rad);
  }
  EXPECT_TRUE(f.finished());
  EXPECT_NEAR(max_rate, config.max_yaw_rate_radps, 1e-9);
  EXPECT_NEAR(last_rate, 0.0, 1e-12);
}

TEST(PathFollower, SetConfigRefusesABadConfigOrANewStorageSize) {
  PathFollower f(GuidanceConfig{});
  GuidanceConfig bad;
  bad.corner_blend_m = -0.1;
  ASSERT_FALSE(f.set_config(bad).ok());
  EXPECT_NE(f.set_config(bad).error().message.find("corner_blend_m"), std::string::npos);
  bad = GuidanceConfig{};
  bad.corner_blend_tolerance_m = 0.0;
  ASSERT_FALSE(validate(bad).ok());
  EXPECT_NE(validate(bad).error().message.find("corner_blend_tolerance_m"), std::string::npos);
  GuidanceConfig bigger;
  bigger.max_waypoints *= 2;
  ASSERT_FALSE(f.set_config(bigger).ok());
  EXPECT_NE(f.set_config(bigger).error().message.find("max_waypoints"), std::string::npos);
  GuidanceConfig slower;
  slower.nominal_speed_mps = 0.5;
  ASSERT_TRUE(f.set_config(slower).ok());
  EXPECT_EQ(f.config().nominal_speed_mps, 0.5);
}

TEST(PathFollower, ALateralAccelerationLimitSlowsACornerBetweenShortChords) {
  // A 30° bend whose outgoing chord is 0.1 m long stands for an arc of R = ½·0.1 / tan 15° = 0.187 m: at 1 m/s²
  // of lateral acceleration √(a·R) = 0.432 m/s, below the cos⁴ rule's 0.5625. Off, the cos⁴ rule alone holds.
  const Eigen::Vector3d bend(5, 0, 1);
  const Eigen::Vector3d dir(std::cos(0.5236), std::sin(0.5236), 0);
  const Path bent{at(5, 0), Waypoint{bend + 0.1 * dir}, Waypoint{bend + 5.0 * dir}};
  for (const double lateral : {0.0, 1.0}) {
    GuidanceConfig config;
    config.max_lateral_accel_mps2 = lateral;
    PathFollower f(config);
    Vehicle v;
    v.pose.position = {0, 0, 1};
    ASSERT_TRUE(f.set_path(bent, v.pose).ok());
    double bend_speed = -1;
    ASSERT_TRUE(fly(f, v, 60 * kNsPerS, &bend_speed, bend).finished);
    EXPECT_NEAR(bend_speed, lateral > 0.0 ? 0.432 : 0.5625, 0.05) << lateral;
  }
  GuidanceConfig bad;
  bad.max_lateral_accel_mps2 = -1.0;
  ASSERT_FALSE(validate(bad).ok());
  EXPECT_NE(validate(bad).error().message.find("max_lateral_accel_mps2"), std::string::npos);
}

TEST(GuidanceConfig, ValidationNamesTheBadField) {
  GuidanceConfig c;
  c.nominal_speed_mps = 0;
  const Status s = validate(c);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("nominal_speed_mps"), std::string::npos);
  GuidanceConfig lag;
  lag.max_lag_m = -0.1;
  const Status l = validate(lag);
  ASSERT_FALSE(l.ok());
  EXPECT_NE(l.error().message.find("max_lag_m"), std::string::npos);
  EXPECT_TRUE(validate(GuidanceConfig{}).ok());
}

TEST(PathFollower, ReferenceTimeOfAStraightLineIsItsSpeedProfile) {
  PathFollower f(GuidanceConfig{});  // 1 m/s, 1 m/s²: 1 s and 0.5 m up, 9 m at 1 m/s, 1 s and 0.5 m down
  const Path path{at(0, 0), at(10, 0)};
  const double t = f.reference_time_s(path, 20 * kNsPerMs, 600 * kNsPerS);
  EXPECT_NEAR(t, 11.0, 0.1);
  EXPECT_TRUE(f.finished());
  // Capped: a flight longer than the limit is the limit.
  EXPECT_DOUBLE_EQ(f.reference_time_s(path, 20 * kNsPerMs, 5 * kNsPerS), 5.0);
}

TEST(PathFollower, ReferenceTimeIsTheFlightOfAVehicleAlwaysAtItsSetpoint) {
  // Corners with arcs, a stop that turns the heading, a corner at a capped speed: what the time covers beside
  // the straight profile.
  Path path{at(0, 0), at(3, 0), at(3, 3), at(1, 4), at(1, 6)};
  path[2].stop = true;
  path[2].yaw_mode = YawMode::kFixed;
  path[2].yaw_rad = std::numbers::pi;
  path[3].max_speed_mps = 0.5;
  PathFollower predict(gvi_like());
  const double predicted = predict.reference_time_s(path, 20 * kNsPerMs, 600 * kNsPerS);
  // The same path flown by a vehicle that is where its setpoint puts it, from the path's start.
  PathFollower fly_it(gvi_like());
  Pose pose = Pose::from_position_yaw(path.front().position_enu_m, 0.0);
  ASSERT_TRUE(fly_it.set_path(path, pose).ok());
  TimeNs t = 0;
  for (; !fly_it.finished() && t < 600 * kNsPerS; t += 20 * kNsPerMs) {
    const GuidanceSetpoint sp = fly_it.update(t, pose);
    pose = Pose::from_position_yaw(sp.position_enu_m, sp.yaw_rad);
  }
  ASSERT_TRUE(fly_it.finished());
  EXPECT_DOUBLE_EQ(predicted, 1e-9 * static_cast<double>(t));
  // Longer than the chords at cruise speed plus the stop's half turn at the yaw rate; no allocation; and the
  // follower flies the next path from its own clock as a fresh one does.
  double length = 0.0;
  for (std::size_t i = 1; i < path.size(); ++i) length += (path[i].position_enu_m - path[i - 1].position_enu_m).norm();
  EXPECT_GT(predicted, length / 1.0 + 0.5 * std::numbers::pi / gvi_like().max_yaw_rate_radps);
  test::AllocationWindow window;
  EXPECT_DOUBLE_EQ(predict.reference_time_s(path, 20 * kNsPerMs, 600 * kNsPerS), predicted);
  EXPECT_EQ(window.allocations(), 0U);
  Vehicle v;
  PathFollower fresh(GuidanceConfig{});
  const Path next{at(0, 0), at(4, 0)};
  ASSERT_TRUE(predict.set_config(GuidanceConfig{}).ok());
  ASSERT_TRUE(predict.set_path(next, v.pose).ok());
  ASSERT_TRUE(fresh.set_path(next, v.pose).ok());
  Vehicle w;
  const Flight a = fly(predict, v, 30 * kNsPerS);
  const Flight b = fly(fresh, w, 30 * kNsPerS);
  EXPECT_TRUE(a.finished);
  EXPECT_EQ(a.duration_ns, b.duration_ns);
}

TEST(PathFollower, ReferenceTimeOfARefusedPathIsNotANumber) {
  PathFollower f(GuidanceConfig{});
  Path path{at(0, 0), at(1, 0)};
  path[1].position_enu_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(f.reference_time_s(path, 20 * kNsPerMs, 60 * kNsPerS)));
  EXPECT_TRUE(std::isnan(f.reference_time_s(Path{at(0, 0), at(1, 0)}, 0, 60 * kNsPerS)));
  EXPECT_EQ(f.reference_time_s(Path{}, 20 * kNsPerMs, 60 * kNsPerS), 0.0);
}

}  // namespace
}  // namespace ballast::mission
