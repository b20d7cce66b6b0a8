// What each emulated device reports from the simulator's state (sim/serve_devices.hpp), checked against
// the drivers' own conversions the other way and against hand-computed frames; host:port parsing; the
// LiDAR frame in progress that the Ouster emulator sends column by column.
#include "sim/serve_devices.hpp"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/vn100/vn100_protocol.hpp"
#include "sim/serve.hpp"
#include "sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

namespace vn = drivers::vn100;
namespace ml = drivers::mavlink;
namespace ouster = drivers::ouster;
constexpr double kPi = std::numbers::pi;

ImuSample tilted_sample() {
  ImuSample s;
  s.stamp_ns = 1'234'567'500;
  s.accel_flu_mps2 = {0.3, -0.2, 9.7};
  s.gyro_flu_radps = {0.01, -0.02, 0.4};
  s.orientation_enu_flu = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
                          Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitY()) *
                          Eigen::AngleAxisd(-0.04, Eigen::Vector3d::UnitX());
  s.has_orientation = true;
  return s;
}

TEST(ServeDevices, Vn100MeasurementRoundTripsThroughTheWireAndTheDriver) {
  const ImuSample s = tilted_sample();
  const vn::Vn100Measurement m = vn100_measurement(s, 5 * kNsPerMs, 1.0);
  std::array<std::uint8_t, vn::Vn100Parser::kMaxPacket> packet{};
  const std::size_t n = vn::write_common_packet(m, kVn100ServedFields, packet);
  ASSERT_EQ(n, vn::common_packet_size(kVn100ServedFields));
  vn::Vn100Measurement decoded;
  ASSERT_TRUE(vn::decode_common_payload(kVn100ServedFields, std::span(packet).subspan(4, n - 6), decoded));
  ImuSample back;
  ASSERT_TRUE(vn::to_imu_sample(decoded, 42, back));
  EXPECT_EQ(back.sensor_time_ns, 1'234'567'500U);
  EXPECT_LT((back.accel_flu_mps2 - s.accel_flu_mps2).norm(), 1e-5);
  EXPECT_LT((back.gyro_flu_radps - s.gyro_flu_radps).norm(), 1e-6);
  EXPECT_LT(back.orientation_enu_flu.angularDistance(s.orientation_enu_flu), 1e-6);
}

TEST(ServeDevices, Vn100AnglesAreNedFrd) {
  ImuSample s;
  s.orientation_enu_flu = Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));  // facing north
  s.accel_flu_mps2 = {0, 0, 9.80665};
  s.gyro_flu_radps = {0, 0, 0.5};  // turning left (counter-clockwise seen from above)
  const vn::Vn100Measurement m = vn100_measurement(s, 5 * kNsPerMs, 0.0);
  EXPECT_NEAR(m.yaw_pitch_roll_deg.x(), 0.0, 1e-4) << "north is yaw 0 in NED";
  EXPECT_NEAR(m.yaw_pitch_roll_deg.y(), 0.0, 1e-4);
  EXPECT_NEAR(m.accel_frd_mps2.z(), -9.80665, 1e-5) << "specific force up is −z in FRD";
  EXPECT_NEAR(m.angular_rate_frd_radps.z(), -0.5, 1e-6) << "a left turn is negative yaw rate about z down";
  // Facing magnetic north, level: the field is forward and down.
  EXPECT_NEAR(m.mag_frd_gauss.x(), kEarthFieldNedGauss.x(), 1e-6);
  EXPECT_NEAR(m.mag_frd_gauss.y(), 0.0, 1e-6);
  EXPECT_NEAR(m.mag_frd_gauss.z(), kEarthFieldNedGauss.z(), 1e-6);
  EXPECT_NEAR(m.delta_theta_deg.z(), -0.5 * 0.005 * 180 / kPi, 1e-5);
  EXPECT_NEAR(m.pressure_kpa, 101.325, 1e-4);
}

TEST(ServeDevices, OusterImuSampleIsInTheSensorFrame) {
  ImuSample s;
  s.stamp_ns = 10 * kNsPerMs;
  s.accel_flu_mps2 = {1.0, 0.0, 9.8};
  s.gyro_flu_radps = {0.0, 0.0, 0.2};
  Pose mount;
  mount.orientation = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ());  // sensor x = body y
  const ouster::OusterImuSample o = ouster_imu_sample(s, mount);
  EXPECT_EQ(o.sys_timestamp_ns, 10U * kNsPerMs);
  EXPECT_EQ(o.accel_timestamp_ns, o.gyro_timestamp_ns);
  EXPECT_NEAR(o.accel_sensor_mps2.x(), 0.0, 1e-12);
  EXPECT_NEAR(o.accel_sensor_mps2.y(), -1.0, 1e-12) << "body forward is sensor −y";
  EXPECT_NEAR(o.accel_sensor_mps2.z(), 9.8, 1e-12);
  EXPECT_NEAR(o.gyro_sensor_radps.z(), 0.2, 1e-12);
}

TEST(ServeDevices, Px4VehicleIsNedFrdWithTheBattery) {
  VehicleState v;
  v.pose.position = {1.0, 2.0, 3.0};
  v.pose.orientation = Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ());
  v.velocity_enu_mps = {0.5, 0.0, -0.1};
  v.angular_velocity_flu_radps = {0.0, 0.1, 0.2};
  BatteryState b;
  b.voltage_v = 15.9;
  b.current_a = 27.0;
  b.remaining_fraction = 0.734;
  BatterySpec spec;
  const hil::Px4VehicleNed n = px4_vehicle(v, b, spec);
  EXPECT_EQ(n.position_ned_m, Eigen::Vector3d(2.0, 1.0, -3.0));
  EXPECT_EQ(n.velocity_ned_mps, Eigen::Vector3d(0.0, 0.5, 0.1));
  EXPECT_EQ(n.angular_velocity_frd_radps, Eigen::Vector3d(0.0, -0.1, -0.2));
  const Eigen::Vector3d nose_ned = n.orientation_ned_frd * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(nose_ned.x(), 1.0, 1e-12) << "ENU yaw 90° faces north";
  EXPECT_EQ(n.battery_remaining_pct, 73);
  EXPECT_NEAR(n.battery_consumed_mah, 0.266 * spec.capacity_mah, 1e-9);
  EXPECT_DOUBLE_EQ(n.battery_voltage_v, 15.9);
  EXPECT_FALSE(n.landed);
}

TEST(ServeDevices, PositionSetpointComesBackInEnu) {
  ml::SetPositionTargetLocalNed sp;
  sp.x = 1.0F;   // north
  sp.y = 2.0F;   // east
  sp.z = -3.0F;  // up
  sp.vx = 0.5F;
  sp.yaw = 0.0F;  // north
  sp.type_mask = ml::kIgnoreAcceleration | ml::kIgnoreYawRate;
  SetpointRefusal why = SetpointRefusal::kNotFinite;
  const auto s = setpoint_from_mavlink(sp, 1.0, why);
  ASSERT_TRUE(s.has_value()) << to_string(why);
  EXPECT_EQ(why, SetpointRefusal::kNone);
  EXPECT_EQ(s->mode, Setpoint::Mode::kPosition);
  EXPECT_EQ(s->position_enu_m, Eigen::Vector3d(2.0, 1.0, 3.0));
  EXPECT_EQ(s->velocity_enu_mps, Eigen::Vector3d(0.0, 0.5, 0.0));
  EXPECT_EQ(s->acceleration_enu_mps2, Eigen::Vector3d::Zero());
  EXPECT_NEAR(s->yaw_rad, kPi / 2, 1e-12);
}

TEST(ServeDevices, FeedForwardAccelerationAndYawRateComeBackInEnu) {
  ml::SetPositionTargetLocalNed sp;
  sp.afx = 0.5F;       // north
  sp.afz = -0.25F;     // up
  sp.yaw_rate = 0.3F;  // NED: turning right (clockwise from above)
  sp.type_mask = ml::kIgnoreVelocity;
  SetpointRefusal why = SetpointRefusal::kNone;
  const auto s = setpoint_from_mavlink(sp, 0.0, why);
  ASSERT_TRUE(s.has_value()) << to_string(why);
  EXPECT_EQ(s->acceleration_enu_mps2, Eigen::Vector3d(0.0, 0.5, 0.25));
  EXPECT_NEAR(s->yaw_rate_radps, -0.3, 1e-7);  // ENU: counter-clockwise positive
  sp.type_mask |= ml::kIgnoreYawRate;
  EXPECT_EQ(setpoint_from_mavlink(sp, 0.0, why)->yaw_rate_radps, 0.0);
  sp.type_mask = ml::kIgnoreVelocity;
  sp.yaw_rate = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(setpoint_from_mavlink(sp, 0.0, why));
  EXPECT_EQ(why, SetpointRefusal::kNotFinite);
}

TEST(ServeDevices, VelocityOnlySetpointIsVelocityModeAndIgnoredYawHolds) {
  ml::SetPositionTargetLocalNed sp;
  sp.vx = 1.0F;
  sp.type_mask = ml::kIgnorePosition | ml::kIgnoreAcceleration | ml::kIgnoreYaw | ml::kIgnoreYawRate;
  SetpointRefusal why = SetpointRefusal::kNone;
  const auto s = setpoint_from_mavlink(sp, 0.7, why);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->mode, Setpoint::Mode::kVelocity);
  EXPECT_EQ(s->velocity_enu_mps, Eigen::Vector3d(0.0, 1.0, 0.0));
  EXPECT_DOUBLE_EQ(s->yaw_rad, 0.7);
}

TEST(ServeDevices, RefusesSetpointsItCannotTrack) {
  SetpointRefusal why = SetpointRefusal::kNone;
  ml::SetPositionTargetLocalNed body;
  body.coordinate_frame = 8;  // MAV_FRAME_BODY_NED
  EXPECT_FALSE(setpoint_from_mavlink(body, 0, why));
  EXPECT_EQ(why, SetpointRefusal::kWrongFrame);
  ml::SetPositionTargetLocalNed nothing;
  nothing.type_mask = ml::kIgnorePosition | ml::kIgnoreVelocity | ml::kIgnoreAcceleration;
  EXPECT_FALSE(setpoint_from_mavlink(nothing, 0, why));
  EXPECT_EQ(why, SetpointRefusal::kNothingToTrack);
  ml::SetPositionTargetLocalNed nan;
  nan.x = std::nanf("");
  nan.type_mask = ml::kIgnoreVelocity | ml::kIgnoreAcceleration;
  EXPECT_FALSE(setpoint_from_mavlink(nan, 0, why));
  EXPECT_EQ(why, SetpointRefusal::kNotFinite);
  // A NaN in an ignored field is no reason to refuse.
  nan.x = 1.0F;
  nan.vx = std::nanf("");
  EXPECT_TRUE(setpoint_from_mavlink(nan, 0, why));
}

TEST(ServeDevices, BatteryInfoCarriesChargeAndEnergy) {
  BatteryState b;
  b.voltage_v = 15.5;
  b.current_a = 28.0;
  b.remaining_fraction = 0.5;
  BatterySpec spec;  // 4S 5000 mAh
  const auto info = battery_info(b, spec);
  EXPECT_FLOAT_EQ(info.voltage_v, 15.5F);
  EXPECT_FLOAT_EQ(info.current_a, 28.0F);
  EXPECT_EQ(info.state_of_charge_pct, 50);
  EXPECT_NEAR(info.full_charge_capacity_wh, 5.0 * 3.7 * 4, 1e-4);
  EXPECT_NEAR(info.remaining_capacity_wh, 0.5 * 5.0 * 3.7 * 4, 1e-4);
  EXPECT_EQ(info.status_flags, drivers::dronecan::BatteryInfo::kFlagInUse);
  std::array<std::uint8_t, 64> wire{};
  const std::size_t n = info.encode(wire);
  drivers::dronecan::BatteryInfo back;
  ASSERT_TRUE(drivers::dronecan::BatteryInfo::decode(std::span(wire.data(), n), back));
  EXPECT_EQ(std::string(back.model_name.data(), back.model_name_length), "ballast-sim");
}

TEST(ServeDevices, ServedMetadataDescribesTheSimulatedSensor) {
  LidarSpec lidar;
  lidar.metadata = test::metadata_path();
  lidar.columns = 1024;
  lidar.rate_hz = 20;
  auto original = ouster::load_metadata(lidar.metadata);
  ASSERT_TRUE(original.ok());
  ASSERT_EQ(original->columns_per_frame, 512);
  auto json = served_metadata_json(lidar, ouster::LidarProfile::kRng19Rfl8Sig16Nir16, 35198, 45943);
  ASSERT_TRUE(json.ok()) << json.error().message;
  auto info = ouster::parse_metadata(*json, "served");
  ASSERT_TRUE(info.ok()) << info.error().message;
  EXPECT_EQ(info->columns_per_frame, 1024);
  EXPECT_EQ(info->frequency_hz, 20);
  EXPECT_EQ(info->column_window_first, 0);
  EXPECT_EQ(info->column_window_last, 1023);
  EXPECT_EQ(info->profile, ouster::LidarProfile::kRng19Rfl8Sig16Nir16);
  EXPECT_EQ(info->udp_port_lidar, 35198);
  EXPECT_EQ(info->udp_port_imu, 45943);
  EXPECT_EQ(info->initialization_id, original->initialization_id);
  EXPECT_EQ(info->beam_altitude_deg, original->beam_altitude_deg);
  EXPECT_EQ(info->beam_azimuth_deg, original->beam_azimuth_deg);
  EXPECT_EQ(info->lidar_to_sensor, original->lidar_to_sensor);
  ASSERT_EQ(info->pixel_shift_by_row.size(), original->pixel_shift_by_row.size());
  for (std::size_t r = 0; r < info->pixel_shift_by_row.size(); ++r) {
    EXPECT_EQ(info->pixel_shift_by_row[r], 2 * original->pixel_shift_by_row[r]) << "twice the columns, twice the shift";
  }
}

TEST(ServeDevices, ServedMetadataNamesAMissingFile) {
  LidarSpec lidar;
  lidar.metadata = "/nonexistent/os0.json";
  auto json = served_metadata_json(lidar, ouster::LidarProfile::kLegacy, 7502, 7503);
  ASSERT_FALSE(json.ok());
  EXPECT_NE(json.error().message.find("/nonexistent/os0.json"), std::string::npos);
}

TEST(ServeDevices, ParsesHostAndPort) {
  auto a = parse_host_port("127.0.0.1:7502");
  ASSERT_TRUE(a.ok());
  EXPECT_EQ(ntohs(a->sin_port), 7502);
  EXPECT_TRUE(parse_host_port("localhost:1").ok());
  for (const char* bad : {"127.0.0.1", "127.0.0.1:", ":7502", "127.0.0.1:0", "127.0.0.1:65536", "127.0.0.1:75x",
                          "tank:7502", "1.2.3:7502"}) {
    auto r = parse_host_port(bad);
    EXPECT_FALSE(r.ok()) << bad;
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find(bad), std::string::npos) << r.error().message;
    }
  }
}

// The frame in progress that the Ouster emulator sends 16 columns at a time is the frame the lidar sink
// then delivers: same frame id and start stamp from the first column on, same columns.
TEST(ServeDevices, LidarScanInProgressIsTheFrameThatIsDelivered) {
  auto scenario = test::parse_or_die(test::empty_box_yaml());
  SimulatorOptions options;
  options.camera = false;
  options.inspectable = false;
  options.cache_dir = "";
  auto sim = Simulator::create(scenario, options);
  ASSERT_TRUE(sim.ok()) << sim.error().message;
  LidarScan delivered;
  int deliveries = 0;
  SimulatorSinks sinks;
  sinks.lidar = [&](const LidarScan& s) {
    delivered = s;
    ++deliveries;
  };
  (*sim)->set_sinks(sinks);
  const TimeNs frame_ns = (*sim)->lidar().frame_period_ns();
  (*sim)->step_to(frame_ns + frame_ns / 2);  // one frame delivered, the next half swept
  ASSERT_EQ(deliveries, 1);
  const LidarScan& partial = (*sim)->lidar_scan_in_progress();
  const std::size_t taken = (*sim)->lidar_columns_taken();
  EXPECT_GT(taken, partial.columns / 3U);
  EXPECT_LT(taken, partial.columns * 2U / 3U);
  EXPECT_EQ(partial.frame_id, 1U);
  EXPECT_EQ(partial.stamp_ns, frame_ns);
  const LidarScan first_half = partial;
  (*sim)->step_to(2 * frame_ns + frame_ns / 4);
  ASSERT_EQ(deliveries, 2);
  EXPECT_EQ(delivered.frame_id, 1U);
  EXPECT_EQ(delivered.stamp_ns, frame_ns);
  for (std::size_t c = 0; c < taken; ++c) {
    EXPECT_EQ(delivered.column_stamp_ns[c], first_half.column_stamp_ns[c]);
    for (std::size_t r = 0; r < delivered.rings; ++r) {
      ASSERT_EQ(delivered.range_mm[delivered.index(r, c)], first_half.range_mm[first_half.index(r, c)]);
    }
  }
}

}  // namespace
}  // namespace ballast::sim
