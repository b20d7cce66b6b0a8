#pragma once
// The lockstep software-in-the-loop harness: the simulator, the robot's map and guidance, run by the rt
// executive in lockstep (rt/executive.hpp) with the same tasks the flight program runs —
//
//   mapping  (20 Hz, big)    integrates each new LiDAR scan (deskewed with the odometry history) and each
//                            camera frame's coverage into the robot's VoxelMap
//   guidance (50 Hz, big)    PathFollower → setpoint to the (simulated) autopilot
//
// while the harness advances the simulator to each tick first. Planners are called by the user between
// flights (tests, the mission program), on the same map. Deterministic: same scenario, seed and calls →
// the same trajectory, bit for bit. After create(), fly()/hover() do not allocate except for the copy of
// the path (guidance storage is pre-sized).
//
//   auto h = sitl::Harness::create(scenario, {}).value();
//   h->hover(seconds_to_ns(1.0));                      // first scans: the map around the start
//   mission::Path path = planner.plan(h->map(), h->pose(), ...);
//   auto flown = h->fly(path, seconds_to_ns(60));      // until the path ends, a timeout or a collision
//   EXPECT_EQ(h->collisions(), 0U);
#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/guidance/path.hpp"
#include "mission/guidance/path_follower.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/sensor_models.hpp"
#include "mission/map/task_runner.hpp"
#include "mission/map/voxel_map.hpp"
#include "rt/clock.hpp"
#include "rt/executive.hpp"
#include "sim/scenario.hpp"
#include "sim/simulator.hpp"

namespace ballast::sitl {

struct HarnessOptions {
  double map_resolution_m = 0.05;  ///< the robot's map voxel edge
  double map_margin_m = 1.0;       ///< added around the blueprint priors' bounding box
  /// map::MapConfig::hold_after_returns: a voxel that has held this many LiDAR returns stays an obstacle for the
  /// planners' collision checks (0 = off).
  std::uint32_t map_hold_after_returns = 0;
  sim::SimulatorOptions simulator;        ///< sensors on/off, ground-truth caches
  mission::GuidanceConfig guidance;       ///< nominal speed etc. (defaults to the scenario's speed)
  bool use_scenario_speed = true;         ///< take guidance.nominal_speed_mps from the scenario's mission spec
  double camera_range_m = 0.0;            ///< camera coverage range in the robot's map; 0 = the scenario's δ_max + 1 m
  TimeNs base_period_ns = 10 * kNsPerMs;  ///< executive base tick (the simulator is stepped to every tick)
  /// Threads the mapping task splits each scan over (the map's result is the same for any count).
  std::size_t mapping_threads = 1;
};

enum class FlightOutcome : std::uint8_t {
  kCompleted,  ///< the path was flown to its end
  kTimeout,    ///< the time budget ran out first
  kCollision,  ///< the simulator registered a contact (the flight stops there)
  kRejected,   ///< guidance refused the path (too long, non-finite)
  kAborted,    ///< the flight monitor stopped it (e.g. a manhole traversal left its clearance budget)
};
const char* to_string(FlightOutcome outcome);

struct FlightResult {
  FlightOutcome outcome = FlightOutcome::kCompleted;
  TimeNs duration_ns = 0;
  double max_tracking_error_m = 0.0;  ///< guidance's largest distance to its reference (lag included)
  double max_cross_track_m = 0.0;     ///< the largest distance beside the path (PathFollower::cross_track_error_m)
  double mean_cross_track_m = 0.0;    ///< its mean over the flight's guidance ticks
  std::size_t target_waypoint = 0;    ///< the waypoint guidance was flying to when the flight ended
};

/// Called on every guidance tick of a flight with the tick time and the estimated body pose; returning false
/// stops the flight there (FlightOutcome::kAborted) and the robot holds where it is.
using FlightMonitor = std::function<bool(TimeNs now_ns, const Pose& estimated_pose)>;
/// Called after each LiDAR scan is integrated: the scan's points are deskewed into the sensor frame at the
/// scan's end, `world_from_sensor` is that frame's (estimated) pose. The scan is valid only during the call.
using ScanListener = std::function<void(const LidarScan& scan, const Pose& world_from_sensor)>;
/// Called on every guidance tick (flying or hovering) with the ground-truth body pose: for trajectory logs.
using TickListener = std::function<void(TimeNs now_ns, const Pose& true_pose)>;

class Harness {
 public:
  static Result<std::unique_ptr<Harness>> create(const sim::Scenario& scenario, const HarnessOptions& options);
  ~Harness();
  Harness(const Harness&) = delete;
  Harness& operator=(const Harness&) = delete;

  /// Flies `path` with guidance until it ends, `timeout_ns` passes, or a collision happens.
  FlightResult fly(std::span<const mission::Waypoint> path, TimeNs timeout_ns, const FlightMonitor& monitor = {});
  /// Replaces guidance's tunables for the flights that follow (PathFollower::set_config), as given: start from
  /// guidance() to keep the scenario's speed.
  Status set_guidance(const mission::GuidanceConfig& guidance);
  [[nodiscard]] const mission::GuidanceConfig& guidance() const { return follower_->config(); }
  /// Holds the current position (or `position`) for `duration_ns`, mapping all the while.
  void hover(TimeNs duration_ns);
  /// Replaces the battery with a full one (between sorties, on the ground at home).
  void swap_battery();

  void set_scan_listener(ScanListener listener);
  void set_tick_listener(TickListener listener);

  // ── the robot's view ──
  [[nodiscard]] map::VoxelMap& map() { return *map_; }
  [[nodiscard]] const map::VoxelMap& map() const { return *map_; }
  /// The estimated body pose (the simulator's odometry, with its noise).
  [[nodiscard]] const Pose& pose() const { return odometry_pose_; }
  [[nodiscard]] const Eigen::Vector3d& velocity_enu_mps() const { return odometry_velocity_; }
  /// Guidance's reference along the path being flown (arc length, m; PathFollower::progress_m).
  [[nodiscard]] double guidance_progress_m() const;
  /// How far the reference leads the vehicle (PathFollower::tracking_error_m, m).
  [[nodiscard]] double guidance_lead_m() const;
  [[nodiscard]] TimeNs now_ns() const;
  /// Sensor models matching the simulated sensors, for the planners' gain queries.
  [[nodiscard]] const map::LidarRays& lidar_rays() const { return *lidar_rays_; }
  [[nodiscard]] const map::CameraRays& camera_rays() const { return *camera_rays_; }
  /// Body → LiDAR and body → camera mounts (sensor pose = body pose ∘ mount).
  [[nodiscard]] const Pose& body_to_lidar() const;
  [[nodiscard]] const Pose& body_to_camera() const;
  [[nodiscard]] const map::RobotBox& robot_box() const { return robot_box_; }
  /// The workers of `mapping_threads` (nullptr with one thread), for the other data-parallel work of the stack
  /// between mapping steps (the GVI planner's gains).
  [[nodiscard]] map::TaskRunner* task_runner() const { return map_runner_.get(); }
  [[nodiscard]] const sim::Scenario& scenario() const;
  [[nodiscard]] sim::Blueprint blueprint() const;

  // ── ground truth and statistics (simulation only) ──
  [[nodiscard]] const sim::Simulator& simulator() const { return *sim_; }
  /// The simulator itself, for observers that take its per-tick windows (Simulator::take_window_clearance_m).
  [[nodiscard]] sim::Simulator& simulator() { return *sim_; }
  /// For a resumed mission: what an earlier run's camera had seen (ground truth).
  bool restore_seen(const std::vector<float>& seen) { return sim_->restore_seen_distance_m(seen); }
  [[nodiscard]] std::size_t collisions() const;
  [[nodiscard]] std::uint64_t scans_integrated() const { return scans_integrated_; }
  [[nodiscard]] std::uint64_t scans_dropped() const { return scans_dropped_; }
  [[nodiscard]] std::uint64_t camera_frames_integrated() const { return camera_frames_; }
  /// The executive (its task statistics: mapping/guidance run times).
  [[nodiscard]] const rt::Executive& executive() const { return *executive_; }

 private:
  struct Tasks;
  Harness() = default;
  void run_ticks_until(TimeNs t_ns, bool stop_on_path_end, FlightResult* result, const FlightMonitor* monitor);

  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<map::VoxelMap> map_;
  std::unique_ptr<map::LidarRays> lidar_rays_;
  std::unique_ptr<map::CameraRays> camera_rays_;
  map::RobotBox robot_box_;
  std::unique_ptr<mission::PathFollower> follower_;
  std::unique_ptr<Tasks> tasks_;
  std::unique_ptr<rt::VirtualClock> clock_;
  std::unique_ptr<rt::Executive> executive_;
  std::unique_ptr<map::TaskRunner> map_runner_;
  Pose odometry_pose_;
  Eigen::Vector3d odometry_velocity_ = Eigen::Vector3d::Zero();
  std::uint64_t scans_integrated_ = 0;
  std::uint64_t scans_dropped_ = 0;
  std::uint64_t camera_frames_ = 0;
};

}  // namespace ballast::sitl
