#include "sim/simulator.hpp"

#include <algorithm>
#include <limits>

namespace ballast::sim {
namespace {

constexpr TimeNs kNever = std::numeric_limits<TimeNs>::max();
// Hysteresis: one contact lasts until the robot is 5 cm clear again (a rebound or the tilt of the
// departure touching again is the same collision, not a new one).
constexpr double kContactReleaseM = 0.05;
constexpr std::size_t kCollisionCapacity = 4096;

// Sub-stream ids of the scenario seed (sim/rng.hpp derive_seed): one per random source.
enum Stream : std::uint64_t { kLidarStream = 2, kVehicleStream = 3, kImuStream = 4, kOdometryStream = 5 };

Pose start_pose(const Scenario& s) {
  return Pose::from_position_yaw(s.mission.start_position_m, s.mission.start_yaw_rad);
}

}  // namespace

Simulator::Simulator(const Scenario& scenario, const SimulatorOptions& options)
    : scenario_(scenario),
      options_(options),
      vehicle_(scenario.vehicle, start_pose(scenario), derive_seed(scenario.seed, kVehicleStream)),
      imu_(scenario.imu, derive_seed(scenario.seed, kImuStream)),
      battery_(scenario.battery),
      odometry_rng_(derive_seed(scenario.seed, kOdometryStream)) {}

Simulator::~Simulator() = default;

Result<std::unique_ptr<Simulator>> Simulator::create(const Scenario& scenario, const SimulatorOptions& options) {
  std::unique_ptr<Simulator> sim(new Simulator(scenario, options));
  auto world = build_world(scenario);
  if (!world.ok()) return world.error();
  sim->geometry_ = std::make_unique<WorldGeometry>(std::move(world).value());
  auto scene = RayScene::create(*sim->geometry_);
  if (!scene.ok()) return scene.error();
  sim->scene_ = std::move(scene).value();
  sim->collision_ = std::make_unique<CollisionWorld>(*sim->geometry_);
  sim->samples_ = std::make_unique<SurfaceSamples>(SurfaceSamples::build(scenario, *sim->geometry_, *sim->collision_));
  sim->coverage_ =
      std::make_unique<CoverageTracker>(*sim->samples_, *sim->scene_, scenario.camera, scenario.mission.delta_max_m);
  if (options.lidar) {
    auto intrinsics = LidarIntrinsics::load(scenario.lidar.metadata);
    if (!intrinsics.ok()) return intrinsics.error();
    sim->lidar_ = std::make_unique<LidarModel>(scenario.lidar, *intrinsics, derive_seed(scenario.seed, kLidarStream));
    sim->lidar_->prepare(sim->scan_);
  }
  if (options.inspectable) {
    auto inspectable =
        inspectable_set(scenario, *sim->geometry_, *sim->samples_, *sim->scene_, *sim->collision_, options.cache_dir);
    if (!inspectable.ok()) return inspectable.error();
    sim->inspectable_ = std::move(inspectable).value();
  }
  sim->step_ns_ = period_ns_from_hz(scenario.vehicle.physics_rate_hz);
  sim->camera_period_ns_ = period_ns_from_hz(scenario.camera.rate_hz);
  sim->odometry_period_ns_ = period_ns_from_hz(scenario.odometry.rate_hz);
  sim->battery_period_ns_ = period_ns_from_hz(options.battery_rate_hz);
  sim->next_imu_ns_ = sim->imu_.period_ns();
  sim->previous_pose_ = sim->vehicle_.state().pose;
  sim->collisions_.reserve(kCollisionCapacity);
  // The starting clearance counts too (a scenario may start the robot against a wall).
  OrientedBox box;
  box.centre = sim->vehicle_.state().pose.position;
  box.axes = sim->vehicle_.state().pose.orientation.toRotationMatrix();
  box.half_size = 0.5 * scenario.vehicle.box_size_m;
  sim->note_clearance(sim->collision_->nearest(box, options.clearance_search_m));
  return sim;
}

CoverageReport Simulator::coverage() const {
  return coverage_report(*samples_, inspectable_.inspectable, coverage_->min_distance_m());
}

Pose Simulator::pose_at(TimeNs t) const {
  const Pose& now_pose = vehicle_.state().pose;
  if (now_ns_ <= previous_ns_) return now_pose;
  const double alpha =
      std::clamp(static_cast<double>(t - previous_ns_) / static_cast<double>(now_ns_ - previous_ns_), 0.0, 1.0);
  Pose p;
  p.position = previous_pose_.position + alpha * (now_pose.position - previous_pose_.position);
  p.orientation = previous_pose_.orientation.slerp(alpha, now_pose.orientation);
  return p;
}

void Simulator::note_clearance(const CollisionWorld::Query& q) {
  window_clearance_m_ = std::min(window_clearance_m_, q.distance_m);
  if (!(q.distance_m < closest_.distance_m)) return;
  const VehicleState& s = vehicle_.state();
  closest_.distance_m = q.distance_m;
  closest_.stamp_ns = now_ns_;
  closest_.robot_position_m = s.pose.position;
  closest_.known = q.piece != CollisionWorld::Query::kNone;
  closest_.point_m = q.point_world;
  if (closest_.known) closest_.label = geometry_->pieces()[q.piece].label;
  closest_.speed_mps = s.velocity_enu_mps.norm();
}

void Simulator::physics_step() {
  const Eigen::Vector3d before = vehicle_.state().pose.position;
  previous_pose_ = vehicle_.state().pose;
  previous_ns_ = now_ns_;
  vehicle_.step(ns_to_seconds(step_ns_));
  now_ns_ += step_ns_;

  // The robot box against the world, every step (DESIGN §5: any contact is a collision).
  const VehicleState& s = vehicle_.state();
  OrientedBox box;
  box.centre = s.pose.position;
  box.axes = s.pose.orientation.toRotationMatrix();
  box.half_size = 0.5 * scenario_.vehicle.box_size_m;
  const CollisionWorld::Query q = collision_->nearest(box, options_.clearance_search_m);
  note_clearance(q);
  const double tolerance = scenario_.vehicle.contact_tolerance_m;
  if (q.distance_m <= tolerance) {
    // The contact: the closest point of the world to the box as it was before this step (free, so
    // the closest point is defined), and the normal from there to the robot.
    OrientedBox was = box;
    was.centre = before;
    was.axes = previous_pose_.orientation.toRotationMatrix();
    const CollisionWorld::Query at_before = collision_->nearest(was, options_.clearance_search_m);
    const bool known = at_before.piece != CollisionWorld::Query::kNone;
    Eigen::Vector3d normal = known ? Eigen::Vector3d(before - at_before.point_world) : -s.velocity_enu_mps;
    normal = normal.squaredNorm() > 1e-18 ? normal.normalized() : Eigen::Vector3d::UnitZ();
    if (!in_contact_) {
      CollisionEvent e;
      e.stamp_ns = now_ns_;
      e.robot_position_m = before;
      e.contact_point_m = known ? at_before.point_world : q.point_world;
      e.label = geometry_->pieces()[known ? at_before.piece : q.piece].label;
      e.speed_mps = s.velocity_enu_mps.norm();
      if (collisions_.size() < kCollisionCapacity) collisions_.push_back(e);
      if (sinks_.collision) sinks_.collision(e);
    }
    in_contact_ = true;
    // Back to the free position, then out along the normal until the (possibly rotated) box is free
    // again: the frame bumps off instead of sticking.
    Eigen::Vector3d position = before;
    for (int k = 0; k < 100; ++k) {
      box.centre = position;
      if (collision_->nearest(box, tolerance + 1e-3).distance_m > tolerance) break;
      position += 1e-3 * normal;
    }
    vehicle_.resolve_contact(position, normal);
  } else if (q.distance_m > tolerance + kContactReleaseM) {
    in_contact_ = false;
  }
  path_length_m_ += (vehicle_.state().pose.position - before).norm();
  battery_.step(ns_to_seconds(step_ns_), vehicle_.state().velocity_enu_mps.norm());
}

void Simulator::emit_due_events() {
  for (;;) {
    const TimeNs t_imu = options_.imu ? next_imu_ns_ : kNever;
    const TimeNs t_lidar = lidar_ ? lidar_frame_start_ns_ + lidar_->column_offset_ns(lidar_column_) : kNever;
    const TimeNs t_camera = options_.camera ? next_camera_ns_ : kNever;
    const TimeNs t_odometry = next_odometry_ns_;
    const TimeNs t_battery = next_battery_ns_;
    const TimeNs t = std::min({t_imu, t_lidar, t_camera, t_odometry, t_battery});
    if (t > now_ns_) return;
    if (t == t_imu) {
      const VehicleState& s = vehicle_.state();
      const ImuSample sample = imu_.sample(t, s.accel_enu_mps2, pose_at(t).orientation, s.angular_velocity_flu_radps);
      if (sinks_.imu) sinks_.imu(sample);
      next_imu_ns_ += imu_.period_ns();
    } else if (t == t_lidar) {
      if (lidar_column_ == 0) {  // known from the first column on (lidar_scan_in_progress())
        scan_.stamp_ns = lidar_frame_start_ns_;
        scan_.frame_id = lidar_frame_;
      }
      const Pose world_sensor = pose_at(t).compose(lidar_->body_to_sensor());
      lidar_->cast_column(*scene_, *geometry_, world_sensor, lidar_column_, t, scan_);
      if (++lidar_column_ == lidar_->columns()) {
        scan_.stamp_ns = lidar_frame_start_ns_;
        scan_.frame_id = lidar_frame_;
        if (sinks_.lidar) sinks_.lidar(scan_);
        scan_.clear();
        ++lidar_frame_;
        lidar_column_ = 0;
        lidar_frame_start_ns_ += lidar_->frame_period_ns();
      }
    } else if (t == t_camera) {
      CameraFrame frame;
      frame.stamp_ns = t;
      frame.frame_id = camera_frame_++;
      frame.world_camera = pose_at(t).compose(coverage_->camera().body_to_camera);
      frame.samples_seen = coverage_->observe(frame.world_camera);
      if (sinks_.camera) sinks_.camera(frame);
      next_camera_ns_ += camera_period_ns_;
    } else if (t == t_odometry) {
      const VehicleState& s = vehicle_.state();
      OdometrySample o;
      o.stamp_ns = t;
      o.pose = pose_at(t);
      const OdometrySpec& spec = scenario_.odometry;
      if (spec.position_noise_sigma_m > 0 || spec.yaw_noise_sigma_rad > 0) {
        for (int k = 0; k < 3; ++k) o.pose.position[k] += odometry_rng_.normal(spec.position_noise_sigma_m);
        o.pose.orientation =
            Eigen::AngleAxisd(odometry_rng_.normal(spec.yaw_noise_sigma_rad), Eigen::Vector3d::UnitZ()) *
            o.pose.orientation;
      }
      o.velocity_enu_mps = s.velocity_enu_mps;
      o.angular_velocity_flu_radps = s.angular_velocity_flu_radps;
      if (sinks_.odometry) sinks_.odometry(o);
      next_odometry_ns_ += odometry_period_ns_;
    } else {
      BatteryState b;
      b.stamp_ns = t;
      b.voltage_v = battery_.voltage_v();
      b.current_a = battery_.current_a();
      b.remaining_fraction = battery_.remaining_fraction();
      b.at_reserve = battery_.at_reserve();
      if (sinks_.battery) sinks_.battery(b);
      next_battery_ns_ += battery_period_ns_;
    }
  }
}

void Simulator::step_to(TimeNs t_ns) {
  while (now_ns_ + step_ns_ <= t_ns) {
    physics_step();
    emit_due_events();
  }
}

}  // namespace ballast::sim
