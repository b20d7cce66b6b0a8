// Deskewing a sweep: points of a static scene seen by a turning, moving sensor line up again in the
// sensor frame at the sweep's end — with the rotation from the IMU between sparse odometry samples, and
// without allocating.
#include "fc/deskew.hpp"

#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "support/alloc_counter.hpp"

namespace ballast::fc {
namespace {

constexpr std::uint16_t kRings = 4;
constexpr std::uint16_t kColumns = 64;
constexpr TimeNs kSweepNs = 100 * kNsPerMs;
constexpr TimeNs kArrivalNs = 10 * kNsPerS;             // executive time of the last column
constexpr TimeNs kSensorClockOffsetNs = 777 * kNsPerS;  // the LiDAR's own clock is unrelated

double yaw_at(TimeNs t_ns, double rate_radps) { return rate_radps * 1e-9 * static_cast<double>(t_ns - kArrivalNs); }

Eigen::Vector3d position_at(TimeNs t_ns, const Eigen::Vector3d& velocity) {
  return velocity * 1e-9 * static_cast<double>(t_ns - kArrivalNs);
}

// A sweep of a static scene: column c is seen at time t_c from the body pose at t_c; the points are the
// scene's points expressed in the sensor frame at t_c.
struct Sweep {
  LidarScan scan;
  std::vector<Eigen::Vector3d> world;  // the true point of every pixel
};

Sweep make_sweep(double yaw_rate_radps, const Eigen::Vector3d& velocity, const Pose& body_to_lidar) {
  Sweep s;
  s.scan.reset(kRings, kColumns);
  s.world.resize(s.scan.size());
  for (std::size_t c = 0; c < kColumns; ++c) {
    const TimeNs t_host = kArrivalNs - kSweepNs + static_cast<TimeNs>(c) * kSweepNs / (kColumns - 1);
    s.scan.column_stamp_ns[c] = t_host + kSensorClockOffsetNs;
    s.scan.column_valid[c] = 1;
    const Pose body = Pose::from_position_yaw(position_at(t_host, velocity), yaw_at(t_host, yaw_rate_radps));
    const Pose sensor = body.compose(body_to_lidar);
    for (std::size_t r = 0; r < kRings; ++r) {
      const double azimuth = 2 * std::numbers::pi * static_cast<double>(c) / kColumns;
      const Eigen::Vector3d p_world(3.0 * std::cos(azimuth), 2.0 * std::sin(azimuth), 0.3 * static_cast<double>(r));
      const std::size_t i = s.scan.index(r, c);
      s.world[i] = p_world;
      s.scan.points_sensor[i] = sensor.inverse().transform(p_world).cast<float>();
    }
  }
  s.scan.missing_columns = 0;
  s.scan.stamp_ns = s.scan.column_stamp_ns[0];
  return s;
}

double worst_error_m(const Sweep& s, const DeskewResult& d, const std::vector<Eigen::Vector3f>& out) {
  double worst = 0.0;
  for (std::size_t i = 0; i < s.scan.size(); ++i) {
    const Eigen::Vector3d p = d.sensor_end_world.transform(out[i].cast<double>());
    worst = std::max(worst, (p - s.world[i]).norm());
  }
  return worst;
}

TEST(Deskew, ImuRotationAndOdometryTranslationRealignTheSweep) {
  const double yaw_rate = 1.5;                    // rad/s: 8.6° during the sweep
  const Eigen::Vector3d velocity(1.0, 0.5, 0.0);  // m/s
  Pose mount;
  mount.position = {0.05, 0.0, 0.12};
  const Sweep s = make_sweep(yaw_rate, velocity, mount);

  MotionHistory h;
  // Odometry at 50 Hz but with the attitude frozen at the sweep's end: only the IMU knows the turn.
  for (TimeNs t = kArrivalNs - 300 * kNsPerMs; t <= kArrivalNs + 40 * kNsPerMs; t += 20 * kNsPerMs) {
    OdometrySample o;
    o.stamp_ns = t;
    const Eigen::Vector3d p = position_at(t, velocity);
    o.position_enu_m = {p.x(), p.y(), p.z()};
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw_at(kArrivalNs, yaw_rate), Eigen::Vector3d::UnitZ()));
    o.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
    h.push_odometry(o);
  }
  for (TimeNs t = kArrivalNs - 300 * kNsPerMs; t <= kArrivalNs; t += 5 * kNsPerMs) {
    h.push_gyro({t, {0.0F, 0.0F, static_cast<float>(yaw_rate)}});
  }
  std::vector<Eigen::Vector3f> out(s.scan.size());
  test::AllocationWindow window;
  const DeskewResult d = deskew_scan(s.scan, kArrivalNs, h, mount, out);
  EXPECT_EQ(window.allocations(), 0U);
  ASSERT_TRUE(d.ok);
  EXPECT_TRUE(d.used_gyro);
  EXPECT_EQ(d.end_ns, kArrivalNs);
  EXPECT_LT(worst_error_m(s, d, out), 2e-3) << "every point back on the scene (float precision)";

  // The same sweep placed without motion compensation is off by centimetres to decimetres.
  std::vector<Eigen::Vector3f> raw(s.scan.points_sensor.begin(), s.scan.points_sensor.end());
  EXPECT_GT(worst_error_m(s, d, raw), 0.2);
}

TEST(Deskew, WithoutImuTheOdometryAttitudeIsSlerped) {
  const double yaw_rate = 1.0;
  const Sweep s = make_sweep(yaw_rate, Eigen::Vector3d::Zero(), Pose{});
  MotionHistory h;
  for (TimeNs t = kArrivalNs - 200 * kNsPerMs; t <= kArrivalNs + 20 * kNsPerMs; t += 20 * kNsPerMs) {
    OdometrySample o;
    o.stamp_ns = t;
    const Eigen::Quaterniond q(Eigen::AngleAxisd(yaw_at(t, yaw_rate), Eigen::Vector3d::UnitZ()));
    o.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
    h.push_odometry(o);
  }
  std::vector<Eigen::Vector3f> out(s.scan.size());
  const DeskewResult d = deskew_scan(s.scan, kArrivalNs, h, Pose{}, out);
  ASSERT_TRUE(d.ok);
  EXPECT_FALSE(d.used_gyro);
  EXPECT_LT(worst_error_m(s, d, out), 2e-3) << "a constant turn is exactly what slerp interpolates";
}

TEST(Deskew, RefusesToPlaceAScanBeforeAnyOdometry) {
  const Sweep s = make_sweep(0.0, Eigen::Vector3d::Zero(), Pose{});
  MotionHistory h;
  h.push_gyro({kArrivalNs, {0, 0, 0}});
  std::vector<Eigen::Vector3f> out(s.scan.size());
  EXPECT_FALSE(deskew_scan(s.scan, kArrivalNs, h, Pose{}, out).ok);
}

TEST(Deskew, MissingColumnsStayEmpty) {
  Sweep s = make_sweep(0.5, Eigen::Vector3d::Zero(), Pose{});
  s.scan.column_valid[10] = 0;
  for (std::size_t r = 0; r < kRings; ++r) {
    s.scan.points_sensor[s.scan.index(r, 10)] = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  }
  MotionHistory h;
  h.push_odometry(OdometrySample{kArrivalNs, {}, {}, {1, 0, 0, 0}});
  std::vector<Eigen::Vector3f> out(s.scan.size());
  ASSERT_TRUE(deskew_scan(s.scan, kArrivalNs, h, Pose{}, out).ok);
  for (std::size_t r = 0; r < kRings; ++r) EXPECT_FALSE(out[s.scan.index(r, 10)].allFinite());
  EXPECT_TRUE(out[s.scan.index(0, 11)].allFinite());
}

TEST(MotionHistory, DropsSamplesThatDoNotAdvanceInTime) {
  MotionHistory h;
  h.push_gyro({100, {0, 0, 1}});
  h.push_gyro({100, {0, 0, 2}});
  h.push_gyro({90, {0, 0, 3}});
  h.push_odometry(OdometrySample{50, {}, {}, {1, 0, 0, 0}});
  h.push_odometry(OdometrySample{40, {}, {}, {1, 0, 0, 0}});
  EXPECT_EQ(h.gyro_count(), 1U);
  EXPECT_EQ(h.odometry_count(), 1U);
  EXPECT_EQ(h.dropped_out_of_order(), 3U);
}

TEST(MotionHistory, GyroRotationIntegratesPiecewiseConstantRates) {
  MotionHistory h;
  h.push_gyro({0, {0, 0, 1.0F}});             // 1 rad/s from t = 0 ...
  h.push_gyro({kNsPerS / 2, {0, 0, -2.0F}});  // ... then −2 rad/s from 0.5 s
  // From t = 0.25 s to 0.75 s: +0.25 rad then −0.5 rad = −0.25 rad; q(from) = q(to) · result.
  const Eigen::Quaterniond q = h.gyro_rotation(kNsPerS / 4, 3 * kNsPerS / 4);
  const Eigen::AngleAxisd aa(q);
  EXPECT_NEAR(aa.angle() * aa.axis().z(), 0.25, 1e-9) << "from is 0.25 rad ahead of to";
}

TEST(MotionHistory, OldestSamplesAreOverwrittenWhenFull) {
  MotionHistory h;
  for (std::size_t i = 0; i < MotionHistory::kGyroCapacity + 10; ++i) {
    h.push_gyro({static_cast<TimeNs>(i + 1) * kNsPerMs, {0, 0, 0}});
  }
  EXPECT_EQ(h.gyro_count(), MotionHistory::kGyroCapacity);
  EXPECT_FALSE(h.gyro_covers(5 * kNsPerMs, 20 * kNsPerMs, kNsPerMs)) << "the first 10 ms were overwritten";
  EXPECT_TRUE(h.gyro_covers(20 * kNsPerMs, 100 * kNsPerMs, kNsPerMs));
}

}  // namespace
}  // namespace ballast::fc
