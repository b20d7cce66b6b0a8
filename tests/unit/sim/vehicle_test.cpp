#include "sim/vehicle.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

namespace ballast::sim {
namespace {

constexpr double kDt = 1.0 / 400.0;

VehicleSpec quiet_spec() {
  VehicleSpec spec;
  spec.disturbance_accel_sigma_mps2 = 0;
  return spec;
}

double tilt_deg(const Pose& p) {
  const Eigen::Vector3d z = p.orientation * Eigen::Vector3d::UnitZ();
  return std::acos(std::clamp(z.z(), -1.0, 1.0)) * 180.0 / std::numbers::pi;
}

TEST(Multirotor, HoversInPlace) {
  Multirotor m(quiet_spec(), Pose::from_position_yaw({1, 2, 1}, 0.4), 1);
  for (int i = 0; i < 4000; ++i) m.step(kDt);
  EXPECT_LT((m.state().pose.position - Eigen::Vector3d(1, 2, 1)).norm(), 1e-6);
  EXPECT_NEAR(m.state().pose.yaw_rad(), 0.4, 1e-9);
}

TEST(Multirotor, TracksAPositionStepWithBoundedOvershoot) {
  Multirotor m(quiet_spec(), Pose::from_position_yaw({0, 0, 1}, 0), 1);
  Setpoint sp;
  sp.position_enu_m = {2.0, 0.0, 1.0};
  m.set_setpoint(sp);
  double max_x = 0;
  double x_at_8s = 0;
  double t90 = -1;
  for (int i = 1; i <= 4000; ++i) {
    m.step(kDt);
    const double x = m.state().pose.position.x();
    max_x = std::max(max_x, x);
    if (t90 < 0 && x >= 1.8) t90 = i * kDt;
    if (i == 3200) x_at_8s = x;
  }
  // Moves (no teleport), reaches 90 % in a few seconds, overshoots by less than 10 %, settles.
  EXPECT_GT(t90, 1.0);
  EXPECT_LT(t90, 4.0);
  EXPECT_LT(max_x, 2.2);
  EXPECT_NEAR(x_at_8s, 2.0, 0.03);
  EXPECT_NEAR(m.state().pose.position.x(), 2.0, 0.01);
  EXPECT_NEAR(m.state().pose.position.z(), 1.0, 0.02);  // the altitude holds through the manoeuvre
}

TEST(Multirotor, RespectsSpeedTiltAndYawRateLimits) {
  VehicleSpec spec = quiet_spec();
  spec.max_speed_xy_mps = 1.0;
  spec.max_speed_up_mps = 0.5;
  spec.max_tilt_deg = 20;
  spec.max_yaw_rate_deg_s = 45;
  Multirotor m(spec, Pose::from_position_yaw({0, 0, 1}, 0), 1);
  Setpoint sp;
  sp.position_enu_m = {30.0, 10.0, 6.0};
  sp.yaw_rad = 3.0;
  m.set_setpoint(sp);
  double max_xy = 0;
  double max_up = 0;
  double max_tilt = 0;
  double max_yaw_rate = 0;
  double previous_yaw = 0;
  for (int i = 0; i < 4000; ++i) {
    m.step(kDt);
    max_xy = std::max(max_xy, m.state().velocity_enu_mps.head<2>().norm());
    max_up = std::max(max_up, m.state().velocity_enu_mps.z());
    max_tilt = std::max(max_tilt, tilt_deg(m.state().pose));
    const double yaw = m.state().pose.yaw_rad();
    max_yaw_rate = std::max(max_yaw_rate, std::abs(wrap_angle_rad(yaw - previous_yaw)) / kDt);
    previous_yaw = yaw;
  }
  EXPECT_LE(max_xy, 1.0 * 1.03);  // the velocity loop may overshoot its limited setpoint slightly
  EXPECT_GT(max_xy, 0.95);        // ... but it does fly at the limit
  EXPECT_LE(max_up, 0.5 * 1.05);
  EXPECT_LE(max_tilt, 20.0 + 0.5);
  EXPECT_LE(max_yaw_rate * 180.0 / std::numbers::pi, 45.0 * 1.05);
  EXPECT_NEAR(m.state().pose.yaw_rad(), 3.0, 1e-3);
}

TEST(Multirotor, AYawRateFeedForwardRemovesTheLagBehindATurningSetpoint) {
  // A heading setpoint turning at 0.7 rad/s for 2 s: the P loop alone (MC_YAW_P 2.8) trails it by
  // 0.7 / 2.8 = 0.25 rad once the ramp is established; with the rate fed forward it keeps up.
  double lag_rad[2] = {0.0, 0.0};
  for (const bool feed_forward : {false, true}) {
    Multirotor m(quiet_spec(), Pose::from_position_yaw({0, 0, 1}, 0.0), 1);
    Setpoint sp;
    sp.position_enu_m = {0, 0, 1};
    for (int i = 1; i <= 800; ++i) {
      sp.yaw_rad = 0.7 * i * kDt;
      sp.yaw_rate_radps = feed_forward ? 0.7 : 0.0;
      m.set_setpoint(sp);
      m.step(kDt);
    }
    lag_rad[feed_forward ? 1 : 0] = wrap_angle_rad(sp.yaw_rad - m.state().pose.yaw_rad());
  }
  EXPECT_NEAR(lag_rad[0], 0.25, 0.01);
  EXPECT_LT(std::abs(lag_rad[1]), 0.01);
}

TEST(Multirotor, DisturbanceGivesATrackingErrorThatIsSeeded) {
  VehicleSpec spec;
  spec.disturbance_accel_sigma_mps2 = 0.2;
  Multirotor a(spec, Pose::from_position_yaw({0, 0, 1}, 0), 9);
  Multirotor b(spec, Pose::from_position_yaw({0, 0, 1}, 0), 9);
  Multirotor c(spec, Pose::from_position_yaw({0, 0, 1}, 0), 10);
  double max_error = 0;
  for (int i = 0; i < 4000; ++i) {
    a.step(kDt);
    b.step(kDt);
    c.step(kDt);
    max_error = std::max(max_error, (a.state().pose.position - Eigen::Vector3d(0, 0, 1)).norm());
  }
  EXPECT_GT(max_error, 0.005);  // the robot really wobbles ...
  EXPECT_LT(max_error, 0.3);    // ... but holds its position
  EXPECT_EQ(a.state().pose.position, b.state().pose.position);
  EXPECT_NE(a.state().pose.position, c.state().pose.position);
}

TEST(Imu, MeasuresGravityAtHoverWithTheConfiguredNoise) {
  ImuSpec spec;
  ImuModel imu(spec, 3);
  const int n = 20000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double sum2_x = 0;
  const Eigen::Quaterniond level = Eigen::Quaterniond::Identity();
  for (int i = 0; i < n; ++i) {
    const ImuSample s = imu.sample(i * imu.period_ns(), Eigen::Vector3d::Zero(), level, Eigen::Vector3d::Zero());
    sum += s.accel_flu_mps2;
    sum2_x += s.accel_flu_mps2.x() * s.accel_flu_mps2.x();
  }
  const Eigen::Vector3d mean = sum / n;
  EXPECT_NEAR(mean.z(), kGravityMps2, 0.01);  // specific force points up at hover
  EXPECT_NEAR(mean.x(), 0.0, 0.01);
  const double sigma = std::sqrt(sum2_x / n - mean.x() * mean.x());
  const double expected = spec.accel_noise_density * std::sqrt(spec.rate_hz);
  EXPECT_NEAR(sigma, expected, 0.2 * expected);
  // Rolled 90° about x, the body y axis points up: the specific force reads +g along y.
  const Eigen::Quaterniond rolled(Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()));
  const ImuSample s = imu.sample(0, Eigen::Vector3d::Zero(), rolled, Eigen::Vector3d(0.1, 0, 0));
  EXPECT_NEAR(s.accel_flu_mps2.y(), kGravityMps2, 0.05);
  EXPECT_NEAR(s.gyro_flu_radps.x(), 0.1, 0.01);
}

TEST(Battery, HoverEnduranceIsAboutTenMinutes) {
  BatteryModel b{BatterySpec{}};
  double t = 0;
  while (b.remaining_fraction() > 0.0 && t < 3600) {
    b.step(0.1, 0.0);
    t += 0.1;
  }
  EXPECT_GT(t, 9 * 60.0);
  EXPECT_LT(t, 12 * 60.0);
  BatteryModel fast{BatterySpec{}};
  BatteryModel slow{BatterySpec{}};
  for (int i = 0; i < 600; ++i) {
    fast.step(0.1, 2.0);
    slow.step(0.1, 0.0);
  }
  EXPECT_LT(fast.remaining_fraction(), slow.remaining_fraction());
  EXPECT_LT(fast.voltage_v(), 16.8);
}

}  // namespace
}  // namespace ballast::sim
