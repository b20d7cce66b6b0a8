#pragma once
// The lockstep simulator: a deterministic stepping API with no threads and no clock of its own.
// The caller (the rt executive's virtual clock in software-in-the-loop, or a test) owns time:
//
//   auto sim = Simulator::create(scenario).value();
//   sim->set_sinks({.lidar = ..., .imu = ..., ...});     // called synchronously from step_to
//   while (...) { sim->set_setpoint(sp); sim->step_to(t += period); }
//
// step_to(t) advances the physics in fixed steps (1/physics_rate_hz) while a whole step fits before
// t, and emits every sensor output stamped up to the new physics time, in timestamp order (ties:
// IMU, LiDAR column, camera, odometry, battery). LiDAR columns are cast at their own times with the
// pose interpolated between physics steps (motion during the sweep), and a scan is delivered when
// its last column is taken. Same scenario + seed + setpoints at the same times -> the same outputs,
// bit for bit. After create(), step_to does not allocate.
#include <filesystem>
#include <functional>
#include <memory>
#include <utility>
#include <vector>

#include "core/geometry.hpp"
#include "core/imu_sample.hpp"
#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "sim/collision.hpp"
#include "sim/geometry.hpp"
#include "sim/ground_truth.hpp"
#include "sim/lidar.hpp"
#include "sim/ray_scene.hpp"
#include "sim/scenario.hpp"
#include "sim/vehicle.hpp"

namespace ballast::sim {

struct CameraFrame {
  TimeNs stamp_ns = 0;
  std::uint32_t frame_id = 0;
  Pose world_camera;             ///< camera frame: x optical axis, y left, z up
  std::size_t samples_seen = 0;  ///< ground-truth samples seen closer than before by this frame
};

struct OdometrySample {
  TimeNs stamp_ns = 0;
  Pose pose;  ///< body in world (with the scenario's odometry noise)
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity_flu_radps = Eigen::Vector3d::Zero();
};

struct BatteryState {
  TimeNs stamp_ns = 0;
  double voltage_v = 0;
  double current_a = 0;
  double remaining_fraction = 1;
  bool at_reserve = false;
};

struct CollisionEvent {
  TimeNs stamp_ns = 0;
  Eigen::Vector3d robot_position_m = Eigen::Vector3d::Zero();  ///< where the body was stopped
  Eigen::Vector3d contact_point_m = Eigen::Vector3d::Zero();   ///< on the world
  Label label = Label::kPlate;                                 ///< what was hit
  double speed_mps = 0;                                        ///< at impact
};

/// The closest the robot box came to the world over the run: the physics step it happened in, where the body
/// was, the nearest point of the world and what it belongs to (`known` false: nothing within the search radius,
/// `distance_m` is then that radius).
struct ClosestApproach {
  double distance_m = 1e9;
  TimeNs stamp_ns = 0;
  Eigen::Vector3d robot_position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
  Label label = Label::kPlate;
  bool known = false;
  double speed_mps = 0;
};

struct SimulatorSinks {
  std::function<void(const LidarScan&)> lidar;
  std::function<void(const ImuSample&)> imu;
  std::function<void(const CameraFrame&)> camera;
  std::function<void(const OdometrySample&)> odometry;
  std::function<void(const BatteryState&)> battery;
  std::function<void(const CollisionEvent&)> collision;
};

struct SimulatorOptions {
  bool lidar = true;
  bool imu = true;
  bool camera = true;                                     ///< camera frames and the ground-truth coverage they produce
  bool inspectable = true;                                ///< compute (or load) the inspectable set at create()
  std::filesystem::path cache_dir = default_cache_dir();  ///< "" = do not cache
  double clearance_search_m = 1.0;                        ///< clearances beyond this are reported as this
  double battery_rate_hz = 10;
};

class Simulator {
 public:
  static Result<std::unique_ptr<Simulator>> create(const Scenario& scenario, const SimulatorOptions& options = {});
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  void set_sinks(SimulatorSinks sinks) { sinks_ = std::move(sinks); }
  void set_setpoint(const Setpoint& setpoint) { vehicle_.set_setpoint(setpoint); }
  /// Advances to `t_ns` (see the header comment). A time in the past does nothing.
  void step_to(TimeNs t_ns);

  [[nodiscard]] TimeNs now_ns() const { return now_ns_; }
  [[nodiscard]] TimeNs physics_step_ns() const { return step_ns_; }
  [[nodiscard]] const VehicleState& state() const { return vehicle_.state(); }
  [[nodiscard]] const Scenario& scenario() const { return scenario_; }
  [[nodiscard]] const WorldGeometry& geometry() const { return *geometry_; }
  [[nodiscard]] const RayScene& ray_scene() const { return *scene_; }
  [[nodiscard]] const CollisionWorld& collision_world() const { return *collision_; }
  [[nodiscard]] const LidarModel& lidar() const { return *lidar_; }
  [[nodiscard]] const CameraModel& camera() const { return coverage_->camera(); }
  [[nodiscard]] const SurfaceSamples& samples() const { return *samples_; }
  [[nodiscard]] const InspectableSet& inspectable() const { return inspectable_; }
  /// Ground-truth coverage so far (what the camera really saw).
  [[nodiscard]] CoverageReport coverage() const;
  /// Per surface sample, the smallest distance the camera saw it from (+inf = not seen).
  [[nodiscard]] const std::vector<float>& seen_distance_m() const { return coverage_->min_distance_m(); }
  [[nodiscard]] const std::vector<CollisionEvent>& collisions() const { return collisions_; }
  [[nodiscard]] double min_clearance_m() const { return closest_.distance_m; }
  [[nodiscard]] const ClosestApproach& closest_approach() const { return closest_; }
  /// The smallest clearance since the last take_window_clearance_m() (or the start), and starts a new window:
  /// an observer that takes it every tick gets the clearance per tick (e.g. the closest approach per mode).
  double take_window_clearance_m() { return std::exchange(window_clearance_m_, 1e9); }
  [[nodiscard]] double path_length_m() const { return path_length_m_; }
  [[nodiscard]] const BatteryModel& battery() const { return battery_; }
  /// A full battery (between sorties).
  void swap_battery() { battery_.swap(); }
  /// The camera's ground-truth coverage of an earlier run (a resumed mission); false on a size mismatch.
  bool restore_seen_distance_m(const std::vector<float>& seen) { return coverage_->restore(seen); }
  /// The LiDAR frame being swept, for emulators that send it column by column as the sensor does
  /// (sim/serve.hpp): columns [0, lidar_columns_taken()) are filled, and frame_id and stamp_ns are set
  /// from the first column on. When the last column is taken the scan goes to the lidar sink and this
  /// starts over (0 columns taken).
  [[nodiscard]] const LidarScan& lidar_scan_in_progress() const { return scan_; }
  [[nodiscard]] std::size_t lidar_columns_taken() const { return lidar_column_; }

 private:
  Simulator(const Scenario& scenario, const SimulatorOptions& options);
  void physics_step();
  void note_clearance(const CollisionWorld::Query& q);  // the closest approach and the per-tick window
  [[nodiscard]] Pose pose_at(TimeNs t) const;           // interpolated within the last physics step
  void emit_due_events();

  Scenario scenario_;
  SimulatorOptions options_;
  std::unique_ptr<WorldGeometry> geometry_;
  std::unique_ptr<RayScene> scene_;
  std::unique_ptr<CollisionWorld> collision_;
  std::unique_ptr<SurfaceSamples> samples_;
  std::unique_ptr<LidarModel> lidar_;
  std::unique_ptr<CoverageTracker> coverage_;
  InspectableSet inspectable_;
  Multirotor vehicle_;
  ImuModel imu_;
  BatteryModel battery_;
  Rng odometry_rng_;
  SimulatorSinks sinks_;

  TimeNs now_ns_ = 0;
  TimeNs step_ns_ = 0;
  Pose previous_pose_;
  TimeNs previous_ns_ = 0;

  LidarScan scan_;
  std::uint32_t lidar_frame_ = 0;
  std::size_t lidar_column_ = 0;
  TimeNs lidar_frame_start_ns_ = 0;
  TimeNs next_imu_ns_ = 0;
  TimeNs next_camera_ns_ = 0;
  TimeNs camera_period_ns_ = 0;
  std::uint32_t camera_frame_ = 0;
  TimeNs next_odometry_ns_ = 0;
  TimeNs odometry_period_ns_ = 0;
  TimeNs next_battery_ns_ = 0;
  TimeNs battery_period_ns_ = 0;

  std::vector<CollisionEvent> collisions_;
  bool in_contact_ = false;
  ClosestApproach closest_;
  double window_clearance_m_ = 1e9;
  double path_length_m_ = 0;
};

}  // namespace ballast::sim
