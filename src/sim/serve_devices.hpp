#pragma once
// What each emulated device reports, computed from the simulator's state — the pure half of
// `ballast-sim serve` (sim/serve.hpp does the I/O). Every function here is deterministic, allocation-free
// (except served_metadata_json, which runs once at start-up) and converts frames in one place:
// the simulator is ENU/FLU (DESIGN §2); the VN-100 and the autopilot speak NED/FRD, the Ouster its own
// sensor frame. The conversions use core/frames.hpp, the same functions the drivers use the other way.
#include <cstdint>
#include <optional>
#include <string>

#include "core/imu_sample.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/autopilot/dronecan_messages.hpp"
#include "drivers/autopilot/mavlink_messages.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet.hpp"
#include "drivers/vn100/vn100_protocol.hpp"
#include "hil/px4_emulator.hpp"
#include "sim/scenario.hpp"
#include "sim/simulator.hpp"
#include "sim/vehicle.hpp"

namespace ballast::sim {

/// The Earth field the emulated magnetometer reads, in local NED (gauss): horizontal 0.20, down 0.44,
/// declination 0 — a mid-latitude value of the World Magnetic Model (WMM2020, ~0.48 G total, 65° dip).
/// The world's north is the ENU y axis, so the VN-100's magnetic heading is the simulator's heading.
inline const Eigen::Vector3d kEarthFieldNedGauss{0.20, 0.0, 0.44};

/// The common-group fields the emulated VN-100 can fill (all but the VN-200/300 GNSS/INS ones):
/// TimeStartup, YawPitchRoll, Quaternion, AngularRate, Accel, Imu, MagPres, DeltaTheta.
inline constexpr std::uint16_t kVn100ServedFields = drivers::vn100::kTimeStartup | drivers::vn100::kYawPitchRoll |
                                                    drivers::vn100::kQuaternion | drivers::vn100::kAngularRate |
                                                    drivers::vn100::kAccel | drivers::vn100::kImu |
                                                    drivers::vn100::kMagPres | drivers::vn100::kDeltaTheta;

/// A simulated IMU sample as the VN-100 reports it: FLU → FRD body axes, ENU/FLU → NED/FRD attitude
/// (quaternion and 3-2-1 yaw/pitch/roll), TimeStartup = the sample's simulated time, Imu (uncompensated)
/// = the compensated values (the model has one bias, already in the sample), DeltaTheta/DeltaVelocity
/// over `period_ns` (the VN-100's output period), MagPres from kEarthFieldNedGauss and a standard
/// atmosphere at `altitude_m` above the tank floor (−12 Pa per metre near sea level).
drivers::vn100::Vn100Measurement vn100_measurement(const ImuSample& sample, TimeNs period_ns, double altitude_m);

/// The same sample as the Ouster's IMU packet carries it, in the Ouster *sensor* frame (the scenario's
/// LiDAR mount: body → sensor rotation), all three timestamps = the simulated time. The mount's lever arm
/// is ignored (the centripetal and Euler terms are below the IMU noise at the rates the robot turns).
drivers::ouster::OusterImuSample ouster_imu_sample(const ImuSample& sample, const Pose& body_to_sensor);

/// The vehicle as the PX4-like autopilot reports it: position/velocity ENU → NED (the local frame's origin
/// is the scenario's world origin, so the blueprint priors and the autopilot agree), attitude ENU/FLU →
/// NED/FRD, body rates FLU → FRD; battery voltage/current from the model, remaining % and consumed mAh from
/// the state of charge and `battery.capacity_mah`. The scenario has no ground: the vehicle is reported
/// in the air.
hil::Px4VehicleNed px4_vehicle(const VehicleState& vehicle, const BatteryState& battery, const BatterySpec& spec);

/// Why a setpoint was refused.
enum class SetpointRefusal : std::uint8_t { kNone, kWrongFrame, kNothingToTrack, kNotFinite };
[[nodiscard]] const char* to_string(SetpointRefusal refusal);

/// A SET_POSITION_TARGET_LOCAL_NED as the simulated position controller's setpoint (NED → ENU, yaw from
/// north-clockwise to east-counter-clockwise). Position given → position mode with the velocity and
/// acceleration fields as feed-forward where not ignored; position ignored but velocity given → velocity
/// mode. Yaw ignored → `hold_yaw_rad`. Only MAV_FRAME_LOCAL_NED is accepted (what PX4 offboard and
/// AutopilotSession use); `refusal` says why a setpoint was refused (nullopt then).
std::optional<Setpoint> setpoint_from_mavlink(const drivers::mavlink::SetPositionTargetLocalNed& sp,
                                              double hold_yaw_rad, SetpointRefusal& refusal);

/// The power module's uavcan.equipment.power.BatteryInfo: voltage, current, state of charge and the
/// energies (capacity × nominal 3.7 V per cell), temperature 298.15 K, status IN_USE, name "ballast-sim".
drivers::dronecan::BatteryInfo battery_info(const BatteryState& battery, const BatterySpec& spec);

/// The metadata JSON (flat firmware-2.x layout, what ouster_client 0.7 saves) of the sensor the emulator
/// serves: the beam intrinsics and transforms of the scenario's metadata file, with lidar_mode,
/// columns_per_frame, column_window and pixel_shift_by_row set for the scenario's columns × rate (the
/// shifts scale with the column count: they are angles), the chosen lidar profile and the UDP ports.
/// parse_metadata() of the text gives the SensorInfo the packets are written with, so a flight program
/// loading this file reads exactly what is sent. Errors name the metadata file.
Result<std::string> served_metadata_json(const LidarSpec& lidar, drivers::ouster::LidarProfile profile,
                                         std::uint16_t lidar_port, std::uint16_t imu_port);

}  // namespace ballast::sim
