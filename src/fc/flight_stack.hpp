#pragma once
// The flight program's stack: the real drivers on their wires, the mapping and guidance tasks, and the
// rt executive running them from the configured task table (DESIGN §2–3). ballast-fc is a thin main()
// around it; the in-process tests run the same object in lockstep.
//
//   lidar      Ouster UDP → ScanAssembler → scan Pool slot ──handle──► SpscRing ──► mapping
//   imu        VN-100 serial → gyro samples ──► SpscRing ──► mapping (deskew)
//   autopilot  MAVLink session: setpoint slot ──► SET_POSITION_TARGET_LOCAL_NED; vehicle state ──►
//              odometry slot (guidance) and odometry ring (mapping); the offboard sequence
//   dronecan   NodeStatus out, BatteryInfo / ESC status in (when enabled)
//   guidance   PathFollower: holds the first odometry position until a path is given and offboard is
//              active, then tracks it; holds where it is on a health failure; setpoint slot out
//   mapping    deskew (deskew.hpp) + VoxelMap::integrate_points; copies the map for the logger on request
//   health     LiDAR / IMU silence, autopilot link loss (DESIGN §8) → flags guidance reacts to
//   logger     map snapshot (.bt) and stats.json into the data directory (allocates; never on the
//              driver, mapping or control threads)
//
// Guarantees: create() opens every device, allocates everything (map, pools, rings, path storage) and
// fails with a message naming the device/file and the reason; in flight mode it first refuses when the
// process lacks real-time permissions (realtime_check.hpp). After start(), the lidar, imu, autopilot,
// dronecan, guidance, mapping and health tasks do not allocate (tests/integration/fc proves it).
// stop() is idempotent, joins the threads, then writes the final map and statistics.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>

#include "core/result.hpp"
#include "drivers/autopilot/autopilot_session.hpp"
#include "fc/flight_config.hpp"
#include "mission/guidance/path.hpp"
#include "mission/map/voxel_map.hpp"
#include "rt/clock.hpp"
#include "rt/executive.hpp"

namespace ballast::fc {

struct StackOptions {
  /// Development mode: real-time refusals are tolerated and reported once through `notice`.
  bool development = false;
  rt::ClockMode clock_mode = rt::ClockMode::real_time;
  rt::VirtualClock* virtual_clock = nullptr;  ///< lockstep only
  /// The one development-mode line (what runs without real-time guarantees); nullptr: stderr.
  rt::NoticeSink notice = nullptr;
};

/// Counters the tasks keep (read any time; exact once stopped).
struct FlightCounters {
  std::uint64_t scans_received = 0;           ///< handed over by the assembler
  std::uint64_t scans_integrated = 0;         ///< integrated into the map
  std::uint64_t scans_deskewed_with_imu = 0;  ///< of those, rotation from the IMU
  std::uint64_t scans_rejected = 0;           ///< refused by the map (ScanStats outcome)
  std::uint64_t scans_without_pose = 0;       ///< no odometry yet: dropped
  std::uint64_t scans_dropped_queue_full = 0;
  std::uint64_t returns_integrated = 0;
  std::uint64_t gyro_samples = 0;
  std::uint64_t gyro_dropped_queue_full = 0;
  std::uint64_t odometry_samples = 0;
  std::uint64_t setpoints_published = 0;
  std::uint64_t offboard_requests = 0;
  std::uint64_t paths_started = 0;
  std::uint64_t paths_rejected = 0;
  std::uint64_t paths_completed = 0;
  std::uint64_t failsafe_holds = 0;  ///< a path abandoned for a health failure
  std::uint64_t lidar_silent_events = 0;
  std::uint64_t imu_silent_events = 0;
  std::uint64_t link_lost_events = 0;
  std::uint64_t snapshots_written = 0;
  std::uint64_t snapshot_failures = 0;
};

class FlightStack {
 public:
  static Result<std::unique_ptr<FlightStack>> create(const FlightConfig& config, const StackOptions& options);
  ~FlightStack();
  FlightStack(const FlightStack&) = delete;
  FlightStack& operator=(const FlightStack&) = delete;

  /// Starts the executive (real-time set-up, threads; lockstep: the epoch). In flight mode a refused
  /// permission is an error naming what is missing; in development mode the one notice is written.
  Status start();
  /// Stops and joins the tasks, then writes map.bt and stats.json into the data directory. Idempotent.
  Status stop();

  /// Hands a path to guidance, which starts it once the autopilot is in offboard (and no failsafe is
  /// set). Call from one thread. False when a path is still waiting, it is empty, or longer than
  /// guidance.max_waypoints.
  bool submit_path(std::span<const mission::Waypoint> path);

  /// The start-up report (docs/deployment.md: what an operator checks on the board). After start().
  [[nodiscard]] std::string startup_report() const;
  /// Per-task statistics and the driver counters, as text and as JSON. Allocate: not for RT threads.
  [[nodiscard]] std::string statistics_report() const;
  [[nodiscard]] std::string statistics_json() const;

  [[nodiscard]] FlightCounters counters() const;
  [[nodiscard]] const rt::Executive& executive() const;
  [[nodiscard]] rt::Executive& executive();
  [[nodiscard]] drivers::autopilot::OffboardPhase autopilot_phase() const;
  [[nodiscard]] std::uint16_t lidar_port() const;
  [[nodiscard]] std::uint16_t autopilot_udp_port() const;  ///< 0 on a serial link
  /// The live map: read it only while stopped (or in lockstep between ticks).
  [[nodiscard]] const map::VoxelMap& map() const;
  [[nodiscard]] const std::filesystem::path& data_dir() const;

 private:
  struct Impl;
  explicit FlightStack(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace ballast::fc
