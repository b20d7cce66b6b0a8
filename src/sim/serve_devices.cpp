#include "sim/serve_devices.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

#include <nlohmann/json.hpp>

#include "core/frames.hpp"

namespace ballast::sim {

namespace vn = drivers::vn100;
namespace ml = drivers::mavlink;
namespace ouster = drivers::ouster;

namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kSeaLevelPressureKpa = 101.325;  // ISA standard atmosphere
constexpr double kPressureLapseKpaPerM = 0.012;   // ≈ ρg = 1.225 kg/m³ × 9.81 m/s² near sea level
constexpr double kNominalCellVoltageV = 3.7;      // LiPo nominal, for the energies BatteryInfo carries
constexpr float kBatteryTemperatureK = 298.15F;   // 25 °C: the model has no thermal state

Eigen::Vector3f to_float(const Eigen::Vector3d& v) { return v.cast<float>(); }

bool finite(float v) { return std::isfinite(v); }

}  // namespace

vn::Vn100Measurement vn100_measurement(const ImuSample& sample, TimeNs period_ns, double altitude_m) {
  vn::Vn100Measurement m;
  m.fields = kVn100ServedFields;
  m.time_startup_ns = static_cast<std::uint64_t>(std::max<TimeNs>(sample.stamp_ns, 0));
  const Eigen::Quaterniond q_ned_frd = frames::enu_flu_to_ned_frd(sample.orientation_enu_flu).normalized();
  m.quaternion_xyzw = Eigen::Vector4f(static_cast<float>(q_ned_frd.x()), static_cast<float>(q_ned_frd.y()),
                                      static_cast<float>(q_ned_frd.z()), static_cast<float>(q_ned_frd.w()));
  // 3-2-1 (yaw, pitch, roll) of body FRD in NED, as the VN-100 reports YawPitchRoll (UM001 §5.2.x).
  const Eigen::Matrix3d r = q_ned_frd.toRotationMatrix();
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const double pitch = std::asin(std::clamp(-r(2, 0), -1.0, 1.0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  m.yaw_pitch_roll_deg = Eigen::Vector3f(static_cast<float>(yaw * kRadToDeg), static_cast<float>(pitch * kRadToDeg),
                                         static_cast<float>(roll * kRadToDeg));
  const Eigen::Vector3d gyro_frd = frames::flu_to_frd(sample.gyro_flu_radps);
  const Eigen::Vector3d accel_frd = frames::flu_to_frd(sample.accel_flu_mps2);
  m.angular_rate_frd_radps = to_float(gyro_frd);
  m.accel_frd_mps2 = to_float(accel_frd);
  m.uncomp_gyro_frd_radps = m.angular_rate_frd_radps;
  m.uncomp_accel_frd_mps2 = m.accel_frd_mps2;
  m.mag_frd_gauss = to_float(r.transpose() * kEarthFieldNedGauss);
  m.temperature_c = 25.0F;
  m.pressure_kpa = static_cast<float>(kSeaLevelPressureKpa - kPressureLapseKpaPerM * altitude_m);
  const double dt_s = ns_to_seconds(period_ns);
  m.delta_time_s = static_cast<float>(dt_s);
  m.delta_theta_deg = to_float(gyro_frd * dt_s * kRadToDeg);
  m.delta_velocity_mps = to_float(accel_frd * dt_s);
  return m;
}

ouster::OusterImuSample ouster_imu_sample(const ImuSample& sample, const Pose& body_to_sensor) {
  ouster::OusterImuSample o;
  const auto stamp = static_cast<std::uint64_t>(std::max<TimeNs>(sample.stamp_ns, 0));
  o.sys_timestamp_ns = stamp;
  o.accel_timestamp_ns = stamp;
  o.gyro_timestamp_ns = stamp;
  // body_to_sensor is the sensor's pose in the body: its rotation takes sensor coordinates to body ones.
  const Eigen::Matrix3d body_from_sensor = body_to_sensor.orientation.toRotationMatrix();
  o.accel_sensor_mps2 = body_from_sensor.transpose() * sample.accel_flu_mps2;
  o.gyro_sensor_radps = body_from_sensor.transpose() * sample.gyro_flu_radps;
  return o;
}

hil::Px4VehicleNed px4_vehicle(const VehicleState& vehicle, const BatteryState& battery, const BatterySpec& spec) {
  hil::Px4VehicleNed v;
  v.position_ned_m = frames::enu_to_ned(vehicle.pose.position);
  v.velocity_ned_mps = frames::enu_to_ned(vehicle.velocity_enu_mps);
  v.orientation_ned_frd = frames::enu_flu_to_ned_frd(vehicle.pose.orientation);
  v.angular_velocity_frd_radps = frames::flu_to_frd(vehicle.angular_velocity_flu_radps);
  v.battery_voltage_v = battery.voltage_v;
  v.battery_current_a = battery.current_a;
  const double remaining = std::clamp(battery.remaining_fraction, 0.0, 1.0);
  v.battery_remaining_pct = static_cast<int>(std::lround(100.0 * remaining));
  v.battery_consumed_mah = (1.0 - remaining) * spec.capacity_mah;
  v.landed = false;
  return v;
}

const char* to_string(SetpointRefusal refusal) {
  switch (refusal) {
    case SetpointRefusal::kNone:
      return "accepted";
    case SetpointRefusal::kWrongFrame:
      return "coordinate_frame is not MAV_FRAME_LOCAL_NED";
    case SetpointRefusal::kNothingToTrack:
      return "type_mask ignores both position and velocity";
    case SetpointRefusal::kNotFinite:
      return "a used field is not finite";
  }
  return "unknown";
}

std::optional<Setpoint> setpoint_from_mavlink(const ml::SetPositionTargetLocalNed& sp, double hold_yaw_rad,
                                              SetpointRefusal& refusal) {
  refusal = SetpointRefusal::kNone;
  if (sp.coordinate_frame != ml::kFrameLocalNed) {
    refusal = SetpointRefusal::kWrongFrame;
    return std::nullopt;
  }
  const bool use_position = (sp.type_mask & ml::kIgnorePosition) == 0;
  const bool use_velocity = (sp.type_mask & ml::kIgnoreVelocity) == 0;
  const bool use_acceleration = (sp.type_mask & ml::kIgnoreAcceleration) == 0;
  const bool use_yaw = (sp.type_mask & ml::kIgnoreYaw) == 0;
  const bool use_yaw_rate = (sp.type_mask & ml::kIgnoreYawRate) == 0;
  if (!use_position && !use_velocity) {
    refusal = SetpointRefusal::kNothingToTrack;
    return std::nullopt;
  }
  if ((use_position && !(finite(sp.x) && finite(sp.y) && finite(sp.z))) ||
      (use_velocity && !(finite(sp.vx) && finite(sp.vy) && finite(sp.vz))) ||
      (use_acceleration && !(finite(sp.afx) && finite(sp.afy) && finite(sp.afz))) || (use_yaw && !finite(sp.yaw)) ||
      (use_yaw_rate && !finite(sp.yaw_rate))) {
    refusal = SetpointRefusal::kNotFinite;
    return std::nullopt;
  }
  Setpoint s;
  s.mode = use_position ? Setpoint::Mode::kPosition : Setpoint::Mode::kVelocity;
  if (use_position) s.position_enu_m = frames::ned_to_enu({sp.x, sp.y, sp.z});
  if (use_velocity) s.velocity_enu_mps = frames::ned_to_enu({sp.vx, sp.vy, sp.vz});
  if (use_acceleration) s.acceleration_enu_mps2 = frames::ned_to_enu({sp.afx, sp.afy, sp.afz});
  s.yaw_rad = use_yaw ? frames::yaw_ned_to_enu(sp.yaw) : hold_yaw_rad;
  if (use_yaw_rate) s.yaw_rate_radps = -static_cast<double>(sp.yaw_rate);  // NED → ENU: the other way round
  return s;
}

drivers::dronecan::BatteryInfo battery_info(const BatteryState& battery, const BatterySpec& spec) {
  drivers::dronecan::BatteryInfo b;
  const double remaining = std::clamp(battery.remaining_fraction, 0.0, 1.0);
  const double full_wh = spec.capacity_mah * 1e-3 * kNominalCellVoltageV * spec.cells;
  b.temperature_k = kBatteryTemperatureK;
  b.voltage_v = static_cast<float>(battery.voltage_v);
  b.current_a = static_cast<float>(battery.current_a);
  b.average_power_10sec_w = static_cast<float>(battery.voltage_v * battery.current_a);
  b.remaining_capacity_wh = static_cast<float>(remaining * full_wh);
  b.full_charge_capacity_wh = static_cast<float>(full_wh);
  b.hours_to_full_charge = 0.0F;
  b.status_flags = drivers::dronecan::BatteryInfo::kFlagInUse;
  b.state_of_charge_pct = static_cast<std::uint8_t>(std::lround(100.0 * remaining));
  b.state_of_charge_pct_stdev = 1;
  b.battery_id = 0;
  const char* name = "ballast-sim";
  b.model_name_length = static_cast<std::uint8_t>(std::strlen(name));
  std::memcpy(b.model_name.data(), name, b.model_name_length);
  return b;
}

Result<std::string> served_metadata_json(const LidarSpec& lidar, ouster::LidarProfile profile, std::uint16_t lidar_port,
                                         std::uint16_t imu_port) {
  auto original = ouster::load_metadata(lidar.metadata);
  if (!original.ok()) return original.error();
  const ouster::SensorInfo& in = *original;
  if (lidar.columns <= 0 || lidar.columns > 4096 || lidar.columns % in.columns_per_packet != 0) {
    return Error{lidar.metadata.string() + ": " + std::to_string(lidar.columns) +
                 " columns is not a whole number of packets of " + std::to_string(in.columns_per_packet)};
  }
  const double scale = static_cast<double>(lidar.columns) / static_cast<double>(in.columns_per_frame);
  std::vector<int> shifts;
  shifts.reserve(in.pixel_shift_by_row.size());
  for (int s : in.pixel_shift_by_row) shifts.push_back(static_cast<int>(std::lround(s * scale)));

  nlohmann::ordered_json j;
  j["beam_altitude_angles"] = in.beam_altitude_deg;
  j["beam_azimuth_angles"] = in.beam_azimuth_deg;
  j["lidar_origin_to_beam_origin_mm"] = in.lidar_origin_to_beam_origin_mm;
  j["lidar_to_sensor_transform"] = in.lidar_to_sensor;
  j["imu_to_sensor_transform"] = in.imu_to_sensor;
  j["data_format"] = {
      {"pixels_per_column", in.beams},
      {"columns_per_packet", in.columns_per_packet},
      {"columns_per_frame", lidar.columns},
      {"column_window", {0, lidar.columns - 1}},
      {"pixel_shift_by_row", shifts},
      {"udp_profile_lidar", profile == ouster::LidarProfile::kLegacy ? "LEGACY" : "RNG19_RFL8_SIG16_NIR16"},
      {"udp_profile_imu", "LEGACY"},
  };
  j["lidar_mode"] = std::to_string(lidar.columns) + "x" + std::to_string(lidar.rate_hz);
  j["prod_line"] = in.product_line;
  j["prod_sn"] = in.serial_number;
  j["build_rev"] = in.firmware;
  j["initialization_id"] = in.initialization_id;
  j["hostname"] = "ballast-sim";
  j["status"] = "RUNNING";
  j["udp_port_lidar"] = lidar_port;
  if (imu_port != 0) j["udp_port_imu"] = imu_port;
  return j.dump(4) + "\n";
}

}  // namespace ballast::sim
