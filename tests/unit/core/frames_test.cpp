#include "core/frames.hpp"

#include <numbers>

#include <gtest/gtest.h>

namespace ballast {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-12) {
  EXPECT_NEAR((a - b).norm(), 0.0, tol) << "a = " << a.transpose() << ", b = " << b.transpose();
}

TEST(Frames, EnuPointMapsToNedBySwappingAxesAndFlippingUp) {
  // 1 m east, 2 m north, 3 m up is 2 m north, 1 m east, 3 m down.
  expect_near(frames::enu_to_ned({1, 2, 3}), {2, 1, -3});
  expect_near(frames::ned_to_enu({2, 1, -3}), {1, 2, 3});
}

TEST(Frames, FluBodyVectorMapsToFrd) {
  // Forward stays forward; left becomes -right; up becomes -down.
  expect_near(frames::flu_to_frd({1, 2, 3}), {1, -2, -3});
  expect_near(frames::frd_to_flu({1, -2, -3}), {1, 2, 3});
}

TEST(Frames, LevelBodyFacingEastHasNedYawOfHalfPi) {
  // ENU yaw 0 faces east; in NED, east is yaw +pi/2 (clockwise from north).
  EXPECT_NEAR(frames::yaw_enu_to_ned(0.0), kPi / 2, 1e-12);
  EXPECT_NEAR(frames::yaw_enu_to_ned(kPi / 2), 0.0, 1e-12);   // facing north
  EXPECT_NEAR(frames::yaw_enu_to_ned(-kPi / 2), kPi, 1e-12);  // facing south
  EXPECT_NEAR(frames::yaw_ned_to_enu(kPi / 2), 0.0, 1e-12);
}

TEST(Frames, QuaternionConversionAgreesWithVectorConversion) {
  // For any attitude, rotating a body vector then converting to NED must equal converting the body
  // vector to FRD then rotating with the NED/FRD quaternion.
  const Eigen::Quaterniond q_enu_flu = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                                                          Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitY()) *
                                                          Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond q_ned_frd = frames::enu_flu_to_ned_frd(q_enu_flu);
  for (const Eigen::Vector3d& v_flu :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0.3, -2, 5)}) {
    expect_near(frames::enu_to_ned(q_enu_flu * v_flu), q_ned_frd * frames::flu_to_frd(v_flu));
  }
  // And the round trip is the identity rotation.
  EXPECT_NEAR(frames::ned_frd_to_enu_flu(q_ned_frd).angularDistance(q_enu_flu), 0.0, 1e-12);
}

TEST(Frames, YawOfConvertedPoseMatchesYawConversion) {
  for (double yaw : {-3.0, -1.0, 0.0, 0.4, 2.5}) {
    const Pose enu = Pose::from_position_yaw({1, 2, 3}, yaw);
    const Pose ned = frames::pose_enu_to_ned(enu);
    // NED yaw: heading of body x in the NED xy-plane.
    const Eigen::Vector3d x_ned = ned.orientation * Eigen::Vector3d::UnitX();
    EXPECT_NEAR(wrap_angle_rad(std::atan2(x_ned.y(), x_ned.x()) - frames::yaw_enu_to_ned(yaw)), 0.0, 1e-12);
    expect_near(ned.position, {2, 1, -3});
    const Pose back = frames::pose_ned_to_enu(ned);
    expect_near(back.position, enu.position);
    EXPECT_NEAR(back.yaw_rad(), wrap_angle_rad(yaw), 1e-12);
  }
}

TEST(Geometry, ComposeAndInverseAreConsistent) {
  const Pose a = Pose::from_position_yaw({1, 0, 0}, kPi / 2);
  const Pose b = Pose::from_position_yaw({2, 0, 0}, 0.0);
  const Pose ab = a.compose(b);
  expect_near(ab.position, {1, 2, 0});  // b's x axis points along a's y
  const Pose identity = ab.compose(ab.inverse());
  expect_near(identity.position, Eigen::Vector3d::Zero());
  EXPECT_NEAR(identity.orientation.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
}

TEST(Geometry, WrapAngleStaysInHalfOpenInterval) {
  EXPECT_NEAR(wrap_angle_rad(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle_rad(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle_rad(-3 * kPi / 2), kPi / 2, 1e-12);
  EXPECT_NEAR(wrap_angle_rad(0.25), 0.25, 1e-15);
}

TEST(Time, ConversionsRoundToNearestNanosecond) {
  EXPECT_EQ(seconds_to_ns(1.5), 1'500'000'000);
  EXPECT_EQ(seconds_to_ns(-0.000000001), -1);
  EXPECT_EQ(period_ns_from_hz(100.0), 10'000'000);
  EXPECT_EQ(period_ns_from_hz(0.0), 0);
  EXPECT_DOUBLE_EQ(ns_to_seconds(2'500'000'000), 2.5);
}

}  // namespace
}  // namespace ballast
