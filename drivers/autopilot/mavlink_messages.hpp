#pragma once
// The MAVLink 2 messages the mission needs (common.xml / minimal.xml of the MAVLink standard). Each
// struct carries its message id, CRC_EXTRA and full payload length (with extensions), and encodes /
// decodes its payload in wire order: base fields sorted by type size (largest first, stable), then
// extension fields in declaration order; little-endian. The ids, CRC_EXTRA values and field orders
// are cross-checked byte for byte against an independent implementation (node-mavlink) in
// tests/unit/mavlink/npm_crosscheck_test.cpp.
//
// Units as on the wire (MAVLink frames are NED/FRD; conversion to ENU/FLU happens in autopilot_session).
#include <array>
#include <cstdint>
#include <limits>

namespace ballast::drivers::mavlink {

inline constexpr std::size_t kMaxPayload = 255;

/// MAV_CMD values used by the offboard sequence.
enum MavCmd : std::uint16_t {
  kCmdDoSetMode = 176,           ///< param1 base-mode flags, param2 custom main mode, param3 sub mode
  kCmdComponentArmDisarm = 400,  ///< param1 1 arm / 0 disarm
  kCmdSetMessageInterval = 511,  ///< param1 message id, param2 interval µs
};

/// MAV_RESULT
enum MavResult : std::uint8_t {
  kResultAccepted = 0,
  kResultTemporarilyRejected = 1,
  kResultDenied = 2,
  kResultUnsupported = 3,
  kResultFailed = 4,
  kResultInProgress = 5,
  kResultCancelled = 6,
};

/// Flags and enums that appear in HEARTBEAT and the setpoint message.
inline constexpr std::uint8_t kModeFlagCustomModeEnabled = 1;  ///< MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
inline constexpr std::uint8_t kModeFlagSafetyArmed = 128;      ///< MAV_MODE_FLAG_SAFETY_ARMED
inline constexpr std::uint8_t kMavTypeQuadrotor = 2;           ///< MAV_TYPE_QUADROTOR
inline constexpr std::uint8_t kMavTypeOnboardController = 18;  ///< MAV_TYPE_ONBOARD_CONTROLLER
inline constexpr std::uint8_t kMavAutopilotPx4 = 12;           ///< MAV_AUTOPILOT_PX4
inline constexpr std::uint8_t kMavAutopilotInvalid = 8;        ///< MAV_AUTOPILOT_INVALID (not a flight controller)
inline constexpr std::uint8_t kMavStateActive = 4;             ///< MAV_STATE_ACTIVE
inline constexpr std::uint8_t kMavStateStandby = 3;            ///< MAV_STATE_STANDBY
inline constexpr std::uint8_t kFrameLocalNed = 1;              ///< MAV_FRAME_LOCAL_NED
inline constexpr std::uint8_t kFrameBodyFrd = 12;              ///< MAV_FRAME_BODY_FRD
inline constexpr std::uint8_t kEstimatorTypeLidar = 8;         ///< MAV_ESTIMATOR_TYPE_LIDAR
/// PX4 custom mode: main mode in bits 16–23 of custom_mode (px4_custom_mode.h).
inline constexpr std::uint8_t kPx4MainModeOffboard = 6;
inline constexpr std::uint8_t kPx4MainModeAuto = 4;
inline constexpr std::uint8_t kPx4SubModeAutoLoiter = 3;
inline constexpr std::uint32_t px4_custom_mode(std::uint8_t main_mode, std::uint8_t sub_mode = 0) {
  return (static_cast<std::uint32_t>(main_mode) << 16) | (static_cast<std::uint32_t>(sub_mode) << 24);
}
/// SET_POSITION_TARGET_LOCAL_NED type_mask bits (POSITION_TARGET_TYPEMASK): 1 = ignore.
inline constexpr std::uint16_t kIgnoreVelocity = 0x0038;
inline constexpr std::uint16_t kIgnoreAcceleration = 0x01C0;
inline constexpr std::uint16_t kIgnoreYawRate = 0x0800;
inline constexpr std::uint16_t kIgnorePosition = 0x0007;
inline constexpr std::uint16_t kIgnoreYaw = 0x0400;

struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  static constexpr std::uint8_t kCrcExtra = 50;
  static constexpr std::uint8_t kLength = 9;
  std::uint32_t custom_mode = 0;
  std::uint8_t type = 0;
  std::uint8_t autopilot = 0;
  std::uint8_t base_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t mavlink_version = 3;
  void encode(std::uint8_t* out) const;
  static Heartbeat decode(const std::uint8_t* in);
};

struct SysStatus {
  static constexpr std::uint32_t kId = 1;
  static constexpr std::uint8_t kCrcExtra = 124;
  static constexpr std::uint8_t kLength = 43;
  std::uint32_t onboard_control_sensors_present = 0;
  std::uint32_t onboard_control_sensors_enabled = 0;
  std::uint32_t onboard_control_sensors_health = 0;
  std::uint16_t load = 0;             ///< d% (0.1 %)
  std::uint16_t voltage_battery = 0;  ///< mV; UINT16_MAX unknown
  std::int16_t current_battery = -1;  ///< cA; −1 unknown
  std::uint16_t drop_rate_comm = 0;
  std::uint16_t errors_comm = 0;
  std::uint16_t errors_count1 = 0;
  std::uint16_t errors_count2 = 0;
  std::uint16_t errors_count3 = 0;
  std::uint16_t errors_count4 = 0;
  std::int8_t battery_remaining = -1;                          ///< %; −1 unknown
  std::uint32_t onboard_control_sensors_present_extended = 0;  // extensions
  std::uint32_t onboard_control_sensors_enabled_extended = 0;
  std::uint32_t onboard_control_sensors_health_extended = 0;
  void encode(std::uint8_t* out) const;
  static SysStatus decode(const std::uint8_t* in);
};

struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  static constexpr std::uint8_t kCrcExtra = 152;
  static constexpr std::uint8_t kLength = 33;
  std::array<float, 7> param{};
  std::uint16_t command = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t confirmation = 0;
  void encode(std::uint8_t* out) const;
  static CommandLong decode(const std::uint8_t* in);
};

struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  static constexpr std::uint8_t kCrcExtra = 143;
  static constexpr std::uint8_t kLength = 10;
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  std::uint8_t progress = 0;  // extensions
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  void encode(std::uint8_t* out) const;
  static CommandAck decode(const std::uint8_t* in);
};

struct SetPositionTargetLocalNed {
  static constexpr std::uint32_t kId = 84;
  static constexpr std::uint8_t kCrcExtra = 143;
  static constexpr std::uint8_t kLength = 53;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0;        ///< m, NED
  float vx = 0, vy = 0, vz = 0;     ///< m/s, NED
  float afx = 0, afy = 0, afz = 0;  ///< m/s², NED
  float yaw = 0;                    ///< rad, from north clockwise
  float yaw_rate = 0;               ///< rad/s
  std::uint16_t type_mask = 0;
  std::uint8_t target_system = 0;
  std::uint8_t target_component = 0;
  std::uint8_t coordinate_frame = kFrameLocalNed;
  void encode(std::uint8_t* out) const;
  static SetPositionTargetLocalNed decode(const std::uint8_t* in);
};

struct LocalPositionNed {
  static constexpr std::uint32_t kId = 32;
  static constexpr std::uint8_t kCrcExtra = 185;
  static constexpr std::uint8_t kLength = 28;
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;
  void encode(std::uint8_t* out) const;
  static LocalPositionNed decode(const std::uint8_t* in);
};

struct Attitude {
  static constexpr std::uint32_t kId = 30;
  static constexpr std::uint8_t kCrcExtra = 39;
  static constexpr std::uint8_t kLength = 28;
  std::uint32_t time_boot_ms = 0;
  float roll = 0, pitch = 0, yaw = 0;                 ///< rad, NED/FRD Euler 3-2-1
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  ///< rad/s, FRD body
  void encode(std::uint8_t* out) const;
  static Attitude decode(const std::uint8_t* in);
};

struct Odometry {
  static constexpr std::uint32_t kId = 331;
  static constexpr std::uint8_t kCrcExtra = 91;
  static constexpr std::uint8_t kLength = 233;
  std::uint64_t time_usec = 0;
  float x = 0, y = 0, z = 0;
  std::array<float, 4> q{1, 0, 0, 0};  ///< w, x, y, z: child frame → frame_id frame
  float vx = 0, vy = 0, vz = 0;        ///< in child_frame_id
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  std::array<float, 21> pose_covariance{};  ///< first element NaN = unknown
  std::array<float, 21> velocity_covariance{};
  std::uint8_t frame_id = kFrameLocalNed;
  std::uint8_t child_frame_id = kFrameBodyFrd;
  std::uint8_t reset_counter = 0;  // extensions
  std::uint8_t estimator_type = 0;
  std::int8_t quality = 0;
  void encode(std::uint8_t* out) const;
  static Odometry decode(const std::uint8_t* in);
};

struct BatteryStatus {
  static constexpr std::uint32_t kId = 147;
  static constexpr std::uint8_t kCrcExtra = 154;
  static constexpr std::uint8_t kLength = 54;
  static constexpr std::uint16_t kCellUnused = std::numeric_limits<std::uint16_t>::max();
  std::int32_t current_consumed = -1;                                   ///< mAh
  std::int32_t energy_consumed = -1;                                    ///< hJ
  std::int16_t temperature = std::numeric_limits<std::int16_t>::max();  ///< c°C
  std::array<std::uint16_t, 10> voltages{};  ///< mV per cell (PX4: total in [0]); UINT16_MAX unused
  std::int16_t current_battery = -1;         ///< cA
  std::uint8_t id = 0;
  std::uint8_t battery_function = 0;
  std::uint8_t type = 0;
  std::int8_t battery_remaining = -1;  ///< %
  std::int32_t time_remaining = 0;     // extensions
  std::uint8_t charge_state = 0;
  std::array<std::uint16_t, 4> voltages_ext{};
  std::uint8_t mode = 0;
  std::uint32_t fault_bitmask = 0;
  void encode(std::uint8_t* out) const;
  static BatteryStatus decode(const std::uint8_t* in);
};

struct ExtendedSysState {
  static constexpr std::uint32_t kId = 245;
  static constexpr std::uint8_t kCrcExtra = 130;
  static constexpr std::uint8_t kLength = 2;
  std::uint8_t vtol_state = 0;
  std::uint8_t landed_state = 0;  ///< MAV_LANDED_STATE: 1 on ground, 2 in air, 3 taking off, 4 landing
  void encode(std::uint8_t* out) const;
  static ExtendedSysState decode(const std::uint8_t* in);
};

struct StatusText {
  static constexpr std::uint32_t kId = 253;
  static constexpr std::uint8_t kCrcExtra = 83;
  static constexpr std::uint8_t kLength = 54;
  std::uint8_t severity = 6;    ///< MAV_SEVERITY (0 emergency … 7 debug)
  std::array<char, 50> text{};  ///< not NUL-terminated when 50 characters long
  std::uint16_t id = 0;         // extensions
  std::uint8_t chunk_seq = 0;
  void encode(std::uint8_t* out) const;
  static StatusText decode(const std::uint8_t* in);
};

/// CRC_EXTRA and full payload length of a message this codec knows; false for any other id.
bool message_info(std::uint32_t msgid, std::uint8_t& crc_extra, std::uint8_t& length);

}  // namespace ballast::drivers::mavlink
