#include "sitl/harness.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "rt/worker_pool.hpp"
#include "sim/lidar.hpp"

namespace ballast::sitl {

const char* to_string(FlightOutcome outcome) {
  switch (outcome) {
    case FlightOutcome::kCompleted:
      return "completed";
    case FlightOutcome::kTimeout:
      return "timeout";
    case FlightOutcome::kCollision:
      return "collision";
    case FlightOutcome::kRejected:
      return "rejected";
    case FlightOutcome::kAborted:
      return "aborted";
  }
  return "?";
}

namespace {

/// The map's TaskRunner over the rt worker pool.
class PoolRunner final : public map::TaskRunner {
 public:
  explicit PoolRunner(std::size_t threads) : pool_(threads) {}
  [[nodiscard]] std::size_t concurrency() const override { return pool_.concurrency(); }
  void run(std::size_t count, TaskFn fn, void* context) override { pool_.run(count, fn, context); }

 private:
  rt::WorkerPool pool_;
};

struct StampedBodyPose {
  TimeNs stamp_ns = 0;
  Pose pose;
};

Pose interpolate(const StampedBodyPose& a, const StampedBodyPose& b, TimeNs t_ns) {
  if (b.stamp_ns <= a.stamp_ns) return b.pose;
  const double u =
      std::clamp(static_cast<double>(t_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns), 0.0, 1.0);
  return {a.pose.position + u * (b.pose.position - a.pose.position), a.pose.orientation.slerp(u, b.pose.orientation)};
}

}  // namespace

// The tasks of the SITL stack and the state they share with the simulator's sinks. Everything here is
// sized in create(); the sinks and the tasks only copy into it.
struct Harness::Tasks {
  Harness* owner = nullptr;

  // Odometry history for deskewing and camera poses (ring, newest at head-1).
  static constexpr std::size_t kHistory = 256;  // 5 s at 50 Hz
  std::array<StampedBodyPose, kHistory> history{};
  std::size_t history_count = 0;
  std::size_t history_head = 0;

  // LiDAR: the simulator writes into `incoming`; the mapping task integrates `pending` (swapped in).
  LidarScan incoming;
  LidarScan pending;
  bool scan_pending = false;
  std::vector<Eigen::Vector3f> deskewed;  // rings × columns
  Pose body_to_lidar;

  // Camera frames waiting for the mapping task (stamps only; the pose comes from odometry).
  static constexpr std::size_t kMaxFrames = 16;
  std::array<TimeNs, kMaxFrames> frame_stamps{};
  std::size_t frames_pending = 0;
  Pose body_to_camera;

  sitl::ScanListener scan_listener;
  sitl::TickListener tick_listener;

  // Guidance.
  bool path_active = false;
  double max_tracking_error_m = 0.0;
  double max_cross_track_m = 0.0;
  double sum_cross_track_m = 0.0;
  std::uint64_t cross_track_samples = 0;

  void push_odometry(const sim::OdometrySample& o) {
    history[history_head] = {o.stamp_ns, o.pose};
    history_head = (history_head + 1) % kHistory;
    history_count = std::min(history_count + 1, kHistory);
    owner->odometry_pose_ = o.pose;
    owner->odometry_velocity_ = o.velocity_enu_mps;
  }

  // The estimated body pose at t (interpolated in the odometry history; clamped at its ends).
  [[nodiscard]] Pose body_pose_at(TimeNs t_ns) const {
    if (history_count == 0) return owner->odometry_pose_;
    auto at = [&](std::size_t age) -> const StampedBodyPose& {  // age 0 = newest
      return history[(history_head + kHistory - 1 - age) % kHistory];
    };
    if (t_ns >= at(0).stamp_ns) return at(0).pose;
    for (std::size_t age = 1; age < history_count; ++age) {
      if (at(age).stamp_ns <= t_ns) return interpolate(at(age), at(age - 1), t_ns);
    }
    return at(history_count - 1).pose;
  }

  void integrate_pending_scan() {
    if (!scan_pending) return;
    scan_pending = false;
    const LidarScan& scan = pending;
    TimeNs end_ns = scan.stamp_ns;
    for (std::size_t c = 0; c < scan.columns; ++c) end_ns = std::max(end_ns, scan.column_stamp_ns[c]);
    const Pose sensor_end = body_pose_at(end_ns).compose(body_to_lidar);
    const Pose end_inverse = sensor_end.inverse();
    // Motion during the sweep: each column's points are moved into the sensor frame at the scan's end.
    for (std::size_t c = 0; c < scan.columns; ++c) {
      const Pose sensor_c = body_pose_at(scan.column_stamp_ns[c]).compose(body_to_lidar);
      const Pose relative = end_inverse.compose(sensor_c);
      const Eigen::Matrix3f r = relative.orientation.toRotationMatrix().cast<float>();
      const Eigen::Vector3f t = relative.position.cast<float>();
      for (std::size_t ring = 0; ring < scan.rings; ++ring) {
        const std::size_t i = scan.index(ring, c);
        const Eigen::Vector3f& p = scan.points_sensor[i];
        deskewed[i] = p.allFinite() ? Eigen::Vector3f(r * p + t) : p;
      }
    }
    const std::size_t n = static_cast<std::size_t>(scan.rings) * scan.columns;
    const map::ScanStats stats =
        owner->map_->integrate_points(std::span(deskewed.data(), n), sensor_end, end_ns, owner->map_runner_.get());
    if (stats.ok()) ++owner->scans_integrated_;
    if (scan_listener) {
      // The listener sees the deskewed scan (sensor frame at the scan's end) in the scan's own layout.
      std::copy(deskewed.begin(), deskewed.begin() + static_cast<std::ptrdiff_t>(n), pending.points_sensor.begin());
      scan_listener(pending, sensor_end);
    }
  }

  void integrate_camera_frames() {
    for (std::size_t i = 0; i < frames_pending; ++i) {
      const Pose camera = body_pose_at(frame_stamps[i]).compose(body_to_camera);
      map::update_camera_coverage(*owner->map_, *owner->camera_rays_, camera);
      ++owner->camera_frames_;
    }
    frames_pending = 0;
  }

  // mapping task (20 Hz): at most one scan per 100 ms arrives at 10 Hz, so nothing queues up.
  void run_mapping(TimeNs /*now*/) {
    integrate_pending_scan();
    integrate_camera_frames();
  }

  // guidance task (50 Hz)
  void run_guidance(TimeNs now) {
    const mission::GuidanceSetpoint g = owner->follower_->update(now, owner->odometry_pose_);
    if (path_active) {
      max_tracking_error_m = std::max(max_tracking_error_m, owner->follower_->tracking_error_m());
      const double cross_m = owner->follower_->cross_track_error_m();
      max_cross_track_m = std::max(max_cross_track_m, cross_m);
      sum_cross_track_m += cross_m;
      ++cross_track_samples;
    }
    sim::Setpoint sp;
    sp.mode = sim::Setpoint::Mode::kPosition;
    sp.position_enu_m = g.position_enu_m;
    sp.velocity_enu_mps = g.velocity_enu_mps;
    sp.acceleration_enu_mps2 = g.acceleration_enu_mps2;
    sp.yaw_rad = g.yaw_rad;
    sp.yaw_rate_radps = g.yaw_rate_radps;
    owner->sim_->set_setpoint(sp);
    if (tick_listener) tick_listener(now, owner->sim_->state().pose);
  }

  struct MappingTask {
    Tasks* t;
    void run(TimeNs now) { t->run_mapping(now); }
  } mapping{this};
  struct GuidanceTask {
    Tasks* t;
    void run(TimeNs now) { t->run_guidance(now); }
  } guidance{this};
};

Harness::~Harness() = default;

Result<std::unique_ptr<Harness>> Harness::create(const sim::Scenario& scenario, const HarnessOptions& options) {
  std::unique_ptr<Harness> h(new Harness());
  auto sim = sim::Simulator::create(scenario, options.simulator);
  if (!sim.ok()) return Error{"harness: " + sim.error().message};
  h->sim_ = std::move(sim.value());

  // The map covers the blueprint priors (what the robot is told), plus a margin.
  const sim::Blueprint blueprint = scenario.blueprint();
  if (blueprint.compartments.empty()) return Error{"harness: the scenario's blueprint has no compartments"};
  map::Aabb bounds{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (const auto& c : blueprint.compartments) {
    bounds.min_m = bounds.min_m.cwiseMin(c.centre_m - 0.5 * c.size_m);
    bounds.max_m = bounds.max_m.cwiseMax(c.centre_m + 0.5 * c.size_m);
  }
  map::MapConfig map_config;
  map_config.bounds_world = bounds;
  map_config.margin_m = options.map_margin_m;
  map_config.resolution_m = options.map_resolution_m;
  map_config.hold_after_returns = options.map_hold_after_returns;
  map_config.max_range_m = std::min(scenario.lidar.max_range_m, 20.0);
  map_config.min_range_m = scenario.lidar.min_range_m;
  auto map = map::VoxelMap::create(map_config);
  if (!map.ok()) return Error{"harness: " + map.error().message};
  h->map_ = std::make_unique<map::VoxelMap>(std::move(map.value()));
  if (options.mapping_threads > 1) h->map_runner_ = std::make_unique<PoolRunner>(options.mapping_threads);

  // Sensor models for the planners, from the same sensors the simulator flies.
  auto intrinsics = sim::LidarIntrinsics::load(scenario.lidar.metadata);
  if (!intrinsics.ok()) return Error{"harness: " + intrinsics.error().message};
  auto lidar_rays = map::LidarRays::from_beam_altitudes(intrinsics->altitude_deg, 4, 180, 8.0);
  if (!lidar_rays.ok()) return Error{"harness: " + lidar_rays.error().message};
  h->lidar_rays_ = std::make_unique<map::LidarRays>(std::move(lidar_rays.value()));
  map::CameraModel camera;
  camera.hfov_rad = scenario.camera.hfov_deg * std::numbers::pi / 180.0;
  camera.vfov_rad = scenario.camera.vfov_deg * std::numbers::pi / 180.0;
  camera.max_range_m = options.camera_range_m > 0.0 ? options.camera_range_m : scenario.mission.delta_max_m + 1.0;
  // Faces count as seen within the distance GVI's gains count within (mission::with_mission_settings: δ_max
  // less half a voxel diagonal, the surface's offset from the voxel centre at worst).
  camera.side_range_m = std::min(
      camera.max_range_m, std::max(0.5 * map_config.resolution_m,
                                   scenario.mission.delta_max_m - 0.5 * std::sqrt(3.0) * map_config.resolution_m));
  auto camera_rays = map::CameraRays::create(camera);
  if (!camera_rays.ok()) return Error{"harness: " + camera_rays.error().message};
  h->camera_rays_ = std::make_unique<map::CameraRays>(std::move(camera_rays.value()));
  h->robot_box_.size_m = scenario.vehicle.box_size_m;

  mission::GuidanceConfig guidance = options.guidance;
  if (options.use_scenario_speed) guidance.nominal_speed_mps = scenario.mission.nominal_speed_mps;
  if (Status s = mission::validate(guidance); !s.ok()) return Error{"harness: " + s.error().message};
  h->follower_ = std::make_unique<mission::PathFollower>(guidance);

  // Tasks and the sinks that feed them.
  h->tasks_ = std::make_unique<Tasks>();
  Tasks& t = *h->tasks_;
  t.owner = h.get();
  t.body_to_lidar = h->sim_->lidar().body_to_sensor();
  t.body_to_camera = h->sim_->camera().body_to_camera;
  h->sim_->lidar().prepare(t.incoming);
  h->sim_->lidar().prepare(t.pending);
  t.deskewed.resize(t.incoming.size());
  Harness* self = h.get();
  h->sim_->set_sinks({
      .lidar =
          [self](const LidarScan& scan) {
            Tasks& tasks = *self->tasks_;
            if (tasks.scan_pending) ++self->scans_dropped_;
            // Copy into the pre-sized buffer (same shape every time: no allocation).
            tasks.pending.stamp_ns = scan.stamp_ns;
            tasks.pending.frame_id = scan.frame_id;
            tasks.pending.missing_columns = scan.missing_columns;
            std::copy(scan.points_sensor.begin(), scan.points_sensor.end(), tasks.pending.points_sensor.begin());
            std::copy(scan.range_mm.begin(), scan.range_mm.end(), tasks.pending.range_mm.begin());
            std::copy(scan.column_stamp_ns.begin(), scan.column_stamp_ns.end(), tasks.pending.column_stamp_ns.begin());
            std::copy(scan.column_valid.begin(), scan.column_valid.end(), tasks.pending.column_valid.begin());
            tasks.scan_pending = true;
          },
      .imu = nullptr,
      .camera =
          [self](const sim::CameraFrame& frame) {
            Tasks& tasks = *self->tasks_;
            if (tasks.frames_pending < Tasks::kMaxFrames) tasks.frame_stamps[tasks.frames_pending++] = frame.stamp_ns;
          },
      .odometry = [self](const sim::OdometrySample& o) { self->tasks_->push_odometry(o); },
      .battery = nullptr,
      .collision = nullptr,
  });

  // The start pose is known before the first odometry sample.
  h->odometry_pose_ = h->sim_->state().pose;
  h->follower_->hold(h->odometry_pose_.position, h->odometry_pose_.yaw_rad());

  // The executive, in lockstep, with the flight program's rates for these tasks.
  h->clock_ = std::make_unique<rt::VirtualClock>(h->sim_->now_ns());
  rt::ExecutiveConfig exec_config;
  exec_config.base_period_ns = options.base_period_ns;
  exec_config.clock_mode = rt::ClockMode::lockstep;
  exec_config.virtual_clock = h->clock_.get();
  const rt::TaskSpec table[] = {
      {"guidance", t.guidance, rt::Rate::hz(50), rt::CoreClass::big, 80, 2'000},
      {"mapping", t.mapping, rt::Rate::hz(20), rt::CoreClass::big, 60, 50'000},
  };
  auto executive = rt::Executive::create(exec_config, table);
  if (!executive.ok()) return Error{"harness: " + executive.error().message};
  h->executive_ = std::move(executive.value());
  if (auto s = h->executive_->start(); !s.ok()) return Error{"harness: " + s.error().message};
  return h;
}

TimeNs Harness::now_ns() const { return sim_->now_ns(); }
const Pose& Harness::body_to_lidar() const { return tasks_->body_to_lidar; }
const Pose& Harness::body_to_camera() const { return tasks_->body_to_camera; }
const sim::Scenario& Harness::scenario() const { return sim_->scenario(); }
sim::Blueprint Harness::blueprint() const { return sim_->scenario().blueprint(); }
std::size_t Harness::collisions() const { return sim_->collisions().size(); }

void Harness::run_ticks_until(TimeNs t_ns, bool stop_on_path_end, FlightResult* result, const FlightMonitor* monitor) {
  const std::size_t collisions_before = sim_->collisions().size();
  while (executive_->next_tick_ns() <= t_ns) {
    const TimeNs tick = executive_->next_tick_ns();
    sim_->step_to(tick);     // the world first: sensors up to the tick reach the sinks
    executive_->run_tick();  // then the tasks due at this tick
    if (sim_->collisions().size() > collisions_before) {
      if (result != nullptr) result->outcome = FlightOutcome::kCollision;
      return;
    }
    if (stop_on_path_end && follower_->finished()) return;
    if (monitor != nullptr && *monitor && !(*monitor)(tick, odometry_pose_)) {
      if (result != nullptr) result->outcome = FlightOutcome::kAborted;
      return;
    }
  }
}

FlightResult Harness::fly(std::span<const mission::Waypoint> path, TimeNs timeout_ns, const FlightMonitor& monitor) {
  FlightResult result;
  const TimeNs start = sim_->now_ns();
  if (Status s = follower_->set_path(path, odometry_pose_); !s.ok()) {
    result.outcome = FlightOutcome::kRejected;
    return result;
  }
  tasks_->path_active = true;
  tasks_->max_tracking_error_m = 0.0;
  tasks_->max_cross_track_m = 0.0;
  tasks_->sum_cross_track_m = 0.0;
  tasks_->cross_track_samples = 0;
  result.outcome = FlightOutcome::kTimeout;
  run_ticks_until(start + timeout_ns, true, &result, &monitor);
  if (result.outcome == FlightOutcome::kTimeout && follower_->finished()) result.outcome = FlightOutcome::kCompleted;
  tasks_->path_active = false;
  result.duration_ns = sim_->now_ns() - start;
  result.max_tracking_error_m = tasks_->max_tracking_error_m;
  result.max_cross_track_m = tasks_->max_cross_track_m;
  if (tasks_->cross_track_samples > 0) {
    result.mean_cross_track_m = tasks_->sum_cross_track_m / static_cast<double>(tasks_->cross_track_samples);
  }
  result.target_waypoint = follower_->target_index();
  if (result.outcome != FlightOutcome::kCompleted) {
    follower_->hold(odometry_pose_.position, odometry_pose_.yaw_rad());  // stop where it is
  }
  return result;
}

void Harness::hover(TimeNs duration_ns) {
  if (!follower_->finished()) follower_->hold(odometry_pose_.position, odometry_pose_.yaw_rad());
  run_ticks_until(sim_->now_ns() + duration_ns, false, nullptr, nullptr);
}

double Harness::guidance_progress_m() const { return follower_->progress_m(); }
double Harness::guidance_lead_m() const { return follower_->tracking_error_m(); }

Status Harness::set_guidance(const mission::GuidanceConfig& guidance) { return follower_->set_config(guidance); }

void Harness::swap_battery() { sim_->swap_battery(); }
void Harness::set_scan_listener(ScanListener listener) { tasks_->scan_listener = std::move(listener); }
void Harness::set_tick_listener(TickListener listener) { tasks_->tick_listener = std::move(listener); }

}  // namespace ballast::sitl
