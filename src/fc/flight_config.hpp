#pragma once
// The flight program's configuration (toolchain/deploy/ballast-fc.yaml is the installed default,
// /etc/ballast/ballast-fc.yaml on the board): the devices, the rt task table, the map, guidance and the
// data directory. Read with src/config, so every problem names file:line:col, the key path and the
// reason, all problems of a file are reported in one pass, and unknown keys are errors.
//
// What parse_flight_config guarantees on success: every number is in its documented range, the map and
// guidance sections pass their own validate(), the task table has exactly one row for every task the
// enabled devices need, and the table passes rt::plan_rate_groups (rates divide the base tick, budgets
// > 0, priorities 1..99). Referenced files (metadata, serial devices) are not opened here: start-up
// does that and names the file when it fails.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "config/config.hpp"
#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/autopilot/autopilot_session.hpp"
#include "mission/guidance/path.hpp"
#include "mission/guidance/path_follower.hpp"
#include "mission/map/map_config.hpp"
#include "rt/core_class.hpp"
#include "rt/task.hpp"

namespace ballast::fc {

/// The tasks of the flight program (DESIGN §3). The task table names each by these strings.
enum class TaskId : std::uint8_t { lidar, imu, autopilot, dronecan, guidance, mapping, health, logger };
inline constexpr std::size_t kTaskCount = 8;
inline constexpr std::array<std::string_view, kTaskCount> kTaskNames = {"lidar",    "imu",     "autopilot", "dronecan",
                                                                        "guidance", "mapping", "health",    "logger"};
[[nodiscard]] constexpr std::string_view to_string(TaskId id) { return kTaskNames[static_cast<std::size_t>(id)]; }

/// One row of the task table as configured.
struct TaskRow {
  TaskId id = TaskId::lidar;
  double rate_hz = 0.0;  ///< must divide the base tick (rt/task.hpp Rate)
  rt::CoreClass core_class = rt::CoreClass::any;
  int priority = 1;            ///< SCHED_FIFO 1..99
  std::int64_t budget_us = 0;  ///< > 0; a longer run is an overrun
  std::uint32_t max_periods = 1;
  bool enabled = true;  ///< false for the row of a disabled device (imu, dronecan): not scheduled
};

struct RealtimeSection {
  TimeNs base_period_ns = 2'500 * kNsPerUs;  ///< the executive's base tick (400 Hz by default)
  bool lock_memory = true;                   ///< mlockall at start-up
  std::size_t thread_stack_bytes = 512 * 1024;
  std::size_t prefault_stack_bytes = 128 * 1024;
};

struct LidarSection {
  std::string metadata_file;  ///< the sensor's metadata JSON (saved from /api/v1/sensor/metadata)
  std::string bind_address = "0.0.0.0";
  std::optional<std::uint16_t> lidar_port;     ///< default: the metadata's udp_port_lidar; 0 = kernel picks
  std::optional<std::uint16_t> imu_port;       ///< default: the metadata's udp_port_imu
  bool receive_imu = false;                    ///< the VN-100 is the IMU; the Ouster's own IMU is optional
  Pose body_to_lidar;                          ///< mount: the LiDAR frame in the body (FLU) frame
  TimeNs silence_timeout_ns = 500 * kNsPerMs;  ///< health: no scan for this long is a LiDAR failure
};

struct ImuSection {
  bool enabled = true;
  std::string device = "/dev/ttyS1";
  std::uint32_t baud = 921'600;
  std::uint16_t rate_divisor = 4;  ///< 800 Hz / divisor (4 → 200 Hz)
  TimeNs configure_timeout_ns = 200 * kNsPerMs;
  TimeNs silence_timeout_ns = 100 * kNsPerMs;
};

enum class AutopilotLink : std::uint8_t { serial, udp };

struct AutopilotSection {
  AutopilotLink link = AutopilotLink::serial;
  std::string serial_device = "/dev/ttyS2";
  std::uint32_t serial_baud = 921'600;
  std::string udp_bind_address = "0.0.0.0";
  std::uint16_t udp_port = 14540;
  std::string udp_remote_address;  ///< empty: answer whoever sends (PX4 SITL pairing)
  std::uint16_t udp_remote_port = 0;
  drivers::autopilot::SessionConfig session;
  /// Start the offboard sequence (warm-up, OFFBOARD, ARM) as soon as guidance has a setpoint. Off by
  /// default: a flight computer that boots with the vehicle must not arm it on its own.
  bool request_offboard = false;
};

struct DroneCanSection {
  bool enabled = false;
  std::string interface;     ///< SocketCAN interface (can0); or
  std::string local_socket;  ///< a SOCK_SEQPACKET unix socket carrying one can_frame per datagram (HIL rig)
  std::uint8_t node_id = 100;
};

struct FlightConfig {
  std::string source;  ///< the file it was read from
  std::string data_dir = "/var/lib/ballast";
  rt::CoreClassConfig cores;
  RealtimeSection realtime;
  LidarSection lidar;
  ImuSection imu;
  AutopilotSection autopilot;
  DroneCanSection dronecan;
  map::MapConfig map;
  TimeNs snapshot_period_ns = 10 * kNsPerS;  ///< map snapshot (.bt) into data_dir; 0 = only at stop
  mission::GuidanceConfig guidance;
  std::string path_file;       ///< optional: a path (path_file.hpp) flown once offboard is active
  std::vector<TaskRow> tasks;  ///< table order

  [[nodiscard]] const TaskRow* task(TaskId id) const;
};

/// Reads a configuration file. The error lists every issue, one per line, "file:line:col: key: reason".
Result<FlightConfig> load_flight_config(const std::string& path);
/// Reads a parsed document (tests use Document::parse).
Result<FlightConfig> parse_flight_config(const config::Document& document);

/// A path file: `waypoints:` a sequence of {position_enu_m: [x, y, z], yaw_rad, yaw: along_path|fixed,
/// max_speed_mps, stop, dwell_s}. World frame ENU (the autopilot's local frame turned ENU), metres.
Result<mission::Path> load_path_file(const std::string& path);
Result<mission::Path> parse_path(const config::Document& document);

}  // namespace ballast::fc
