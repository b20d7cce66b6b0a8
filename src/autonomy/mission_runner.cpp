#include "autonomy/mission_runner.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <numbers>
#include <utility>

#include "sim/lidar.hpp"

namespace ballast::autonomy {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// m, horizontal: a landing this close to the start is a landing at home (the report's returned_home).
constexpr double kHomeRadiusM = 0.5;

std::string fmt(const char* format, auto... args) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer, format, args...);
  return buffer;
}

Eigen::Vector3d centre(const map::Aabb& b) { return 0.5 * (b.min_m + b.max_m); }

/// The wall the blueprint puts between compartments a and b: its axis (0 = x, 1 = y), its coordinate,
/// the direction from a into b (±1) and the overlap of the two boxes along the other horizontal axis.
struct ExpectedWall {
  int axis = 0;
  double coordinate_m = 0.0;
  double direction = 1.0;
  double lateral_min_m = 0.0;
  double lateral_max_m = 0.0;
};

ExpectedWall expected_wall(const map::Aabb& a, const map::Aabb& b) {
  const Eigen::Vector3d d = centre(b) - centre(a);
  ExpectedWall w;
  w.axis = std::abs(d.x()) >= std::abs(d.y()) ? 0 : 1;
  const int i = w.axis;
  const int j = 1 - i;
  w.direction = d[i] >= 0.0 ? 1.0 : -1.0;
  w.coordinate_m = w.direction > 0.0 ? 0.5 * (a.max_m[i] + b.min_m[i]) : 0.5 * (a.min_m[i] + b.max_m[i]);
  w.lateral_min_m = std::max(a.min_m[j], b.min_m[j]);
  w.lateral_max_m = std::min(a.max_m[j], b.max_m[j]);
  return w;
}

mission::CompartmentPrior to_prior(const map::Aabb& b) { return {centre(b), b.max_m - b.min_m}; }

mission::Path to_path(std::span<const mission::TraversalWaypoint> through) {
  mission::Path p;
  p.reserve(through.size());
  for (const auto& t : through) {
    mission::Waypoint w;
    w.position_enu_m = t.position_enu;
    w.yaw_rad = t.yaw_rad;
    w.yaw_mode = mission::YawMode::kFixed;
    w.max_speed_mps = t.speed_mps;
    p.push_back(w);
  }
  if (!p.empty()) p.back().stop = true;
  return p;
}

mission::Path single_stop(const Eigen::Vector3d& position, double yaw_rad, double speed_mps) {
  mission::Waypoint w;
  w.position_enu_m = position;
  w.yaw_rad = yaw_rad;
  w.yaw_mode = mission::YawMode::kFixed;
  w.max_speed_mps = speed_mps;
  w.stop = true;
  return {w};
}

}  // namespace

bool another_first_time_attempt(const MissionConfig& c, std::uint32_t made, bool homeward, double usable_s,
                                double half_reserve_s, double time_home_s) {
  if (made < c.known_manhole_first_time_attempts) return true;
  if (!homeward || made >= c.known_manhole_first_time_attempts + c.return_home_extra_attempts) return false;
  return usable_s + half_reserve_s >= time_home_s;  // false for NaN and for no route (+inf)
}

mission::GuidanceConfig flight_guidance(mission::GuidanceConfig base, const MissionConfig& c) {
  if (c.corner_blend_m > 0.0) {
    base.corner_blend_m = c.corner_blend_m;
    base.corner_blend_tolerance_m = c.corner_blend_tolerance_m;
  }
  return base;
}

mission::GuidanceConfig gvi_guidance(mission::GuidanceConfig base, const MissionConfig& c) {
  base.corner_blend_m = c.gvi_corner_blend_m;
  base.corner_blend_tolerance_m = c.gvi_corner_blend_tolerance_m;
  base.max_lateral_accel_mps2 = c.gvi_lateral_accel_mps2;
  if (c.gvi_max_accel_mps2 > 0.0) base.max_accel_mps2 = c.gvi_max_accel_mps2;
  base.cross_track_gain_per_s = c.gvi_cross_track_gain_per_s;
  base.stop_accel_mps2 = c.gvi_stop_accel_mps2;
  base.max_lag_m = c.gvi_max_lag_m;
  base.arc_speed_in_space = c.gvi_arc_speed_in_space;
  return base;
}

MissionRunner::MissionRunner(sitl::Harness& harness, const MissionConfig& config, MissionObserver* observer)
    : h_(harness), config_(config), observer_(observer), modes_(mission::MissionModesConfig{}) {}

MissionRunner::~MissionRunner() { h_.set_scan_listener({}), h_.set_tick_listener({}); }

Result<std::unique_ptr<MissionRunner>> MissionRunner::create(sitl::Harness& harness, const MissionConfig& config,
                                                             MissionObserver* observer) {
  std::unique_ptr<MissionRunner> r(new MissionRunner(harness, config, observer));
  const sim::Scenario& scenario = harness.scenario();
  const sim::Blueprint blueprint = harness.blueprint();
  if (blueprint.compartments.empty()) return Error{"mission: the blueprint has no compartments"};
  for (const auto& c : blueprint.compartments) {
    r->priors_.push_back(map::Aabb::from_center_size(c.centre_m, c.size_m));
    r->ids_.push_back(c.id);
  }
  r->wall_without_manhole_.assign(r->priors_.size() * r->priors_.size(), 0);
  r->neighbours_reopened_.assign(r->priors_.size(), 0);
  for (std::size_t a = 0; a < r->priors_.size(); ++a) {
    for (std::size_t b = a + 1; b < r->priors_.size(); ++b) {
      if (priors_share_wall(r->priors_[a], r->priors_[b])) r->connections_.emplace_back(a, b);
    }
  }
  r->compartment_seconds_.assign(r->priors_.size(), 0.0);
  r->looked_inside_.assign(r->priors_.size(), 0);
  r->gvi_flights_.assign(r->priors_.size(), 0);
  r->gvi_remainders_.assign(r->priors_.size(), {});
  r->home_ = harness.pose().position;
  const auto start = r->compartment_containing(r->home_);
  if (!start) return Error{"mission: the start position is in no compartment of the blueprint"};
  r->physical_ = *start;
  r->floor_z_m_ = r->priors_[*start].min_m.z();
  r->max_height_m_ = scenario.mission.max_flight_height_m;
  r->config_.path_guard_config.body_half_m = 0.5 * harness.robot_box().size_m;  // the vehicle's bare body
  if (Status s = mission::validate(r->config_.path_guard_config); !s.ok())
    return Error{"mission: " + s.error().message};
  if (!(config.window_min_clearance_m >= 0.0 && config.window_min_clearance_m <= config.transit_clearance_m)) {
    return Error{fmt("mission: window_min_clearance_m must be in [0, transit_clearance_m = %.2f], got %g",
                     config.transit_clearance_m, config.window_min_clearance_m)};
  }
  if (!(config.window_slow_speed_mps > 0.0 && std::isfinite(config.window_slow_speed_mps))) {
    return Error{fmt("mission: window_slow_speed_mps must be > 0, got %g", config.window_slow_speed_mps)};
  }
  if (!(config.route_turn_at_rest_rad >= 0.0 && std::isfinite(config.route_turn_at_rest_rad))) {
    return Error{fmt("mission: route_turn_at_rest_rad must be >= 0 and finite, got %g", config.route_turn_at_rest_rad)};
  }

  mission::MissionModesConfig modes;
  modes.compartment_count = r->priors_.size();
  modes.start_compartment = static_cast<std::int32_t>(*start);
  modes.log_capacity = 4096;
  r->modes_ = mission::MissionModes(modes);

  // Global graph.
  auto global = mission::GlobalGraph::create(config.global, harness.robot_box());
  if (!global.ok()) return Error{"mission: " + global.error().message};
  r->global_ = std::make_unique<mission::GlobalGraph>(std::move(global.value()));

  // VE with a sparse gain sensor: the OS0's ±45°, 12 × 36 rays to 5 m.
  constexpr double kDeg = std::numbers::pi / 180.0;
  auto gain_rays = map::LidarRays::uniform(-45.0 * kDeg, 45.0 * kDeg, 12, 36, 5.0);
  if (!gain_rays.ok()) return Error{"mission: " + gain_rays.error().message};
  r->gain_rays_ = std::make_unique<map::LidarRays>(std::move(gain_rays.value()));
  mission::VeConfig ve = config.ve;
  if (!ve.now_ns) ve.now_ns = [&harness] { return harness.now_ns(); };
  // VE flies with the yaw along its path: its box holds the turning body (map::turning_box), as GVI's does.
  auto explorer = mission::VolumetricExplorer::create(ve, harness.map(), map::turning_box(harness.robot_box()),
                                                      *r->gain_rays_, harness.body_to_lidar());
  if (!explorer.ok()) return Error{"mission: " + explorer.error().message};
  r->explorer_ = std::make_unique<mission::VolumetricExplorer>(std::move(explorer.value()));

  // GVI settings from the scenario and the robot.
  r->config_.gvi.delta_max_m = scenario.mission.delta_max_m;
  r->config_.gvi.max_height_m = scenario.mission.max_flight_height_m;
  r->config_.gvi.robot = harness.robot_box();
  r->config_.gvi.body_to_camera = harness.body_to_camera();
  r->config_.gvi.nominal_speed_mps = scenario.mission.nominal_speed_mps;
  if (!config.gvi_as_given) {
    r->config_.gvi = mission::with_mission_settings(r->config_.gvi, harness.map().grid().resolution_m());
  }
  r->config_.gvi.order_guidance = gvi_guidance(harness.guidance(), config);  // what inspect() flies with
  if (Status s = mission::validate(r->config_.gvi); !s.ok()) return Error{"mission: " + s.error().message};
  map::CameraModel gain_camera = harness.camera_rays().model();
  gain_camera.pixel_step_px = config.gvi_gain_pixel_step;
  auto gvi_rays = map::CameraRays::create(gain_camera);
  if (!gvi_rays.ok()) return Error{"mission: " + gvi_rays.error().message};
  r->gvi_rays_ = std::make_unique<map::CameraRays>(std::move(gvi_rays.value()));

  // Manhole detector on the simulated OS0's own beam geometry.
  auto intrinsics = sim::LidarIntrinsics::load(scenario.lidar.metadata);
  if (!intrinsics.ok()) return Error{"mission: " + intrinsics.error().message};
  mission::OusterBeamIntrinsics beams;
  beams.beam_altitude_deg = intrinsics->altitude_deg;
  beams.beam_azimuth_deg = intrinsics->azimuth_deg;
  beams.columns_per_frame = static_cast<std::uint16_t>(scenario.lidar.columns);
  beams.lidar_origin_to_beam_origin_mm = intrinsics->origin_to_beam_origin_mm;
  beams.lidar_to_sensor = intrinsics->lidar_to_sensor;
  auto table = mission::LidarRayTable::from_ouster(beams);
  if (!table.ok()) return Error{"mission: " + table.error().message};
  if (Status s = config.detector.validate(); !s.ok()) return Error{"mission: " + s.error().message};
  if (Status s = config.tracker.validate(); !s.ok()) return Error{"mission: " + s.error().message};
  mission::TraversalParams traversal = config.traversal;
  traversal.robot.width_m = std::max(scenario.vehicle.box_size_m.x(), scenario.vehicle.box_size_m.y());
  traversal.robot.length_m = traversal.robot.width_m;
  traversal.robot.height_m = scenario.vehicle.box_size_m.z();
  if (Status s = traversal.validate(); !s.ok()) return Error{"mission: " + s.error().message};
  r->config_.traversal = traversal;
  r->detector_ = std::make_unique<mission::ManholeDetector>(std::move(table.value()), config.detector);
  r->tracker_ = std::make_unique<mission::ManholeTracker>(config.tracker);
  r->traversal_ = std::make_unique<mission::ManholeTraversal>(traversal);

  MissionRunner* self = r.get();
  harness.set_scan_listener([self](const LidarScan& scan, const Pose& world_from_sensor) {
    if (self->guarded_route_ != nullptr && !self->guard_tripped_) {
      const mission::PathGuardVerdict v = mission::check_path_ahead(
          self->config_.path_guard_config, *self->guarded_route_,
          self->h_.guidance_progress_m() - self->h_.guidance_lead_m(), self->h_.velocity_enu_mps().norm(),
          self->h_.pose().yaw_rad(), scan.points_sensor, world_from_sensor);
      if (v.blocked) {
        self->guard_tripped_ = true;
        self->guard_verdict_ = v;
      }
    }
    if (!self->detecting_) return;
    const mission::DetectionReport& report = self->detector_->detect(scan, world_from_sensor, self->hint_);
    ++self->detect_stats_.scans;
    if (report.status != mission::DetectionStatus::kOk) {
      ++self->detect_stats_.no_wall;
      return;
    }
    self->detect_stats_.candidates += report.candidates.size();
    self->detect_stats_.rejected_small += report.rejected_small;
    self->detect_stats_.rejected_not_closed += report.rejected_not_closed;
    self->detect_stats_.rejected_size += report.rejected_size;
    self->detect_stats_.rejected_blocked += report.rejected_blocked;
    self->tracker_->update(report);
    self->traversal_->observe(scan.stamp_ns, report.candidates);
  });
  harness.set_tick_listener([self](TimeNs now, const Pose& pose) {
    if (self->observer_ != nullptr)
      self->observer_->on_tick(now, pose, self->modes_.mode(), self->modes_.compartment());
    if (now - self->last_progress_ns_ >= kNsPerS) {
      self->last_progress_ns_ = now;
      self->progress();
    }
  });
  return r;
}

std::optional<std::size_t> MissionRunner::compartment_containing(const Eigen::Vector3d& p) const {
  std::optional<std::size_t> best;
  double best_m = kInf;
  for (std::size_t i = 0; i < priors_.size(); ++i) {
    const map::Aabb& b = priors_[i];
    // Distance outside the box (0 inside), then the distance to its centre to break ties between overlaps.
    const Eigen::Vector3d outside = (b.min_m - p).cwiseMax(p - b.max_m).cwiseMax(0.0);
    const double d = outside.norm() * 1e3 + (p - centre(b)).norm();
    if (outside.norm() < 0.5 && d < best_m) {
      best_m = d;
      best = i;
    }
  }
  return best;
}

bool priors_share_wall(const map::Aabb& pa, const map::Aabb& pb) {
  for (int i = 0; i < 2; ++i) {
    const int j = 1 - i;
    const double gap = std::max(pb.min_m[i] - pa.max_m[i], pa.min_m[i] - pb.max_m[i]);
    const double overlap = std::min(pa.max_m[j], pb.max_m[j]) - std::max(pa.min_m[j], pb.min_m[j]);
    const double overlap_z = std::min(pa.max_m.z(), pb.max_m.z()) - std::max(pa.min_m.z(), pb.min_m.z());
    if (std::abs(gap) <= kPriorsWallGapM && overlap > 0.8 && overlap_z > 0.5) return true;
  }
  return false;
}

bool MissionRunner::adjacent(std::size_t a, std::size_t b) const {
  return std::any_of(connections_.begin(), connections_.end(), [a, b](const auto& c) {
    return (c.first == a && c.second == b) || (c.first == b && c.second == a);
  });
}

void MissionRunner::emit(const std::string& kind, const std::string& detail, const std::string& json) {
  if (observer_ != nullptr) observer_->on_event({h_.now_ns(), kind, detail, json});
}

void MissionRunner::progress() {
  if (observer_ == nullptr) return;
  MissionProgress p;
  p.sim_ns = h_.now_ns();
  p.compartments_total = priors_.size();
  p.compartments_inspected = modes_.inspected_count();
  p.compartment = modes_.compartment();
  p.mode = modes_.mode();
  p.battery_fraction = h_.simulator().battery().remaining_fraction();
  p.sortie = sortie_;
  observer_->on_progress(p);
}

void MissionRunner::record_transition(const mission::Transition& t) {
  const auto name = [this](std::int32_t c) {
    return c >= 0 && static_cast<std::size_t>(c) < ids_.size() ? ids_[static_cast<std::size_t>(c)] : std::string("-");
  };
  emit("transition",
       fmt("%s -> %s on %s (%s), compartment %s, target %s", mission::to_string(t.from), mission::to_string(t.to),
           mission::to_string(t.event), mission::to_string(t.reason), name(t.compartment).c_str(),
           name(t.target_compartment).c_str()),
       fmt("\"from\":\"%s\",\"to\":\"%s\",\"event\":\"%s\",\"reason\":\"%s\",\"compartment\":\"%s\",\"target\":\"%s\"",
           mission::to_string(t.from), mission::to_string(t.to), mission::to_string(t.event),
           mission::to_string(t.reason), name(t.compartment).c_str(), name(t.target_compartment).c_str()));
}

void MissionRunner::reopen_neighbours(std::size_t c) {
  // Each reopening is tied to a wall not looked at yet, and every approach from c that looks marks its wall, so
  // the bound only stops a neighbour that cannot be approached at all from being reopened on every arrival.
  if (neighbours_reopened_[c] >= kMaxNeighbourReopens) return;
  ++neighbours_reopened_[c];
  const std::size_t n = priors_.size();
  for (std::size_t u = 0; u < n; ++u) {
    if (u == c || !adjacent(c, u) || wall_mark(c, u) != 0 || !modes_.reopen(u)) continue;
    ++reopened_;
    emit("compartment_reopened",
         fmt("%s: given up before, but %s is a neighbour whose wall into it has not been looked at", ids_[u].c_str(),
             ids_[c].c_str()),
         fmt("\"compartment\":\"%s\",\"from\":\"%s\"", ids_[u].c_str(), ids_[c].c_str()));
  }
}

// ── routes ──────────────────────────────────────────────────────────────────────────────────────────────

std::vector<std::size_t> MissionRunner::passage_route(std::size_t from, std::size_t to) const {
  if (from == to) return {from};
  // Breadth-first over compartments joined by known passages (few: at most one per traversal).
  std::vector<std::int64_t> parent(priors_.size(), -1);
  std::deque<std::size_t> queue{from};
  parent[from] = static_cast<std::int64_t>(from);
  while (!queue.empty()) {
    const std::size_t c = queue.front();
    queue.pop_front();
    for (const Passage& p : passages_) {
      for (const auto& [a, b] : {std::pair{p.from, p.to}, std::pair{p.to, p.from}}) {
        if (a != c || parent[b] >= 0) continue;
        parent[b] = static_cast<std::int64_t>(c);
        queue.push_back(b);
      }
    }
  }
  if (parent[to] < 0) return {};
  std::vector<std::size_t> route{to};
  while (route.back() != from) route.push_back(static_cast<std::size_t>(parent[route.back()]));
  std::reverse(route.begin(), route.end());
  return route;
}

double MissionRunner::passage_route_cost_m(std::size_t from, std::size_t to) const {
  const std::vector<std::size_t> route = passage_route(from, to);
  if (route.empty()) return kInf;
  double cost = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i) {
    // Flying a passage costs its length at the slow through speed, counted in nominal-speed metres.
    cost += (centre(priors_[route[i]]) - centre(priors_[route[i - 1]])).norm() + 6.0;
  }
  return cost;
}

bool MissionRunner::wide_route(std::span<const mission::Waypoint> route) const {
  // A route the global graph found into another compartment may thread a manhole that happens to be a few
  // voxels wider than the robot box: that is for the slow, centred traversal, not a transit at cruise speed.
  // A transit route keeps `transit_clearance_m` around the robot box everywhere (a large opening does).
  map::RobotBox wide = h_.robot_box();
  wide.margin_m = config_.transit_clearance_m;
  for (std::size_t i = 1; i < route.size(); ++i) {
    if (map::segment_collision(h_.map(), route[i - 1].position_enu_m, route[i].position_enu_m, wide) !=
        map::CollisionStatus::kFree) {
      return false;
    }
  }
  return true;
}

bool MissionRunner::open_windows(std::size_t from, std::size_t to, const Eigen::Vector3d& near, double clearance_m,
                                 std::vector<std::array<Eigen::Vector3d, 3>>& windows) const {
  const ExpectedWall wall = expected_wall(priors_[from], priors_[to]);
  const int i = wall.axis;
  const int j = 1 - i;
  const map::RobotBox robot = h_.robot_box();
  const double c = clearance_m;
  // Where the wall really is: the blueprint may be off by a few decimetres, so the plane is the densest layer
  // of occupied voxels within ±0.4 m of the expected one, over the shared wall's extent.
  const map::VoxelMap& m = h_.map();
  const double res = m.grid().resolution_m();
  const double z_lo = std::max(priors_[from].min_m.z(), priors_[to].min_m.z());
  const double z_hi = std::min(priors_[from].max_m.z(), priors_[to].max_m.z());
  double plane_m = wall.coordinate_m;
  std::size_t densest = 0;
  for (double d = -0.4; d <= 0.4 + 1e-9; d += res) {
    std::size_t n = 0;
    for (double y = wall.lateral_min_m; y <= wall.lateral_max_m; y += res) {
      for (double z = z_lo; z <= z_hi; z += res) {
        Eigen::Vector3d p;
        p[i] = wall.coordinate_m + d;
        p[j] = y;
        p.z() = z;
        n += m.occupancy_at(p) == map::Occupancy::kOccupied ? 1U : 0U;
      }
    }
    if (n > densest) {
      densest = n;
      plane_m = wall.coordinate_m + d;
    }
  }
  // The window: the robot box plus the clearance across the passage, 0.15 m either side of the plate along
  // the normal (stiffeners and webs beside the opening are the approach's business: the robot box's check).
  map::RobotBox window;
  window.margin_m = 0.0;
  window.size_m = robot.size_m + Eigen::Vector3d::Constant(2.0 * (robot.margin_m + c));
  window.size_m[i] = 0.3;
  const double step = std::max(0.1, 2.0 * res);
  const double half_j = 0.5 * window.size_m[j];
  const double half_z = 0.5 * window.size_m.z();
  const double z_min = z_lo + half_z;
  const double z_max = std::min(z_hi, max_height_m_ + robot.half_extents_m().z()) - half_z;
  std::vector<std::pair<double, Eigen::Vector3d>> found;
  for (double y = wall.lateral_min_m + half_j; y <= wall.lateral_max_m - half_j + 1e-9; y += step) {
    for (double z = z_min; z <= z_max + 1e-9; z += step) {
      Eigen::Vector3d w;
      w[i] = plane_m;
      w[j] = y;
      w.z() = std::min(z, max_height_m_);
      if (map::box_collision(m, w, window) != map::CollisionStatus::kFree) continue;
      found.emplace_back((w - near).squaredNorm(), w);
    }
  }
  // Nearest first; ties (none in practice) by position, so the order is reproducible.
  std::sort(found.begin(), found.end(), [](const auto& x, const auto& y) {
    return x.first < y.first ||
           (x.first == y.first &&
            std::lexicographical_compare(x.second.data(), x.second.data() + 3, y.second.data(), y.second.data() + 3));
  });
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[i] = wall.direction;
  windows.clear();
  for (const auto& f : found) windows.push_back({f.second - 0.8 * n, f.second, f.second + 0.8 * n});
  return !windows.empty();
}

bool MissionRunner::route_through_window(std::size_t from, std::size_t to, mission::Path& route) {
  std::vector<std::array<Eigen::Vector3d, 3>> windows;
  window_failure_.clear();
  if (!adjacent(from, to)) {
    window_failure_ = "the compartments share no wall";
    return false;
  }
  // The full clearance first; a narrower opening with less, flown slowly (MissionConfig::window_min_clearance_m).
  double clearance = config_.transit_clearance_m;
  while (!open_windows(from, to, h_.pose().position, clearance, windows)) {
    if (clearance <= config_.window_min_clearance_m + 1e-9) {
      window_failure_ = fmt("no free window in the mapped wall (the robot box with %.2f m clearance or more)",
                            config_.window_min_clearance_m);
      return false;
    }
    clearance = std::max(config_.window_min_clearance_m, clearance - 0.05);
  }
  const bool slow = clearance < config_.transit_clearance_m - 1e-9;
  std::size_t blocked = 0;
  mission::RouteStatus front_status = mission::RouteStatus::kOk;
  // The nearest windows first, at most 8: a web or a bracket may hide the global graph from one window's
  // front, while the next one links (the front is also tried farther out on the window's axis).
  std::size_t tried = 0;
  for (const auto& w : windows) {
    if (++tried > 8) break;
    bool through = true;
    for (std::size_t k = 1; k < w.size(); ++k) {
      through =
          through && map::segment_collision(h_.map(), w[k - 1], w[k], h_.robot_box()) == map::CollisionStatus::kFree;
    }
    if (!through) {
      ++blocked;
      continue;
    }
    const Eigen::Vector3d axis = (w[1] - w[0]).normalized();
    bool linked = false;
    for (const double d : {0.8, 1.2, 1.6}) {
      const Eigen::Vector3d front = w[1] - d * axis;
      if (d > 0.8 && map::segment_collision(h_.map(), front, w[0], h_.robot_box()) != map::CollisionStatus::kFree)
        break;
      front_status = global_->plan_to_point(h_.map(), h_.pose().position, front);
      if (front_status == mission::RouteStatus::kOk) {
        linked = true;
        break;
      }
    }
    if (!linked) continue;
    route = global_->route();  // ends at the front point used: on to 0.8 m in front, through, beyond
    for (std::size_t k = 0; k < w.size(); ++k) {
      const Eigen::Vector3d& p = w[k];
      if (!route.empty() && (route.back().position_enu_m - p).norm() < 1e-6) continue;
      mission::Waypoint wp;
      wp.position_enu_m = p;
      if (slow && k > 0) wp.max_speed_mps = config_.window_slow_speed_mps;  // from the front point, through
      route.push_back(wp);
    }
    last_window_ = w[1];
    last_window_clearance_m_ = clearance;
    return true;
  }
  const std::size_t tried_n = std::min<std::size_t>(windows.size(), 8);
  window_failure_ = fmt("%zu free window(s), %zu tried: %zu with the way through blocked, the others' fronts: %s",
                        windows.size(), tried_n, blocked, blocked == tried_n ? "-" : mission::to_string(front_status));
  return false;
}

void MissionRunner::announce_window(std::size_t from, std::size_t to) {
  emit("open_window",
       fmt("%s -> %s: through the opening's free window at (%.2f, %.2f, %.2f), %.2f m clearance%s", ids_[from].c_str(),
           ids_[to].c_str(), last_window_.x(), last_window_.y(), last_window_.z(), last_window_clearance_m_,
           last_window_clearance_m_ < config_.transit_clearance_m - 1e-9 ? " (narrow: flown slowly)" : ""),
       fmt("\"from\":\"%s\",\"to\":\"%s\",\"centre\":[%.3f,%.3f,%.3f],\"clearance_m\":%.3f", ids_[from].c_str(),
           ids_[to].c_str(), last_window_.x(), last_window_.y(), last_window_.z(), last_window_clearance_m_));
}

mission::NextCompartmentQuery MissionRunner::next_query() {
  std::vector<double>& graph_m = graph_m_;
  std::vector<double>& straight_m = straight_m_;
  graph_m.assign(priors_.size(), kInf);
  straight_m.assign(priors_.size(), kInf);
  const Eigen::Vector3d here = h_.pose().position;
  for (std::size_t c = 0; c < priors_.size(); ++c) {
    // Explored but not inspected happens only when a sortie ended in the middle of a compartment: the new
    // sortie's begin_sortie() makes it unvisited again, so it is a candidate here too.
    if (modes_.state(c) != mission::CompartmentState::kUnvisited &&
        modes_.state(c) != mission::CompartmentState::kExplored) {
      continue;
    }
    if (c == physical_) {  // already in it (a new sortie starting in an unfinished compartment)
      graph_m[c] = 0.0;
      straight_m[c] = 0.0;
      continue;
    }
    // Through mapped free space (large openings): a route into the box, well inside it.
    if (std::none_of(passages_.begin(), passages_.end(), [c](const Passage& p) { return p.to == c; })) {
      const map::Aabb inner = priors_[c].inflated(-0.4);
      if (inner.valid() && global_->plan_to_box(h_.map(), here, inner, max_height_m_) == mission::RouteStatus::kOk &&
          wide_route(global_->route())) {
        graph_m[c] = global_->route_length_m();
      } else if (mission::Path via; route_through_window(physical_, c, via)) {
        graph_m[c] = global_->route_length_m() + 1.6;  // to the window's front, then 0.8 m each side of it
      }
    } else if (std::any_of(passages_.begin(), passages_.end(), [c](const Passage& p) { return p.to == c && p.open; })) {
      // Known large openings all the way (an earlier sortie went there): a transit along them.
      const double cost = passage_route_cost_m(physical_, c);
      if (std::isfinite(cost)) graph_m[c] = cost;
    }
    // Behind a wall: through known passages to a compartment that shares a wall with it, then across.
    double best = kInf;
    for (std::size_t v = 0; v < priors_.size(); ++v) {
      const bool visited = v == physical_ || modes_.state(v) == mission::CompartmentState::kInspected ||
                           modes_.state(v) == mission::CompartmentState::kInspectionFailed ||
                           modes_.state(v) == mission::CompartmentState::kExplored;
      if (!visited || !adjacent(v, c)) continue;
      const double cost = passage_route_cost_m(physical_, v) + (centre(priors_[c]) - centre(priors_[v])).norm();
      best = std::min(best, cost);
    }
    // Known passage into it (an earlier sortie went there): as good as adjacent.
    for (const Passage& p : passages_) {
      if (p.to == c) best = std::min(best, passage_route_cost_m(physical_, p.from));
    }
    straight_m[c] = std::isfinite(best) ? best : 1e6 + (centre(priors_[c]) - here).norm();
  }
  return {graph_m, straight_m};
}

std::optional<double> MissionRunner::turn_to_axis_heading() {
  const double yaw = h_.pose().yaw_rad();
  const double held = mission::nearest_axis_heading(yaw);
  const Eigen::Vector3d here = h_.pose().position;
  // At rest where the turning box says any heading fits (step_clear leaves most flights there; unknown voxels so
  // close are the LiDAR's blind zone, as for step_clear), else on the route's first leg.
  if (std::abs(wrap_angle_rad(yaw - held)) > config_.route_turn_at_rest_rad &&
      map::box_collision(h_.map(), here, map::turning_box(h_.robot_box())) != map::CollisionStatus::kOccupied) {
    const sitl::FlightResult r = h_.fly(single_stop(here, held, 0.3), seconds_to_ns(5.0));
    if (r.outcome == sitl::FlightOutcome::kCollision || h_.collisions() > 0) return std::nullopt;
  }
  return held;
}

bool MissionRunner::fly_route(const mission::Path& given, double timeout_s, const char* what, Heading heading) {
  if (given.empty()) return true;
  const mission::Path* flown = &given;
  if (heading == Heading::kAxisHeld && config_.route_axis_heading) {
    // Checked with the axis-aligned box: flown square on to the axes.
    const std::optional<double> held = turn_to_axis_heading();
    if (!held) return false;
    held_route_.assign(given.begin(), given.end());
    mission::hold_heading(held_route_, *held);
    flown = &held_route_;
  }
  const mission::Path& route = *flown;
  TimeNs next_check = h_.now_ns() + kNsPerS;
  const sitl::FlightMonitor monitor = [this, &next_check](TimeNs now, const Pose&) {
    if (now < next_check) return true;
    next_check = now + kNsPerS;
    return !battery_low();
  };
  const bool preemptible = modes_.mode() != mission::Mode::kReturnHome && modes_.mode() != mission::Mode::kLand &&
                           modes_.mode() != mission::Mode::kManholeTraverse;
  const bool guarded =
      config_.path_guard && modes_.mode() != mission::Mode::kLand && modes_.mode() != mission::Mode::kManholeTraverse;
  const sitl::FlightMonitor guarded_monitor = [this, &monitor, preemptible](TimeNs now, const Pose& pose) {
    if (guard_tripped_) return false;
    return !preemptible || monitor(now, pose);
  };
  guarded_route_ = guarded ? &route : nullptr;
  guard_tripped_ = false;
  const sitl::FlightResult r = h_.fly(route, seconds_to_ns(timeout_s),
                                      guarded ? guarded_monitor : (preemptible ? monitor : sitl::FlightMonitor{}));
  guarded_route_ = nullptr;
  // Guidance's path is the vehicle's start and then the route: its target k is the route's waypoint k − 1.
  last_route_target_ = r.target_waypoint > 0 ? r.target_waypoint - 1 : 0;
  const bool guard_stop = guard_tripped_ && r.outcome == sitl::FlightOutcome::kAborted;
  guard_tripped_ = false;
  if (guard_stop) {
    ++path_guard_stops_;
    const mission::PathGuardVerdict& v = guard_verdict_;
    emit("path_blocked",
         fmt("%s: stopped, %u LiDAR returns in the body's way %.2f m ahead (lookahead %.2f m): the first at (%.2f, "
             "%.2f, %.2f), the body there at (%.2f, %.2f, %.2f)",
             what, v.points, v.ahead_m, v.lookahead_m, v.point_m.x(), v.point_m.y(), v.point_m.z(), v.body_m.x(),
             v.body_m.y(), v.body_m.z()),
         fmt("\"what\":\"%s\",\"points\":%u,\"ahead_m\":%.3f,\"lookahead_m\":%.3f,\"point\":[%.3f,%.3f,%.3f],"
             "\"body\":[%.3f,%.3f,%.3f],\"target_waypoint\":%zu,\"waypoints\":%zu",
             what, v.points, v.ahead_m, v.lookahead_m, v.point_m.x(), v.point_m.y(), v.point_m.z(), v.body_m.x(),
             v.body_m.y(), v.body_m.z(), r.target_waypoint, route.size()));
  }
  global_->add_path(h_.map(), route);
  if (r.outcome == sitl::FlightOutcome::kAborted) {
    // The battery check stopped the flight mid-leg, the vehicle still moving: brake and settle where it is
    // before the caller plans the next route from here (a route begun at speed overshoots its first corner).
    h_.hover(kNsPerS);
  }
  // Every flight that can end beside structure (not a manhole traversal, which ends clear beyond it, nor the
  // landing) leaves the robot where the next plan can start.
  if (modes_.mode() != mission::Mode::kManholeTraverse && modes_.mode() != mission::Mode::kLand) step_clear(what);
  global_->add_position(h_.map(), h_.pose().position);
  if (r.outcome == sitl::FlightOutcome::kCompleted) return true;
  if (r.outcome == sitl::FlightOutcome::kAborted) return false;
  // The route flown goes into the event, 64 of its waypoints: those up to the one guidance was flying to when the
  // flight ended (48 before it, 15 after), so that a failed flight can be replayed against the structure: what was
  // planned there, beside what the vehicle flew (path.csv).
  const std::size_t first = r.target_waypoint > 48 ? r.target_waypoint - 48 : 0;
  const std::size_t last = std::min(route.size(), first + 64);
  std::string route_json = "[";
  for (std::size_t i = first; i < last; ++i) {
    const Eigen::Vector3d& p = route[i].position_enu_m;
    route_json += fmt("%s[%.3f,%.3f,%.3f]", i == first ? "" : ",", p.x(), p.y(), p.z());
  }
  route_json += "]";
  emit("flight_failed", fmt("%s: %s after %.1f s", what, sitl::to_string(r.outcome), ns_to_seconds(r.duration_ns)),
       fmt("\"what\":\"%s\",\"outcome\":\"%s\",\"waypoints\":%zu,\"target_waypoint\":%zu,\"route_first\":%zu,"
           "\"route\":",
           what, sitl::to_string(r.outcome), route.size(), r.target_waypoint, first) +
           route_json);
  return false;
}

bool MissionRunner::step_clear(const char* after) {
  if (h_.collisions() > 0) return false;  // a contact ends the mission's flying; nothing to plan from
  const map::RobotBox bare{h_.robot_box().size_m, 0.0};
  const map::RobotBox turning = map::turning_box(h_.robot_box());
  const Eigen::Vector3d here = h_.pose().position;
  if (map::box_collision(h_.map(), here, turning) != map::CollisionStatus::kOccupied) return true;
  // Half a voxel finds the first free centre to within a few centimetres; the turning box first (every planner
  // can start there), the bare box if the turning box fits nowhere within reach (the global graph's bare links).
  // Unknown counts as free for the target: within step_clear_max_m of the body is the LiDAR's blind zone, which
  // the body itself occupies (the planners clear the unknown voxels under the robot box the same way).
  const double step_m = 0.5 * h_.map().grid().resolution_m();
  map::CollisionOptions blind_zone;
  blind_zone.unknown_is_free = true;
  std::optional<Eigen::Vector3d> to =
      map::nearest_free_position(h_.map(), here, turning, config_.step_clear_max_m, step_m, blind_zone);
  const char* box = "turning";
  if (!to) {
    // No room for the turning box within reach: where the bare box is clear the global graph's bare links leave.
    if (map::box_collision(h_.map(), here, bare) != map::CollisionStatus::kOccupied) return true;
    to = map::nearest_free_position(h_.map(), here, bare, config_.step_clear_max_m, step_m, blind_zone);
    box = "bare";
  }
  if (!to) {
    emit("step_clear_failed",
         fmt("after %s: the map puts the robot box in collision at (%.2f, %.2f, %.2f) and no free point is within "
             "%.2f m",
             after, here.x(), here.y(), here.z(), config_.step_clear_max_m),
         fmt("\"after\":\"%s\",\"position\":[%.3f,%.3f,%.3f]", after, here.x(), here.y(), here.z()));
    return false;
  }
  ++step_clears_;
  const double distance_m = (*to - here).norm();
  emit("step_clear",
       fmt("after %s: the map puts the robot's turning box in collision at (%.2f, %.2f, %.2f); moving %.2f m to "
           "where the %s box is free",
           after, here.x(), here.y(), here.z(), distance_m, box),
       fmt("\"after\":\"%s\",\"from\":[%.3f,%.3f,%.3f],\"to\":[%.3f,%.3f,%.3f],\"box\":\"%s\"", after, here.x(),
           here.y(), here.z(), to->x(), to->y(), to->z(), box));
  // Slow and with the yaw held: the body does not turn towards what it is beside.
  const sitl::FlightResult r = h_.fly(single_stop(*to, h_.pose().yaw_rad(), 0.2), seconds_to_ns(10.0));
  return r.outcome == sitl::FlightOutcome::kCompleted;
}

bool MissionRunner::fly_to_point(const Eigen::Vector3d& target, double timeout_s, const char* what) {
  const Eigen::Vector3d here = h_.pose().position;
  if ((target - here).norm() < 0.1) return true;
  mission::RouteStatus s = global_->plan_to_point(h_.map(), here, target);
  if (s != mission::RouteStatus::kOk) {
    // The exact point may be blocked by a voxel: the nearest free point of a small box around it.
    for (const double size : {0.8, 1.6}) {
      const map::Aabb box = map::Aabb::from_center_size(target, Eigen::Vector3d(size, size, 0.75 * size));
      s = global_->plan_to_box(h_.map(), here, box, max_height_m_);
      if (s == mission::RouteStatus::kOk) break;
    }
  }
  if (s != mission::RouteStatus::kOk) {
    // Last resorts, both through space the map knows to be free for the bare robot box: straight there, or
    // by way of the middle of the target's compartment (where the graph is dense) and then straight.
    map::RobotBox bare = h_.robot_box();
    bare.margin_m = 0.0;
    const auto straight = [&](const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
      return map::segment_collision(h_.map(), from, to, bare) == map::CollisionStatus::kFree;
    };
    const auto fly_straight = [&](const Eigen::Vector3d& to) {
      mission::Path p = single_stop(to, h_.pose().yaw_rad(), 0.5);
      if (config_.route_axis_heading) {  // checked with the axis-aligned box: flown square on to the axes
        const std::optional<double> held = turn_to_axis_heading();
        if (!held) return false;
        p.front().yaw_rad = *held;  // single_stop's kFixed
      } else {
        p.front().yaw_mode = mission::YawMode::kAlongPath;
      }
      return h_.fly(p, seconds_to_ns(timeout_s)).outcome == sitl::FlightOutcome::kCompleted;
    };
    if (straight(here, target)) return fly_straight(target);
    if (const auto c = compartment_containing(target)) {
      const map::Aabb inner = priors_[*c].inflated(-0.4);
      if (inner.valid() && global_->plan_to_box(h_.map(), here, inner, max_height_m_) == mission::RouteStatus::kOk) {
        const mission::Path route = global_->route();
        if (straight(route.back().position_enu_m, target) && fly_route(route, timeout_s, what, Heading::kAxisHeld)) {
          return fly_straight(target);
        }
      }
    }
    emit("no_route",
         fmt("%s: no route to (%.2f, %.2f, %.2f): %s", what, target.x(), target.y(), target.z(), mission::to_string(s)),
         fmt("\"what\":\"%s\",\"status\":\"%s\"", what, mission::to_string(s)));
    return false;
  }
  return fly_route(global_->route(), timeout_s, what, Heading::kAxisHeld);
}

bool MissionRunner::fly_passage(const Passage& passage, bool reverse) {
  if (passage.open) {  // a large opening: the global graph through mapped free space
    const std::size_t to = reverse ? passage.from : passage.to;
    const map::Aabb inner = priors_[to].inflated(-0.4);
    mission::Path route;
    const mission::RouteStatus s = global_->plan_to_box(h_.map(), h_.pose().position, inner, max_height_m_);
    if (s == mission::RouteStatus::kOk) {
      route = global_->route();
    } else if (route_through_window(reverse ? passage.to : passage.from, to, route)) {
      announce_window(reverse ? passage.to : passage.from, to);
    } else {
      const std::size_t from = reverse ? passage.to : passage.from;
      emit("no_route",
           fmt("through the large opening %s -> %s from (%.2f, %.2f, %.2f): %s; windows: %s", ids_[from].c_str(),
               ids_[to].c_str(), h_.pose().position.x(), h_.pose().position.y(), h_.pose().position.z(),
               mission::to_string(s), window_failure_.c_str()),
           fmt("\"what\":\"large opening\",\"from\":\"%s\",\"to\":\"%s\",\"status\":\"%s\"", ids_[from].c_str(),
               ids_[to].c_str(), mission::to_string(s)));
      return false;
    }
    if (!fly_route(route, config_.transit_timeout_s, "through a large opening", Heading::kAxisHeld)) return false;
    physical_ = to;
    return true;
  }
  std::vector<mission::TraversalWaypoint> w = passage.through;
  if (reverse) {
    std::reverse(w.begin(), w.end());
    for (auto& p : w) p.yaw_rad = std::remainder(p.yaw_rad + std::numbers::pi, 2.0 * std::numbers::pi);
  }
  if (w.empty()) return false;
  mission::OpeningCandidate axis = passage.opening;
  if (reverse) axis.normal_enu = -axis.normal_enu;
  const std::size_t into = reverse ? passage.from : passage.to;
  // The manhole as the first time: approach point, its opening re-detected from this side, the slow centred flight.
  const auto as_first_time = [&]() {
    std::vector<mission::TraversalWaypoint> through;
    mission::OpeningCandidate refined;
    double max_tracking_error_m = 0.0;
    // Each attempt that leaves the budget backs out first (traverse_detected), so trying again is safe.
    bool passed = false;
    const bool homeward = modes_.mode() == mission::Mode::kReturnHome;
    const std::uint32_t attempts =
        config_.known_manhole_first_time_attempts + (homeward ? config_.return_home_extra_attempts : 0U);
    std::uint32_t made = 0;
    for (; made < attempts && !passed; ++made) {
      if (made >= config_.known_manhole_first_time_attempts) {
        // Into half the reserve, no further: what is left above that must still cover the way home from here.
        const sim::BatteryModel& battery = h_.simulator().battery();
        const Homing e = homing_estimate();
        const double half_reserve_s = 0.5 * battery.spec().reserve_fraction * battery.hover_endurance_s();
        const double time_home_s = e.speed_mps > 0.0 ? e.route_m / e.speed_mps : kInf;
        if (!another_first_time_attempt(config_, made, homeward, e.usable_s, half_reserve_s, time_home_s)) break;
        emit("traversal_retry",
             fmt("known manhole %s-%s on the way home: attempt %u (battery %.0f %%)", ids_[passage.from].c_str(),
                 ids_[passage.to].c_str(), made + 1, 100.0 * battery.remaining_fraction()),
             fmt("\"from\":\"%s\",\"to\":\"%s\",\"attempt\":%u,\"remaining_fraction\":%.4f", ids_[passage.from].c_str(),
                 ids_[passage.to].c_str(), made + 1, battery.remaining_fraction()));
      }
      passed = traverse_detected(axis, physical_, into, through, refined, max_tracking_error_m) ==
               mission::Event::kTraversed;
    }
    if (!passed) {
      emit("flight_failed", fmt("known manhole %s-%s: not passed as the first time either (%u attempts)",
                                ids_[passage.from].c_str(), ids_[passage.to].c_str(), made));
      return false;
    }
    emit("manhole_flown",
         fmt("through the known manhole into %s, re-detected, max tracking error %.3f m, in the wall's zone "
             "up to %.3f m off the axis across and %.3f m up",
             ids_[into].c_str(), max_tracking_error_m, through_offset_m_[0], through_offset_m_[1]),
         fmt("\"into\":\"%s\",\"redetected\":true,\"max_tracking_error_m\":%.4f,\"max_lateral_m\":%.4f,"
             "\"max_vertical_m\":%.4f",
             ids_[into].c_str(), max_tracking_error_m, through_offset_m_[0], through_offset_m_[1]));
    return true;
  };
  mission::TraversalParams budget = config_.traversal;
  if (config_.known_manhole_tracking_margin_m >= 0.0)
    budget.tracking_margin_m = config_.known_manhole_tracking_margin_m;
  // A manhole with only a few centimetres a side (a 0.5 m one: 0.06 m for the 0.38 m robot) is not flown on the
  // known axis, which the vehicle cannot hold that closely at the known-manhole speed: as the first time.
  if (0.5 * (passage.opening.width_m - config_.traversal.robot.width_m) - config_.traversal.tracking_margin_m <
      config_.known_manhole_min_budget_m) {
    return as_first_time();
  }
  // To the passage's start with the through heading, then straight through at the slow speed. When the
  // start does not link to the global graph (it is where the robot stopped after the first traversal, and
  // that vertex may have been dropped), the robot joins the through path at its first waypoint that links,
  // with the body still in front of the wall (by position: the fitted approach and exit differ in length).
  const double in_front_m = -(0.5 * config_.traversal.robot.length_m + 0.05);
  std::size_t joinable = 0;
  while (joinable < w.size() && (w[joinable].position_enu - axis.centre_enu).dot(axis.normal_enu) <= in_front_m) {
    ++joinable;
  }
  joinable = std::max<std::size_t>(1, joinable);
  std::size_t first = 0;
  for (; first < joinable; ++first) {
    if (fly_to_point(w[first].position_enu, config_.transit_timeout_s, "to a known manhole")) break;
    if (battery_preempted_) return false;
  }
  if (first == joinable) return false;
  w.erase(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(first));
  const std::vector<mission::TraversalWaypoint> slow = w;  // at the first traversal's speed
  if (config_.known_manhole_speed_mps > 0.0) {
    for (auto& p : w) p.speed_mps = config_.known_manhole_speed_mps;
  }
  // The first traversal's clearance budget on the known axis (its normal along the direction of travel),
  // checked on every guidance tick: leaving it stops the flight, the robot backs out along the axis and tries
  // once more at the first traversal's speed, then as the first time.
  const double through_yaw = w.back().yaw_rad;
  mission::AxisError off;
  through_offset_m_ = {0.0, 0.0};
  const sitl::FlightMonitor monitor = [&](TimeNs, const Pose& pose) {
    off = mission::axis_error(axis, through_yaw, pose, budget);
    if (mission::in_wall_zone(off, budget)) {
      through_offset_m_[0] = std::max(through_offset_m_[0], std::abs(off.lateral_m));
      through_offset_m_[1] = std::max(through_offset_m_[1], std::abs(off.vertical_m));
    }
    return !mission::outside_clearance_budget(off, budget);
  };
  const char* ids_from = ids_[passage.from].c_str();
  const char* ids_to = ids_[passage.to].c_str();
  sitl::FlightResult r;
  for (int attempt = 0; attempt < 2; ++attempt) {
    const mission::Path align = single_stop(w.front().position_enu, w.front().yaw_rad, 0.3);
    if (h_.fly(align, seconds_to_ns(10.0)).outcome != sitl::FlightOutcome::kCompleted) return false;
    r = fly_through(to_path(attempt == 0 ? w : slow), seconds_to_ns(config_.traverse_timeout_s), monitor);
    if (r.outcome != sitl::FlightOutcome::kAborted) break;
    emit("known_manhole_aborted",
         fmt("%s-%s, attempt %d: %.3f m across and %.3f m up off the known axis (budget %.3f / %.3f m); backing out",
             ids_from, ids_to, attempt + 1, off.lateral_m, off.vertical_m, off.lateral_budget_m, off.vertical_budget_m),
         fmt("\"from\":\"%s\",\"to\":\"%s\",\"attempt\":%d,\"lateral_m\":%.4f,\"vertical_m\":%.4f", ids_from, ids_to,
             attempt + 1, off.lateral_m, off.vertical_m));
    // Back along the axis and onto it (mission::back_out_legs) to the start's plane, then to the start.
    const Eigen::Vector3d here = h_.pose().position;
    const double start_distance_m = -(w.front().position_enu - axis.centre_enu).dot(axis.normal_enu);
    std::array<Eigen::Vector3d, 2> legs{};
    const std::size_t n_legs =
        mission::back_out_legs(axis.centre_enu, axis.normal_enu, here, w.front().position_enu, start_distance_m, legs);
    std::vector<mission::TraversalWaypoint> back;
    back.push_back({here, through_yaw, config_.traversal.back_out_speed_mps});
    for (std::size_t k = 0; k < n_legs; ++k)
      back.push_back({legs[k], through_yaw, config_.traversal.back_out_speed_mps});
    if (fly_through(to_path(back), seconds_to_ns(config_.traverse_timeout_s)).outcome !=
        sitl::FlightOutcome::kCompleted) {
      break;
    }
  }
  // Both flights along the known axis left the budget (an axis found from the other side, a tracking error the
  // vehicle does not usually make): the manhole as the first time, its opening re-detected from this side.
  if (r.outcome == sitl::FlightOutcome::kAborted) return as_first_time();
  if (r.outcome != sitl::FlightOutcome::kCompleted) {
    emit("flight_failed", fmt("known manhole %s-%s: %s", ids_from, ids_to, sitl::to_string(r.outcome)));
    return false;
  }
  physical_ = reverse ? passage.from : passage.to;
  global_->add_position(h_.map(), h_.pose().position);
  emit("manhole_flown",
       fmt("through the known manhole into %s, in the wall's zone up to %.3f m off the axis across and %.3f m up",
           ids_[physical_].c_str(), through_offset_m_[0], through_offset_m_[1]),
       fmt("\"into\":\"%s\",\"max_lateral_m\":%.4f,\"max_vertical_m\":%.4f", ids_[physical_].c_str(),
           through_offset_m_[0], through_offset_m_[1]));
  return true;
}

std::vector<Passage>::iterator MissionRunner::passage_between(std::size_t a, std::size_t b) {
  return std::find_if(passages_.begin(), passages_.end(),
                      [&](const Passage& p) { return (p.from == a && p.to == b) || (p.to == a && p.from == b); });
}

bool MissionRunner::fly_to_compartment(std::size_t compartment) {
  const std::vector<std::size_t> route = passage_route(physical_, compartment);
  if (route.empty()) return false;
  for (std::size_t i = 1; i < route.size(); ++i) {
    const auto it = passage_between(route[i - 1], route[i]);
    if (it == passages_.end()) return false;
    const TimeNs start_ns = h_.now_ns();
    if (!fly_passage(*it, it->from != route[i - 1])) return false;
    if (!it->open) it->flown_s = std::max(it->flown_s, ns_to_seconds(h_.now_ns() - start_ns));
  }
  return true;
}

MissionRunner::Homing MissionRunner::homing_estimate() {
  const sim::BatteryModel& battery = h_.simulator().battery();
  Homing out;
  out.remaining_fraction = battery.remaining_fraction();
  out.usable_s = (battery.remaining_fraction() - battery.spec().reserve_fraction) * battery.hover_endurance_s();
  // Time home: the passages back, each as long as its measured flight as a known passage (else estimated
  // from the compartments' distance, flown slowly), then the straight distance home at the nominal speed.
  out.speed_mps = h_.scenario().mission.nominal_speed_mps;
  const std::optional<std::size_t> home = compartment_containing(home_);
  double distance_m = 0.0;  // estimated hops and the last leg, in route metres (× 1.3 for the turns)
  double measured_s = 0.0;  // measured hops
  double hop_margin_s = 0.0;
  std::size_t passages = 0;
  if (home) {
    const std::vector<std::size_t> route = passage_route(physical_, *home);
    passages = route.empty() ? 0 : route.size() - 1;
    if (route.empty()) distance_m = kInf;
    for (std::size_t i = 1; i < route.size(); ++i) {
      const auto it = passage_between(route[i - 1], route[i]);
      if (it != passages_.end() && it->flown_s > 0.0) {
        measured_s += it->flown_s;
        hop_margin_s += config_.homing_measured_hop_margin_s;
      } else {
        distance_m += passage_route_cost_m(route[i - 1], route[i]);
        hop_margin_s += 8.0;
      }
    }
  }
  distance_m += (h_.pose().position - home_).norm() * (passages == 0 ? 1.0 : 0.0) + 2.0;
  out.route_m = distance_m * 1.3 + measured_s * out.speed_mps;
  out.margin_s = config_.homing_margin_s + hop_margin_s;
  return out;
}

bool MissionRunner::battery_low() {
  if (battery_preempted_) return true;
  const Homing e = homing_estimate();
  const mission::HomingDecision d = mission::homing_check(e.route_m, e.speed_mps, e.usable_s, e.margin_s);
  if (d.return_now) {
    battery_preempted_ = true;
    note_homing_estimate(d.time_home_s);
    emit("battery_reserve",
         fmt("battery %.0f %%: %.0f s usable, %.0f s needed to fly home", 100.0 * e.remaining_fraction, e.usable_s,
             d.time_home_s),
         fmt("\"remaining_fraction\":%.4f,\"usable_s\":%.1f,\"time_home_s\":%.1f", e.remaining_fraction, e.usable_s,
             d.time_home_s));
  }
  const double elapsed_s = ns_to_seconds(h_.now_ns());
  if (!time_limit_hit_ && elapsed_s > config_.max_mission_seconds) {
    time_limit_hit_ = true;
    battery_preempted_ = true;
    emit("time_limit", fmt("the mission's time limit of %.0f s is reached", config_.max_mission_seconds));
  }
  return battery_preempted_;
}

double MissionRunner::distance_from_home_m() const { return (h_.pose().position - home_).head<2>().norm(); }

void MissionRunner::note_homing_estimate(double time_home_s) {
  if (std::isfinite(homing_estimate_s_) || !std::isfinite(time_home_s)) return;  // the first turn home counts
  homing_estimate_s_ = time_home_s;
  homing_estimate_ns_ = h_.now_ns();
}

std::optional<MissionRunner::NoFit> MissionRunner::gvi_flight_does_not_fit(const mission::GviPlan& plan) {
  const double predicted_s = plan.stats.reference_flight_s;
  if (!(config_.gvi_defer_factor > 0.0) || !(predicted_s > 0.0)) return std::nullopt;
  NoFit n;
  n.flight_s = config_.gvi_defer_factor * predicted_s;
  n.estimate = homing_estimate();
  // After the whole flight the robot is still in this compartment: the way home from here.
  n.decision = mission::homing_check(n.estimate.route_m, n.estimate.speed_mps, n.estimate.usable_s - n.flight_s,
                                     n.estimate.margin_s);
  if (!n.decision.return_now) return std::nullopt;
  return n;
}

bool MissionRunner::defer_inspection(std::size_t c, const mission::GviPlan& plan) {
  // This sortie has nothing else to show for itself: fly what it can.
  if (inspected_this_sortie_ == 0) return false;
  const std::optional<NoFit> n = gvi_flight_does_not_fit(plan);
  if (!n) return false;
  const double flight_s = n->flight_s;
  const Homing& e = n->estimate;
  const mission::HomingDecision& d = n->decision;
  battery_preempted_ = true;
  note_homing_estimate(d.time_home_s);
  ++gvi_tally_.deferred;
  emit("gvi_deferred",
       fmt("%s: its GVI flight (≈ %.0f s) and the way home (%.0f s) do not fit the %.0f s usable: inspected whole "
           "on the next sortie",
           ids_[c].c_str(), flight_s, d.time_home_s, e.usable_s),
       fmt("\"compartment\":\"%s\",\"flight_s\":%.1f,\"time_home_s\":%.1f,\"usable_s\":%.1f", ids_[c].c_str(), flight_s,
           d.time_home_s, e.usable_s));
  return true;
}

namespace {
double box_surface_m2(const map::Aabb& b) {
  const Eigen::Vector3d d = b.size_m();
  return 2.0 * (d.x() * d.y() + d.x() * d.z() + d.y() * d.z());
}
}  // namespace

bool MissionRunner::defer_before_leaving(std::size_t target, bool through_manhole) {
  if (!config_.gvi_defer_before_leaving || !(config_.gvi_defer_factor > 0.0) || inspected_this_sortie_ == 0 ||
      !std::isfinite(min_predicted_s_per_m2_)) {
    return false;
  }
  if (modes_.state(target) == mission::CompartmentState::kInspected || gvi_flights_[target] > 0 ||
      !gvi_remainders_[target].empty()) {
    return false;  // inspected, or with a flight of its own (a rest, a residual): its own plan decides
  }
  // The way home from here stands for the way home from there only where there is no nearer home.
  const Eigen::Vector3d centre = 0.5 * (priors_[target].min_m + priors_[target].max_m);
  if ((centre - home_).head<2>().norm() < distance_from_home_m()) return false;
  const double predicted_s = min_predicted_s_per_m2_ * box_surface_m2(priors_[target]);
  const double flight_s = config_.gvi_defer_factor * predicted_s;
  // Each manhole on the way there — the new one looked for, or the known ones of a transit's route — is flown there
  // and back, each at least the quickest manhole flown again in this run (none counted before one is), and the way
  // home from there has each hop's margin more; through open space nothing is counted for them.
  std::size_t manholes = through_manhole ? 1 : 0;
  if (!through_manhole) {
    const std::vector<std::size_t> route = passage_route(physical_, target);
    for (std::size_t i = 1; i < route.size(); ++i) {
      const auto it = passage_between(route[i - 1], route[i]);
      if (it != passages_.end() && !it->open) ++manholes;
    }
  }
  double quickest_s = 0.0;
  for (const Passage& p : passages_) {
    if (!p.open && p.flown_s > 0.0 && (quickest_s == 0.0 || p.flown_s < quickest_s)) quickest_s = p.flown_s;
  }
  const double hop_s = quickest_s * static_cast<double>(manholes);
  const double hop_margin_s =
      quickest_s > 0.0 ? config_.homing_measured_hop_margin_s * static_cast<double>(manholes) : 0.0;
  const Homing e = homing_estimate();
  const mission::HomingDecision d =
      mission::homing_check(e.route_m, e.speed_mps, e.usable_s - flight_s - 2.0 * hop_s, e.margin_s + hop_margin_s);
  if (!d.return_now) return false;
  battery_preempted_ = true;
  note_homing_estimate(d.time_home_s);
  ++gvi_tally_.deferred;
  const double margin_s = e.margin_s + hop_margin_s;
  emit("gvi_deferred",
       fmt("%s, before going there: its GVI flight (≈ %.0f s, from the flights so far), %.0f s of manholes there and "
           "back, the way home (%.0f s) and its %.0f s margin do not fit the %.0f s usable: inspected whole on the "
           "next sortie",
           ids_[target].c_str(), flight_s, 2.0 * hop_s, d.time_home_s, margin_s, e.usable_s),
       fmt("\"compartment\":\"%s\",\"before_leaving\":true,\"flight_s\":%.1f,\"hops_s\":%.1f,\"time_home_s\":%.1f,"
           "\"margin_s\":%.1f,\"usable_s\":%.1f",
           ids_[target].c_str(), flight_s, 2.0 * hop_s, d.time_home_s, margin_s, e.usable_s));
  return true;
}

bool MissionRunner::skip_residual(std::size_t c, std::uint32_t pass, const mission::GviPlan& plan) {
  const std::optional<NoFit> n = gvi_flight_does_not_fit(plan);
  if (!n) return false;
  const double flight_s = n->flight_s;
  const Homing& e = n->estimate;
  const mission::HomingDecision& d = n->decision;
  // The compartment has had its whole plan flown: a residual the battery would cut would send it back to
  // unvisited and the next sortie would plan it again. It stays inspected; the battery check goes on as before.
  ++gvi_tally_.residuals_skipped;
  emit("gvi_residual_skipped",
       fmt("%s pass %u: its flight (≈ %.0f s) and the way home (%.0f s) do not fit the %.0f s usable: not flown",
           ids_[c].c_str(), pass + 1, flight_s, d.time_home_s, e.usable_s),
       fmt("\"compartment\":\"%s\",\"pass\":%u,\"flight_s\":%.1f,\"time_home_s\":%.1f,\"usable_s\":%.1f",
           ids_[c].c_str(), pass + 1, flight_s, d.time_home_s, e.usable_s));
  return true;
}

// ── modes ───────────────────────────────────────────────────────────────────────────────────────────────

mission::Event MissionRunner::explore() {
  const std::size_t c = static_cast<std::size_t>(modes_.compartment());
  physical_ = c;
  const TimeNs start_ns = h_.now_ns();
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();
  std::uint32_t no_sample = 0;
  mission::VeStatus last = mission::VeStatus::kInvalidRequest;
  std::uint32_t iterations = 0;
  // The first look lasts until VE has judged this compartment once (a path to fly, or explored), so a hover for
  // want of a sample or a battery reserve before any iteration does not use it up.
  bool first_look = looked_inside_[c] == 0;
  for (; iterations < config_.ve_max_iterations; ++iterations) {
    if (battery_low()) return mission::Event::kBatteryReserve;
    if (ns_to_seconds(h_.now_ns() - start_ns) > config_.ve_max_seconds) break;
    if (iterations == 0) step_clear("arriving to explore");  // e.g. a start beside structure
    mission::VeRequest request;
    request.robot_pose_world = h_.pose();
    request.compartment_world = priors_[c];
    request.max_height_m = max_height_m_;
    request.exploration_direction_world = direction;
    request.iteration = ve_iteration_++;
    if (first_look && std::isfinite(config_.ve_first_look_min_gain_m3)) {
      request.min_gain_m3 = config_.ve_first_look_min_gain_m3;
    }
    last = explorer_->iterate(h_.map(), request);
    if (last == mission::VeStatus::kPath || last == mission::VeStatus::kExplored) {
      first_look = false;
      looked_inside_[c] = 1;
    }
    if (!global_->has_home()) global_->add_position(h_.map(), h_.pose().position);
    if (last == mission::VeStatus::kExplored) break;
    if (last == mission::VeStatus::kNoFeasibleSample && no_sample < config_.ve_max_no_sample_hovers) {
      ++no_sample;
      h_.hover(kNsPerS / 2);
      continue;
    }
    if (last != mission::VeStatus::kPath) break;
    const mission::Path path = explorer_->path();
    if (!fly_route(path, config_.ve_flight_timeout_s, "VE path", Heading::kAsPlanned)) {
      if (battery_preempted_) return mission::Event::kBatteryReserve;
      if (h_.collisions() > 0) break;
      continue;  // replan from where it stopped
    }
    direction = path.back().position_enu_m - path.front().position_enu_m;
  }
  // VE samples a box a little larger than the prior (the blueprint may be off); through a large opening that
  // box reaches into the neighbour, and a path may end there. GVI plans from inside the compartment.
  if (compartment_containing(h_.pose().position) != c && !battery_preempted_) {
    const map::Aabb inner = priors_[c].inflated(-0.4);
    if (inner.valid() &&
        global_->plan_to_box(h_.map(), h_.pose().position, inner, max_height_m_) == mission::RouteStatus::kOk) {
      fly_route(global_->route(), config_.transit_timeout_s, "back into the compartment", Heading::kAxisHeld);
    }
  }
  compartment_seconds_[c] += ns_to_seconds(h_.now_ns() - start_ns);
  const bool explored = last == mission::VeStatus::kExplored;
  // The last iteration's largest Γ_VE, as a volume: what "explored" was judged on (VeConfig::min_gain_m3).
  const double res = h_.map().grid().resolution_m();
  const double last_gain_m3 = explorer_->stats().max_vertex_gain_voxels * res * res * res;
  emit(explored ? "explored" : "explore_stalled",
       fmt("%s: %s after %u iterations, %.1f s (largest gain %.3f m3)", ids_[c].c_str(), mission::to_string(last),
           iterations, ns_to_seconds(h_.now_ns() - start_ns), last_gain_m3),
       fmt("\"compartment\":\"%s\",\"status\":\"%s\",\"iterations\":%u,\"seconds\":%.2f,\"max_gain_m3\":%.4f",
           ids_[c].c_str(), mission::to_string(last), iterations, ns_to_seconds(h_.now_ns() - start_ns), last_gain_m3));
  return explored ? mission::Event::kExplored : mission::Event::kExploreStalled;
}

mission::Event MissionRunner::inspect() {
  const std::size_t c = static_cast<std::size_t>(modes_.compartment());
  const TimeNs start_ns = h_.now_ns();
  const map::Aabb& prior = priors_[c];
  auto planner = mission::GviPlanner::create(h_.map().grid(), prior.max_m - prior.min_m,
                                             gvi_rays_->directions_camera().size(), config_.gvi);
  if (!planner.ok()) {
    emit("inspection_failed", ids_[c] + ": " + planner.error().message);
    return mission::Event::kInspectionFailed;
  }
  planner->set_task_runner(h_.task_runner());  // the mapping workers are idle while the planner runs
  map::SurfaceFilter vc;
  if (!h_.scenario().mission.inspect_floor) {
    vc.exclude_z_band(prior.min_m.z() - 10.0, prior.min_m.z() + 1.5 * h_.map().grid().resolution_m());
    vc.keep_risers(config_.gvi_keep_risers);
  }
  // Where GVI plans again when the robot's spot does not serve: the compartment's middle, under the cap.
  const auto centre = [&]() {
    Eigen::Vector3d p = 0.5 * (prior.min_m + prior.max_m);
    p.z() = std::min(p.z(), max_height_m_ - 0.5);
    return p;
  };
  bool any = false;
  // A flight the path guard stopped left part of its plan unflown: the next pass plans it again (from where the
  // robot stopped, on the map its LiDAR saw there), and such a stop adds a pass, at most two.
  std::uint32_t passes = config_.gvi_passes;
  bool previous_whole = false;  // the last pass's flight completed with no guard stop
  std::uint32_t first_pass = 0;
  if (!config_.gvi_resume_cut_flights) gvi_remainders_[c].clear();  // a checkpoint's, resumed with it off
  if (!gvi_remainders_[c].empty()) {
    // A flight the battery cut in an earlier sortie: the rest of it first, as this compartment's first pass.
    if (battery_low()) return mission::Event::kBatteryReserve;
    mission::Path rest = std::move(gvi_remainders_[c]);
    gvi_remainders_[c].clear();
    GviFlight f;
    if (resume_gvi(c, std::move(rest), f)) {
      if (!f.flown) {
        if (battery_preempted_) return mission::Event::kBatteryReserve;
        if (h_.collisions() > 0) return mission::Event::kInspectionFailed;
      }
      any = true;
      previous_whole = f.whole();
      first_pass = 1;
      // A guard stop or a stretch not reached left part of the rest unflown: one more pass, at most two.
      if ((f.guard_stop || f.skipped) && passes < config_.gvi_passes + 2) ++passes;
    } else if (battery_preempted_) {
      return mission::Event::kBatteryReserve;
    } else if (h_.collisions() > 0) {
      return mission::Event::kInspectionFailed;
    }
  }
  bool partial = false;  // the first plan left most viewpoints unreachable (gvi_plan_partial)
  for (std::uint32_t pass = first_pass; pass < passes; ++pass) {
    if (battery_low()) return mission::Event::kBatteryReserve;
    // After a GVI flight here (an earlier pass, or one the battery cut in an earlier sortie) the plan is a
    // residual: seen counts as λ_C does, and a plan below gvi_min_residual_voxels is not flown.
    const bool residual = pass > 0 || gvi_flights_[c] > 0;
    if (residual) planner->set_gain_seen_rule(config_.gvi_residual_seen_rule);
    auto plan = planner->plan(h_.map(), *gvi_rays_, vc, prior, h_.pose().position);
    if (!plan.ok() && !any) {
      // GVI's graph holds the robot box at any heading; where exploration stopped (by a wall, a web) that box
      // may not fit, or no free edge leaves it. Plan again from the middle of the compartment.
      emit("gvi_plan_failed", ids_[c] + ": " + plan.error().message + "; again from the compartment's centre");
      if (!fly_to_point(centre(), config_.transit_timeout_s, "to the compartment's centre")) {
        if (battery_preempted_) return mission::Event::kBatteryReserve;
      }
      if (h_.collisions() > 0) return mission::Event::kInspectionFailed;
      plan = planner->plan(h_.map(), *gvi_rays_, vc, prior, h_.pose().position);
    }
    if (plan.ok() && !any && config_.gvi_retry_unreachable_share < 1.0 &&
        static_cast<double>(plan->stats.extension.viewpoints_unreachable) >=
            config_.gvi_retry_unreachable_share * static_cast<double>(plan->stats.viewpoints)) {
      // Most viewpoints outside the robot's component: where exploration left the robot (by a web frame's ring,
      // just through a manhole) the graph could not reach the rest of the compartment (exp3 K3: 836 of 856 once,
      // 100–120 usually). Try from the middle, and keep the plan that covers more.
      const Eigen::Vector3d here = h_.pose().position;
      partial = true;
      emit("gvi_plan_partial",
           fmt("%s: %d of %u viewpoints unreachable from here; again from the compartment's centre", ids_[c].c_str(),
               plan->stats.extension.viewpoints_unreachable, plan->stats.viewpoints));
      if (fly_to_point(centre(), config_.transit_timeout_s, "to the compartment's centre")) {
        auto again = planner->plan(h_.map(), *gvi_rays_, vc, prior, h_.pose().position);
        if (again.ok() && again->stats.covered_voxels > plan->stats.covered_voxels) {
          plan = std::move(again);
        } else {
          // The first plan starts where it was planned: go back there (the way just flown is free).
          emit("gvi_plan_partial", ids_[c] + ": no better from the centre; back to the first plan's start");
          if (!fly_to_point(here, config_.transit_timeout_s, "back to the GVI plan's start")) {
            if (battery_preempted_) return mission::Event::kBatteryReserve;
          }
          plan = planner->plan(h_.map(), *gvi_rays_, vc, prior, h_.pose().position);
        }
      } else if (battery_preempted_) {
        return mission::Event::kBatteryReserve;
      } else {
        plan = planner->plan(h_.map(), *gvi_rays_, vc, prior, h_.pose().position);  // from wherever it stopped
      }
      if (h_.collisions() > 0) return mission::Event::kInspectionFailed;
    }
    if (!plan.ok()) {
      emit("gvi_plan_failed", ids_[c] + ": " + plan.error().message);
      if (!any) return mission::Event::kInspectionFailed;
      break;
    }
    const mission::GviStats& s = plan->stats;
    emit("gvi_plan",
         fmt("%s pass %u: %u viewpoints, %u selected, %.1f m, covers %u of %u coverable voxels", ids_[c].c_str(),
             pass + 1, s.viewpoints, s.selected, s.path_m, s.covered_voxels, s.coverable_voxels),
         fmt("\"compartment\":\"%s\",\"pass\":%u,\"viewpoints\":%u,\"unreachable\":%d,\"selected\":%u,"
             "\"path_m\":%.2f,\"covered_voxels\":%u,\"coverable_voxels\":%u",
             ids_[c].c_str(), pass + 1, s.viewpoints, s.extension.viewpoints_unreachable, s.selected, s.path_m,
             s.covered_voxels, s.coverable_voxels));
    if (plan->path.size() < 2 || (residual && s.covered_voxels < config_.gvi_min_residual_voxels)) break;
    if (pass == 0 && defer_inspection(c, plan.value())) return mission::Event::kBatteryReserve;
    // Only a residual after a plan flown whole is optional; one the path guard left (part of the plan unflown) is
    // flown as before, and a battery cut sends the compartment back to the next sortie.
    if (pass > 0 && previous_whole && skip_residual(c, pass, plan.value())) break;
    any = true;
    const GviFlight f = fly_gvi(c, pass, plan->path, plan->order.flight_model_s, s.reference_flight_s);
    // A compartment's whole plan, flown whole, is what gvi_defer_before_leaving scales (not a residual, which
    // covers part of the surface, nor a plan that could reach only part of it).
    if (!residual && !partial && f.whole() && s.reference_flight_s > 0.0) {
      const double per_m2 = s.reference_flight_s / box_surface_m2(prior);
      if (!(per_m2 >= min_predicted_s_per_m2_)) min_predicted_s_per_m2_ = per_m2;  // also the first (NaN)
    }
    const bool flown = f.flown;
    previous_whole = f.whole();
    if (f.guard_stop && passes < config_.gvi_passes + 2) ++passes;
    if (!flown) {
      if (battery_preempted_) return mission::Event::kBatteryReserve;
      if (h_.collisions() > 0) break;
    }
  }
  compartment_seconds_[c] += ns_to_seconds(h_.now_ns() - start_ns);
  emit("inspected", fmt("%s in %.1f s", ids_[c].c_str(), ns_to_seconds(h_.now_ns() - start_ns)),
       fmt("\"compartment\":\"%s\",\"seconds\":%.2f", ids_[c].c_str(), ns_to_seconds(h_.now_ns() - start_ns)));
  ++inspected_this_sortie_;
  return mission::Event::kInspected;
}

MissionRunner::GviFlight MissionRunner::fly_gvi(std::size_t c, std::uint32_t pass, const mission::Path& path,
                                                double model_s, double reference_s) {
  // Corner arcs for this flight only; every other flight keeps the sharp corners its planner checked.
  const mission::GuidanceConfig sharp = h_.guidance();
  const mission::GuidanceConfig arcs = gvi_guidance(sharp, config_);
  if (Status g = h_.set_guidance(arcs); !g.ok())
    emit("guidance_config_refused", "GVI corner arcs: " + g.error().message);
  const std::uint32_t guard_stops = path_guard_stops_;
  const TimeNs start_ns = h_.now_ns();
  ++gvi_flights_[c];
  GviFlight f;
  f.flown = fly_route(path, config_.gvi_flight_timeout_s, "GVI path", Heading::kAsPlanned);
  (void)h_.set_guidance(sharp);  // the config it had: valid
  f.guard_stop = path_guard_stops_ != guard_stops;
  const double flown_s = ns_to_seconds(h_.now_ns() - start_ns);
  // The battery cut it (no contact, no guard stop): the rest of the path, from the start of the leg it was on (at
  // least its last segment; resume_gvi makes its own rest of a one-waypoint stretch).
  f.cut = !f.flown && battery_preempted_ && !f.guard_stop && h_.collisions() == 0;
  if (f.cut && config_.gvi_resume_cut_flights && last_route_target_ < path.size()) {
    f.rest_from = last_route_target_ > 0 ? last_route_target_ - 1 : 0;
    if (path.size() >= 2) f.rest_from = std::min(f.rest_from, path.size() - 2);
    gvi_remainders_[c].assign(path.begin() + static_cast<std::ptrdiff_t>(f.rest_from), path.end());
  }
  const bool predicted = reference_s > 0.0;  // false for NaN: no prediction
  ++gvi_tally_.flown;
  if (f.whole()) ++gvi_tally_.whole;
  if (f.cut) ++gvi_tally_.cut;
  if (f.whole() && predicted) {
    ++gvi_tally_.predicted;
    const double over_s = flown_s - reference_s;
    gvi_tally_.max_over_prediction_s =
        std::isnan(gvi_tally_.max_over_prediction_s) ? over_s : std::max(gvi_tally_.max_over_prediction_s, over_s);
  }
  const char* how = f.whole() ? "flown whole" : (f.cut ? "cut by the battery" : "not flown whole");
  std::string detail = fmt("%s pass %u: %s in %.1f s", ids_[c].c_str(), pass + 1, how, flown_s);
  if (std::isfinite(model_s)) detail += fmt(", modelled %.1f s", model_s);
  if (predicted) detail += fmt(", guidance's own %.1f s", reference_s);
  if (!gvi_remainders_[c].empty()) {
    detail += fmt("; the next sortie resumes it at waypoint %zu of %zu", f.rest_from, path.size());
  }
  std::string json =
      fmt("\"compartment\":\"%s\",\"pass\":%u,\"whole\":%s,\"cut\":%s,\"flown_s\":%.2f,"
          "\"waypoints\":%zu",
          ids_[c].c_str(), pass + 1, f.whole() ? "true" : "false", f.cut ? "true" : "false", flown_s, path.size());
  if (std::isfinite(model_s)) json += fmt(",\"model_s\":%.2f", model_s);
  if (predicted) json += fmt(",\"reference_s\":%.2f", reference_s);
  if (!gvi_remainders_[c].empty()) json += fmt(",\"resume_from\":%zu", f.rest_from);
  emit("gvi_flown", detail, json);
  return f;
}

// The longest hop from where fly_to_point ended to a resumed stretch's first waypoint that is checked for the bare
// body (the planner's box may touch where the robot stopped within its tracking error).
constexpr double kResumeHopM = 0.15;

bool MissionRunner::resume_gvi(std::size_t c, mission::Path rest, GviFlight& flight) {
  const map::RobotBox& box = config_.gvi.robot;  // the box the plan was checked with
  const auto refuse = [&](const std::string& why) {
    emit("gvi_resume_refused", ids_[c] + ": " + why + "; a residual plan instead",
         fmt("\"compartment\":\"%s\",\"why\":\"%s\"", ids_[c].c_str(), why.c_str()));
    return false;
  };
  if (rest.size() < 2) return refuse("nothing left of it");
  // The map has grown since the plan (the rest of that flight, the way home, this sortie): a segment no longer
  // free for the planner's box is flown round on the global graph (fly_to_point, at a held heading), the free
  // stretches between as planned. Every viewpoint is a stretch's end or inside one, so none is lost to it.
  // A waypoint between two blocked segments is a stretch of its own: reached on the graph, then its heading.
  std::vector<std::array<std::size_t, 2>> stretches;  // [first, last] waypoint of each
  std::size_t first = 0;
  std::size_t blocked = 0;
  for (std::size_t i = 0; i + 1 < rest.size(); ++i) {
    if (map::segment_collision(h_.map(), rest[i].position_enu_m, rest[i + 1].position_enu_m, box) ==
        map::CollisionStatus::kFree) {
      continue;
    }
    ++blocked;
    stretches.push_back({first, i});
    first = i + 1;
  }
  stretches.push_back({first, rest.size() - 1});
  if (blocked == rest.size() - 1) {
    return refuse(fmt("none of its %zu segments is free on the map now", rest.size() - 1));
  }
  ++gvi_tally_.resumed;
  emit("gvi_resumed",
       fmt("%s: the GVI flight the battery cut, resumed: %zu waypoints, %.1f m, in %zu stretch(es) (%zu segment(s) "
           "no longer free, flown round)",
           ids_[c].c_str(), rest.size(), mission::path_length_m(rest), stretches.size(), blocked),
       fmt("\"compartment\":\"%s\",\"waypoints\":%zu,\"path_m\":%.2f,\"stretches\":%zu,\"blocked\":%zu",
           ids_[c].c_str(), rest.size(), mission::path_length_m(rest), stretches.size(), blocked));
  flight = GviFlight{};
  flight.flown = true;
  bool any = false;
  std::vector<std::array<std::size_t, 2>> unflown;  // stretches not reached or not finished, in order
  // What is left when the battery stops this sortie: the stretches not flown, then the rest from `from` (at least
  // one segment). The joins between them are checked like any other segment when it is resumed.
  const auto keep_from = [&](std::size_t from) {
    mission::Path left;
    for (const auto& u : unflown) {
      left.insert(left.end(), rest.begin() + static_cast<std::ptrdiff_t>(u[0]),
                  rest.begin() + static_cast<std::ptrdiff_t>(u[1]) + 1);
    }
    if (left.empty() && rest.size() - from < 2 && from > 0) --from;
    left.insert(left.end(), rest.begin() + static_cast<std::ptrdiff_t>(from), rest.end());
    // Nothing of it flown (cut before its first leg was done): planned afresh as a residual next time, not
    // resumed the same way again.
    if (left.size() < 2 || left.size() >= rest.size()) left.clear();
    gvi_remainders_[c] = std::move(left);
  };
  for (std::size_t k = 0; k < stretches.size(); ++k) {
    const auto [from, to] = stretches[k];
    const Eigen::Vector3d start = rest[from].position_enu_m;
    if (!fly_to_point(start, config_.transit_timeout_s, "to where the cut GVI flight resumes")) {
      if (battery_preempted_) {
        keep_from(from);  // the next sortie
        flight.flown = false;
        return any;
      }
      if (h_.collisions() > 0) {
        flight.flown = false;
        return any;
      }
      flight.skipped = true;  // its viewpoints are left to one more pass
      unflown.push_back(stretches[k]);
      continue;
    }
    // fly_to_point may end beside the point (the nearest free one of a small box round it, or within its
    // tracking error where the planner's box, at half the margin, is touching): guidance flies from there to the
    // stretch's first waypoint straight. A hop of a few centimetres is checked for the bare body at any heading.
    const Eigen::Vector3d here = h_.pose().position;
    map::RobotBox bare = h_.robot_box();
    bare.margin_m = 0.0;
    const bool lead_free =
        map::segment_collision(h_.map(), here, start, box) == map::CollisionStatus::kFree ||
        ((here - start).norm() <= kResumeHopM &&
         map::segment_collision(h_.map(), here, start, map::any_heading(bare)) == map::CollisionStatus::kFree);
    if (!lead_free) {
      flight.skipped = true;
      unflown.push_back(stretches[k]);
      continue;
    }
    mission::Path stretch(rest.begin() + static_cast<std::ptrdiff_t>(from),
                          rest.begin() + static_cast<std::ptrdiff_t>(to) + 1);
    // The robot got here on the graph at a held axis heading, not the heading the plan has at this waypoint (the
    // viewpoint before's): it stops here and turns to it, so the next leg turns the camera as planned.
    stretch.front().stop = true;
    const GviFlight f =
        fly_gvi(c, 0, stretch, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN());
    any = true;
    flight.guard_stop = flight.guard_stop || f.guard_stop;
    if (f.cut) {
      keep_from(from + f.rest_from);  // the stretch's rest and the later stretches
      flight.flown = false;
      flight.cut = true;
      return true;
    }
    if (!f.flown) {
      if (h_.collisions() > 0) {
        flight.flown = false;
        return true;
      }
      // A timeout or a guard stop on the way: the stretch's viewpoints are left to one more pass; the later
      // stretches are still flown.
      flight.skipped = true;
      unflown.push_back(stretches[k]);
    }
  }
  if (!any) return refuse("no free stretch of it could be joined from where the robot got to");
  return true;
}

mission::Event MissionRunner::transit() {
  const std::size_t target = static_cast<std::size_t>(modes_.target_compartment());
  if (battery_low()) return mission::Event::kBatteryReserve;
  if (defer_before_leaving(target, false)) return mission::Event::kBatteryReserve;
  if (target == physical_) return mission::Event::kArrived;  // a new sortie resuming where it is
  if (passage_route(physical_, target).size() >= 2) {        // known passages all the way (an earlier sortie)
    if (fly_to_compartment(target)) return mission::Event::kArrived;
    return battery_preempted_ ? mission::Event::kBatteryReserve : mission::Event::kNoPath;
  }
  const map::Aabb inner = priors_[target].inflated(-0.4);
  mission::Path route;
  if (global_->plan_to_box(h_.map(), h_.pose().position, inner, max_height_m_) == mission::RouteStatus::kOk &&
      wide_route(global_->route())) {
    route = global_->route();
  } else if (route_through_window(physical_, target, route)) {
    announce_window(physical_, target);
  } else {
    return mission::Event::kNoPath;
  }
  if (!fly_route(route, config_.transit_timeout_s, "transit", Heading::kAxisHeld)) {
    return battery_preempted_ ? mission::Event::kBatteryReserve : mission::Event::kNoPath;
  }
  return arrived_through_open_space(physical_, target);
}

mission::Event MissionRunner::arrived_through_open_space(std::size_t from, std::size_t to) {
  // The way back is the same open space: kept as a passage without a through path.
  Passage open;
  open.from = from;
  open.to = to;
  open.open = true;
  passages_.push_back(std::move(open));
  physical_ = to;
  return mission::Event::kArrived;
}

mission::Event MissionRunner::approach_manhole() {
  const std::size_t target = static_cast<std::size_t>(modes_.target_compartment());
  chosen_opening_.reset();
  if (battery_low()) return mission::Event::kBatteryReserve;
  if (defer_before_leaving(target, true)) return mission::Event::kBatteryReserve;
  // A passage into the target may be known from an earlier sortie (the cheapest, if several).
  // (An index: passages_ may grow while the robot looks for a new one.)
  std::optional<std::size_t> known;
  double known_m = kInf;
  for (std::size_t k = 0; k < passages_.size(); ++k) {
    const Passage& p = passages_[k];
    if (p.to != target || p.open) continue;
    const double cost =
        passage_route_cost_m(physical_, p.from) + (centre(priors_[target]) - centre(priors_[p.from])).norm();
    if (cost < known_m) {
      known_m = cost;
      known = k;
    }
  }
  const auto known_from = [&]() { return passages_[*known].from; };
  const auto take_known = [&]() {
    if (!fly_to_compartment(known_from())) return mission::Event::kNoPath;
    chosen_opening_ = passages_[*known].opening;
    return mission::Event::kManholeConfirmed;
  };
  // A new manhole from the nearest visited compartment that shares a wall with the target: the robot's own, or
  // one reached through known passages. Against a known passage it must save more than finding it costs (a
  // known passage at the far end of the tank's passage tree is often many hops from a neighbour of the target).
  std::size_t from = physical_;
  double new_m = kInf;
  for (std::size_t v = 0; v < priors_.size(); ++v) {
    const bool visited = v == physical_ || (modes_.state(v) != mission::CompartmentState::kUnvisited &&
                                            modes_.state(v) != mission::CompartmentState::kUnreachable);
    if (!visited || !adjacent(v, target) || wall_mark(v, target) != 0) continue;
    const double cost = passage_route_cost_m(physical_, v) + (centre(priors_[target]) - centre(priors_[v])).norm();
    if (cost < new_m) {
      new_m = cost;
      from = v;
    }
  }
  if (known && !(new_m + config_.new_manhole_cost_m < known_m)) return take_known();
  if (!std::isfinite(new_m)) {
    emit("manhole_no_wall",
         fmt("%s: no visited compartment shares a wall with it by the blueprint that has not been looked at",
             ids_[target].c_str()),
         fmt("\"to\":\"%s\"", ids_[target].c_str()));
    return mission::Event::kNoPath;
  }
  if (known) {
    emit("manhole_shortcut",
         fmt("%s: a new manhole from %s (%.1f m) instead of the known passage from %s (%.1f m)", ids_[target].c_str(),
             ids_[from].c_str(), new_m, ids_[known_from()].c_str(), known_m),
         fmt("\"to\":\"%s\",\"from\":\"%s\",\"new_m\":%.2f,\"known_from\":\"%s\",\"known_m\":%.2f",
             ids_[target].c_str(), ids_[from].c_str(), new_m, ids_[known_from()].c_str(), known_m));
  }
  if (from != physical_ && !fly_to_compartment(from)) {
    if (known && !battery_preempted_) return take_known();
    return mission::Event::kNoPath;
  }
  const map::Aabb& a = priors_[from];
  const map::Aabb& b = priors_[target];
  const ExpectedWall wall = expected_wall(a, b);
  hint_ = {to_prior(a), to_prior(b)};
  tracker_->clear();
  detect_stats_ = {};
  window_failure_ = "not tried (no viewing point reached)";
  const int i = wall.axis;
  const int j = 1 - i;
  const double lateral_mid = 0.5 * (wall.lateral_min_m + wall.lateral_max_m);
  const double lateral_half = std::max(0.0, 0.5 * (wall.lateral_max_m - wall.lateral_min_m) - 0.6);
  const double z = std::min({a.min_m.z() + config_.view_height_m, max_height_m_ - 0.2, a.max_m.z() - 0.5});
  double along = wall.coordinate_m - wall.direction * config_.view_distance_m;
  along = std::clamp(along, a.min_m[i] + 0.5, a.max_m[i] - 0.5);
  const double yaw = i == 0 ? (wall.direction > 0 ? 0.0 : std::numbers::pi)
                            : (wall.direction > 0 ? 0.5 * std::numbers::pi : -0.5 * std::numbers::pi);
  const double offsets[] = {0.0, 1.0, -1.0, 2.0, -2.0};
  for (std::uint32_t k = 0; k < config_.view_points && k < std::size(offsets); ++k) {
    Eigen::Vector3d view;
    view[i] = along;
    view[j] = lateral_mid + std::clamp(offsets[k], -lateral_half, lateral_half);
    view.z() = z;
    if (k > 0 && std::abs(offsets[k]) > lateral_half + 1e-9 && std::abs(offsets[k - 1]) >= lateral_half) continue;
    if (!fly_to_point(view, config_.transit_timeout_s, "manhole viewing point")) {
      if (battery_preempted_) return mission::Event::kBatteryReserve;
      continue;
    }
    h_.fly(single_stop(h_.pose().position, yaw, 0.5), seconds_to_ns(5.0));
    detecting_ = true;
    const TimeNs until = h_.now_ns() + seconds_to_ns(config_.detect_seconds);
    while (h_.now_ns() < until) {
      h_.hover(kNsPerS / 5);
      const auto chosen = mission::choose_manhole(tracker_->tracks(), centre(b), config_.traversal.robot);
      if (chosen) {
        chosen_opening_ = tracker_->tracks()[*chosen].estimate;
        break;
      }
    }
    detecting_ = false;
    if (chosen_opening_) {
      const mission::OpeningCandidate& o = *chosen_opening_;
      emit("manhole_confirmed",
           fmt("%s -> %s: %.2f x %.2f m at (%.2f, %.2f, %.2f)", ids_[from].c_str(), ids_[target].c_str(), o.width_m,
               o.height_m, o.centre_enu.x(), o.centre_enu.y(), o.centre_enu.z()),
           fmt("\"from\":\"%s\",\"to\":\"%s\",\"width_m\":%.3f,\"height_m\":%.3f,\"centre\":[%.3f,%.3f,%.3f],"
               "\"normal\":[%.3f,%.3f,%.3f],\"tracks\":%zu",
               ids_[from].c_str(), ids_[target].c_str(), o.width_m, o.height_m, o.centre_enu.x(), o.centre_enu.y(),
               o.centre_enu.z(), o.normal_enu.x(), o.normal_enu.y(), o.normal_enu.z(), tracker_->tracks().size()));
      return mission::Event::kManholeConfirmed;
    }
    // No manhole (the detector wants a closed rim of a manhole's size), but the wall may have a large opening:
    // from the viewing point its free window is in plain view, and the route to it is short.
    if (mission::Path route; route_through_window(from, target, route)) {
      announce_window(from, target);
      if (!fly_route(route, config_.transit_timeout_s, "through a large opening", Heading::kAxisHeld)) {
        return battery_preempted_ ? mission::Event::kBatteryReserve : mission::Event::kNoPath;
      }
      return arrived_through_open_space(from, target);
    }
  }
  if (known && !battery_preempted_) {
    emit("manhole_shortcut_failed",
         fmt("%s -> %s: no manhole confirmed; the known passage from %s instead", ids_[from].c_str(),
             ids_[target].c_str(), ids_[known_from()].c_str()),
         fmt("\"from\":\"%s\",\"to\":\"%s\",\"known_from\":\"%s\"", ids_[from].c_str(), ids_[target].c_str(),
             ids_[known_from()].c_str()));
    return take_known();
  }
  wall_mark(from, target) = 1;
  const DetectStats& d = detect_stats_;
  emit("manhole_not_confirmed",
       fmt("%s -> %s: no opening the robot fits through was confirmed (%zu tracks; %llu scans: %llu without the "
           "wall, %llu candidates, rejected %llu small, %llu not closed, %llu size, %llu blocked)",
           ids_[from].c_str(), ids_[target].c_str(), tracker_->tracks().size(), d.scans, d.no_wall, d.candidates,
           d.rejected_small, d.rejected_not_closed, d.rejected_size, d.rejected_blocked) +
           "; a large opening's window: " + window_failure_,
       fmt("\"from\":\"%s\",\"to\":\"%s\",\"tracks\":%zu,\"scans\":%llu,\"no_wall\":%llu,\"candidates\":%llu,"
           "\"window\":\"%s\"",
           ids_[from].c_str(), ids_[target].c_str(), tracker_->tracks().size(), d.scans, d.no_wall, d.candidates,
           window_failure_.c_str()));
  return mission::Event::kManholeNotConfirmed;
}

mission::Event MissionRunner::traverse_manhole() {
  const std::size_t target = static_cast<std::size_t>(modes_.target_compartment());
  if (!chosen_opening_) return mission::Event::kTraversalAborted;
  const std::size_t from = physical_;
  // A known passage is flown as it was the first time.
  for (const Passage& p : passages_) {
    if (p.to == target && p.from == physical_ && !p.open) {
      if (!fly_passage(p, false)) return mission::Event::kTraversalAborted;
      return mission::Event::kTraversed;
    }
  }
  Passage passage;
  double max_tracking_error_m = 0.0;
  const mission::Event e =
      traverse_detected(*chosen_opening_, from, target, passage.through, passage.opening, max_tracking_error_m);
  if (e != mission::Event::kTraversed) return e;
  passage.from = from;
  passage.to = target;
  passages_.push_back(std::move(passage));
  emit("manhole_traversed",
       fmt("%s -> %s, max tracking error %.3f m, in the wall's zone up to %.3f m off the axis across and %.3f m up",
           ids_[from].c_str(), ids_[target].c_str(), max_tracking_error_m, through_offset_m_[0], through_offset_m_[1]),
       fmt("\"from\":\"%s\",\"to\":\"%s\",\"max_tracking_error_m\":%.4f,\"max_lateral_m\":%.4f,\"max_vertical_m\":%.4f",
           ids_[from].c_str(), ids_[target].c_str(), max_tracking_error_m, through_offset_m_[0], through_offset_m_[1]));
  return mission::Event::kTraversed;
}

sitl::FlightResult MissionRunner::fly_through(std::span<const mission::Waypoint> path, TimeNs timeout_ns,
                                              const sitl::FlightMonitor& monitor) {
  const mission::GuidanceConfig own = h_.guidance();
  mission::GuidanceConfig precise = own;
  precise.cross_track_gain_per_s = config_.traverse_cross_track_gain_per_s;
  if (Status g = h_.set_guidance(precise); !g.ok()) {
    emit("guidance_config_refused", "manhole cross-track gain: " + g.error().message);
  }
  const sitl::FlightResult r = h_.fly(path, timeout_ns, monitor);
  (void)h_.set_guidance(own);  // the config it had: valid
  return r;
}

mission::Event MissionRunner::traverse_detected(const mission::OpeningCandidate& opening, std::size_t from,
                                                std::size_t target, std::vector<mission::TraversalWaypoint>& through,
                                                mission::OpeningCandidate& opening_out, double& max_tracking_error_m) {
  mission::ManholeTraversal& t = *traversal_;
  t.begin(opening, h_.now_ns());
  auto aborted = [&](const char* what) {
    ++traversal_aborts_;
    emit("traversal_aborted",
         fmt("%s -> %s: %s (%s)", ids_[from].c_str(), ids_[target].c_str(), what, mission::to_string(t.abort_reason())),
         fmt("\"from\":\"%s\",\"to\":\"%s\",\"phase\":\"%s\",\"reason\":\"%s\",\"lateral_m\":%.3f,\"vertical_m\":%.3f",
             ids_[from].c_str(), ids_[target].c_str(), what, mission::to_string(t.abort_reason()),
             t.last_error().lateral_m, t.last_error().vertical_m));
    const auto back = t.back_out_path();
    if (!back.empty()) fly_through(to_path(back), seconds_to_ns(config_.traverse_timeout_s));
    return mission::Event::kTraversalAborted;
  };
  if (t.phase() == mission::TraversalPhase::kAborted) return aborted("begin");
  fit_traversal_axis(t.opening(), from, target);
  if (t.phase() == mission::TraversalPhase::kAborted) return aborted("axis fit");
  // Approach point, facing the opening.
  const Pose approach = t.approach_pose();
  if (!fly_to_point(approach.position, config_.transit_timeout_s, "manhole approach point")) {
    return mission::Event::kTraversalAborted;
  }
  const double yaw = approach.yaw_rad();
  h_.fly(single_stop(approach.position, yaw, 0.3), seconds_to_ns(5.0));
  // Re-confirm from the approach point (a closer view refines the opening and the through path).
  hint_ = {to_prior(priors_[from]), to_prior(priors_[target])};
  detecting_ = true;
  tracker_->clear();
  const TimeNs reconfirm_until = h_.now_ns() + seconds_to_ns(config_.traversal.reconfirm_timeout_s + 1.0);
  while (h_.now_ns() < reconfirm_until) {
    const mission::TraversalPhase phase = t.update(h_.now_ns(), h_.pose());
    if (phase != mission::TraversalPhase::kApproach && phase != mission::TraversalPhase::kReconfirm) break;
    h_.hover(kNsPerS / 10);
  }
  detecting_ = false;
  if (t.phase() != mission::TraversalPhase::kAlign) return aborted("reconfirm");
  // The refined axis, and the map as seen from the approach point (through the opening, too).
  fit_traversal_axis(t.opening(), from, target);
  if (t.phase() != mission::TraversalPhase::kAlign) return aborted("axis fit");
  // Align on the refined axis.
  const Pose refined = t.approach_pose();
  h_.fly(single_stop(refined.position, refined.yaw_rad(), 0.2), seconds_to_ns(config_.traversal.align_timeout_s));
  const TimeNs align_until = h_.now_ns() + seconds_to_ns(config_.traversal.align_timeout_s);
  while (h_.now_ns() < align_until && t.update(h_.now_ns(), h_.pose()) == mission::TraversalPhase::kAlign) {
    h_.hover(kNsPerS / 10);
  }
  if (t.phase() != mission::TraversalPhase::kThrough) return aborted("align");
  // Through, with the clearance budget checked on every guidance tick.
  through.assign(t.through_path().begin(), t.through_path().end());
  through_offset_m_ = {0.0, 0.0};
  const sitl::FlightMonitor monitor = [&](TimeNs now, const Pose& pose) {
    const mission::TraversalPhase phase = t.update(now, pose);
    if (mission::in_wall_zone(t.last_error(), config_.traversal)) {
      through_offset_m_[0] = std::max(through_offset_m_[0], std::abs(t.last_error().lateral_m));
      through_offset_m_[1] = std::max(through_offset_m_[1], std::abs(t.last_error().vertical_m));
    }
    return phase == mission::TraversalPhase::kThrough || phase == mission::TraversalPhase::kDone;
  };
  const sitl::FlightResult r = fly_through(to_path(through), seconds_to_ns(config_.traverse_timeout_s), monitor);
  if (r.outcome == sitl::FlightOutcome::kCollision) {
    emit("collision", fmt("in the manhole %s -> %s", ids_[from].c_str(), ids_[target].c_str()));
    return mission::Event::kTraversalAborted;
  }
  t.update(h_.now_ns(), h_.pose());
  if (t.phase() != mission::TraversalPhase::kDone) return aborted("through");
  opening_out = t.opening();
  max_tracking_error_m = r.max_tracking_error_m;
  physical_ = target;
  global_->add_position(h_.map(), h_.pose().position);
  return mission::Event::kTraversed;
}

void MissionRunner::fit_traversal_axis(const mission::OpeningCandidate& opening, std::size_t from, std::size_t to) {
  if (!config_.traversal_fit_axis) return;
  // The legs with the bare box: beside a manhole stands what the wall carries (a longitudinal's end 0.1 m off a
  // 0.5 m manhole's rim, 0.2 m deep), which the robot box's margin reaches on a 0.1 m map though the body passes it
  // (in the opening the clearance budget is the rule). The stops with the turning box and its margin.
  const map::RobotBox bare{h_.robot_box().size_m, 0.0};
  const map::RobotBox turning = map::turning_box(h_.robot_box());
  const map::VoxelMap& m = h_.map();
  const mission::AxisDistances d = mission::fit_axis_distances(
      opening, config_.traversal,
      [&](const Eigen::Vector3d& p) { return map::box_collision(m, p, turning) != map::CollisionStatus::kOccupied; },
      [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return map::segment_collision(m, a, b, bare) != map::CollisionStatus::kOccupied;
      },
      // The wall plate's voxels: the plate (≤ 50 mm in a tank, under half a 0.05 m voxel each side of its
      // plane at half its thickness) and the voxel it lies in.
      bare.half_extents_m().head<2>().maxCoeff() + 1.5 * m.grid().resolution_m());
  mission::ManholeTraversal& t = *traversal_;
  const mission::AxisDistances before = t.axis_distances();
  t.set_axis_distances(d);
  const mission::AxisDistances& set = t.axis_distances();
  // Logged when it changes something: the fit after the re-confirmation mostly repeats the first.
  if (!set.blocked() && set.approach_m == before.approach_m && set.exit_m == before.exit_m) return;
  const char* what = set.approach_blocked && set.exit_blocked ? "no room for the robot on the axis either side"
                     : set.approach_blocked                   ? "no room for the robot on the axis in front"
                     : set.exit_blocked                       ? "no room for the robot on the axis beyond"
                                                              : "structure on the opening's axis";
  emit("traversal_axis_fitted",
       fmt("%s -> %s: %s; approach %.2f m, exit %.2f m in front of and beyond the wall (nominal %.2f / %.2f m)",
           ids_[from].c_str(), ids_[to].c_str(), what, set.approach_m, set.exit_m,
           config_.traversal.approach_distance_m, config_.traversal.exit_distance_m),
       fmt("\"from\":\"%s\",\"to\":\"%s\",\"approach_m\":%.3f,\"exit_m\":%.3f,\"approach_blocked\":%s,"
           "\"exit_blocked\":%s",
           ids_[from].c_str(), ids_[to].c_str(), set.approach_m, set.exit_m, set.approach_blocked ? "true" : "false",
           set.exit_blocked ? "true" : "false"));
}

mission::Event MissionRunner::return_home() {
  const std::optional<std::size_t> home = compartment_containing(home_);
  if (!home) return mission::Event::kNoPath;
  if (!fly_to_compartment(*home)) {
    // The known passages need not chain home (a compartment entered through an opening from one reached on
    // an earlier sortie). With no manhole among them, the global graph, which holds every route flown
    // (windows included) and never a slow manhole traversal, is a way home at cruise speed.
    const bool any_manhole = std::any_of(passages_.begin(), passages_.end(), [](const Passage& p) { return !p.open; });
    if (any_manhole || battery_preempted_) return mission::Event::kNoPath;
  }
  if (!fly_to_point(home_, config_.transit_timeout_s, "home")) return mission::Event::kNoPath;
  return mission::Event::kArrived;
}

mission::Event MissionRunner::land() {
  // Down to land_height_m above the prior floor, but never into what the map holds below the robot
  // (floor longitudinals, brackets): the lowest height whose robot box, with its margin, is still free.
  const Eigen::Vector3d here = h_.pose().position;
  const double lowest = floor_z_m_ + config_.land_height_m;
  double z = here.z();
  for (double next = here.z() - 0.05; next >= lowest; next -= 0.05) {
    if (map::box_collision(h_.map(), Eigen::Vector3d(here.x(), here.y(), next), h_.robot_box()) !=
        map::CollisionStatus::kFree) {
      break;
    }
    z = next;
  }
  const TimeNs arrived_ns = h_.now_ns();
  const Eigen::Vector3d ground(here.x(), here.y(), z);
  h_.fly(single_stop(ground, h_.pose().yaw_rad(), 0.3), seconds_to_ns(30.0));
  h_.hover(kNsPerS);
  // What the battery checks kept in hand: the pack left, and how the way home compared with its estimate. Only a
  // landing at home (as the report's returned_home judges it) counts; a fault or no way home lands where it is.
  const sim::BatteryModel& battery = h_.simulator().battery();
  const double left = battery.remaining_fraction();
  const double above_reserve_s = (left - battery.spec().reserve_fraction) * battery.hover_endurance_s();
  const double from_home_m = distance_from_home_m();
  const bool at_home = from_home_m <= kHomeRadiusM;
  if (at_home) min_landing_fraction_ = std::isnan(min_landing_fraction_) ? left : std::min(min_landing_fraction_, left);
  std::string detail =
      fmt("%sbattery %.1f %% (%.0f s of hover above the reserve)",
          at_home ? "" : fmt("not at home (%.1f m from it): ", from_home_m).c_str(), 100.0 * left, above_reserve_s);
  std::string json = fmt("\"at_home\":%s,\"remaining_fraction\":%.4f,\"above_reserve_s\":%.1f",
                         at_home ? "true" : "false", left, above_reserve_s);
  if (at_home && std::isfinite(homing_estimate_s_)) {
    const double flown_s = ns_to_seconds(arrived_ns - homing_estimate_ns_);
    const double overrun_s = flown_s - homing_estimate_s_;
    homing_max_overrun_s_ = std::isnan(homing_max_overrun_s_) ? overrun_s : std::max(homing_max_overrun_s_, overrun_s);
    ++homing_flights_measured_;
    detail += fmt("; home in %.1f s, estimated %.1f s when the battery turned it home", flown_s, homing_estimate_s_);
    json += fmt(",\"time_home_flown_s\":%.1f,\"time_home_estimated_s\":%.1f", flown_s, homing_estimate_s_);
  }
  homing_estimate_s_ = std::numeric_limits<double>::quiet_NaN();
  emit("landed", detail, json);
  return mission::Event::kLanded;
}

bool MissionRunner::restore(std::span<const mission::CompartmentState> states, std::uint32_t manholes_traversed,
                            std::uint32_t traversal_aborts, std::uint32_t step_clears, std::uint32_t path_guard_stops,
                            std::vector<Passage> passages, std::vector<double> compartment_seconds,
                            std::uint32_t sorties, TimeNs mission_time_ns) {
  if (states.size() != priors_.size() || compartment_seconds.size() != priors_.size()) return false;
  for (const Passage& p : passages) {
    if (p.from >= priors_.size() || p.to >= priors_.size() || (!p.open && p.through.empty())) return false;
  }
  if (!modes_.restore(states, manholes_traversed)) return false;
  traversal_aborts_ = traversal_aborts;
  step_clears_ = step_clears;
  path_guard_stops_ = path_guard_stops;
  passages_ = std::move(passages);
  compartment_seconds_ = std::move(compartment_seconds);
  for (std::size_t c = 0; c < priors_.size(); ++c) looked_inside_[c] = compartment_seconds_[c] > 0.0 ? 1 : 0;
  sortie_ = sorties;
  flight_ns_ = mission_time_ns;
  restored_ = true;
  return true;
}

bool MissionRunner::restore_gvi_progress(std::vector<std::uint32_t> flights, std::vector<mission::Path> remainders,
                                         double predicted_s_per_m2) {
  if (flights.size() != priors_.size() || remainders.size() != priors_.size()) return false;
  if (!std::isnan(predicted_s_per_m2) && !(predicted_s_per_m2 > 0.0 && std::isfinite(predicted_s_per_m2))) {
    return false;
  }
  gvi_flights_ = std::move(flights);
  gvi_remainders_ = std::move(remainders);
  min_predicted_s_per_m2_ = predicted_s_per_m2;
  return true;
}

std::vector<std::array<std::size_t, 2>> MissionRunner::walls_without_manhole() const {
  std::vector<std::array<std::size_t, 2>> out;
  const std::size_t n = priors_.size();
  for (std::size_t k = 0; k < wall_without_manhole_.size(); ++k) {
    if (wall_without_manhole_[k] != 0) out.push_back({k / n, k % n});
  }
  return out;
}

bool MissionRunner::restore_walls_without_manhole(std::span<const std::array<std::size_t, 2>> walls) {
  const std::size_t n = priors_.size();
  for (const auto& w : walls) {
    if (w[0] >= n || w[1] >= n) return false;
  }
  for (const auto& w : walls) wall_mark(w[0], w[1]) = 1;
  return true;
}

std::size_t MissionRunner::progress_score() const {
  // unvisited 0, explored 1, inspected or given up 2; a compartment reopened since keeps its 2 (it was progress:
  // a new neighbour reached), so the score never falls.
  std::size_t n = 2 * reopened_;
  for (std::size_t c = 0; c < priors_.size(); ++c) {
    switch (modes_.state(c)) {
      case mission::CompartmentState::kUnvisited:
        break;
      case mission::CompartmentState::kExplored:
        n += 1;
        break;
      case mission::CompartmentState::kInspected:
      case mission::CompartmentState::kUnreachable:
      case mission::CompartmentState::kInspectionFailed:
        n += 2;
        break;
    }
  }
  return n;
}

TimeNs MissionRunner::mission_time_ns() const { return flight_ns_ + (h_.now_ns() - sortie_start_ns_); }

MissionOutcome MissionRunner::run() {
  MissionOutcome out;
  sortie_start_ns_ = h_.now_ns();
  if (config_.corner_blend_m > 0.0) {
    if (Status g = h_.set_guidance(flight_guidance(h_.guidance(), config_)); !g.ok())
      emit("guidance_config_refused", "corner arcs: " + g.error().message);
  }
  if (restored_) {
    emit("resume",
         fmt("%s: resumed after %u sortie(s), %zu of %zu compartments inspected", h_.scenario().name.c_str(), sortie_,
             modes_.inspected_count(), priors_.size()),
         fmt("\"sorties\":%u,\"inspected\":%zu", sortie_, modes_.inspected_count()));
    // The global graph of this run starts at home; the map already holds the earlier sorties' free space.
    h_.hover(kNsPerS);
    global_->add_position(h_.map(), h_.pose().position);
  }
  emit("start",
       fmt("%s: %zu compartments, start in %s", h_.scenario().name.c_str(), priors_.size(), ids_[physical_].c_str()),
       fmt("\"scenario\":\"%s\",\"compartments\":%zu,\"start\":\"%s\"", h_.scenario().name.c_str(), priors_.size(),
           ids_[physical_].c_str()));
  if (!restored_) {
    h_.hover(kNsPerS);  // first scans: the map around the start
    record_transition(modes_.handle(mission::Event::kStart, h_.now_ns()));
  }
  std::uint32_t ignored_in_a_row = 0;
  std::uint32_t swaps = 0;  // in this run; a resumed run's first sortie is not a swap of its own
  // The compartments' progress when the current sortie began: a sortie that moved none of them on (explored,
  // inspected or given up) would be flown again the same way, so no new sortie follows it.
  std::size_t progress_at_sortie_start = progress_score();
  // A resumed run starts landed, before its first sortie: there is no sortie of this run to judge yet.
  bool sortie_flown = !restored_;
  const std::uint32_t allowed = config_.max_battery_swaps + (restored_ ? 1U : 0U);
  while (!modes_.finished() || (modes_.work_left() && swaps < allowed && !time_limit_hit_ && h_.collisions() == 0)) {
    if (ns_to_seconds(h_.now_ns()) > 1.5 * config_.max_mission_seconds + 600.0) {
      end_reason_ = "stopped: far past the mission's time limit";
      break;
    }
    if (modes_.finished()) {
      // Landed at home with work left: a fresh battery and a new sortie, unless this one achieved nothing.
      if (sortie_flown && progress_score() == progress_at_sortie_start) {
        end_reason_ = fmt("stopped: sortie %u moved no compartment on, another would fly the same way", sortie_);
        break;
      }
      ++swaps;
      ++sortie_;
      inspected_this_sortie_ = 0;
      h_.swap_battery();
      battery_preempted_ = false;
      emit("sortie", fmt("battery swapped, sortie %u", sortie_), fmt("\"sortie\":%u", sortie_));
      h_.fly(single_stop(home_, h_.pose().yaw_rad(), 0.5), seconds_to_ns(20.0));  // take off to the start pose
      h_.hover(kNsPerS);
      physical_ = *compartment_containing(home_);
      record_transition(modes_.begin_sortie(h_.now_ns(), next_query()));
      progress_at_sortie_start = progress_score();  // after begin_sortie's reset of the half-done compartments
      sortie_flown = true;
      continue;
    }
    mission::Event e = mission::Event::kStart;
    switch (modes_.mode()) {
      case mission::Mode::kExplore:
        e = explore();
        break;
      case mission::Mode::kInspect:
        e = inspect();
        break;
      case mission::Mode::kTransit:
        e = transit();
        break;
      case mission::Mode::kManholeApproach:
        e = approach_manhole();
        break;
      case mission::Mode::kManholeTraverse:
        e = traverse_manhole();
        break;
      case mission::Mode::kReturnHome:
        e = return_home();
        break;
      case mission::Mode::kLand:
        e = land();
        break;
      case mission::Mode::kIdle:
      case mission::Mode::kDone:
        break;
    }
    if (h_.collisions() > 0 && modes_.mode() != mission::Mode::kLand && modes_.mode() != mission::Mode::kReturnHome) {
      const sim::CollisionEvent& c = h_.simulator().collisions().front();
      emit("collision",
           fmt("%zu contact(s) with the structure; first: %s at (%.2f, %.2f, %.2f), body at (%.2f, %.2f, %.2f), "
               "%.2f m/s",
               h_.collisions(), sim::label_name(c.label), c.contact_point_m.x(), c.contact_point_m.y(),
               c.contact_point_m.z(), c.robot_position_m.x(), c.robot_position_m.y(), c.robot_position_m.z(),
               c.speed_mps),
           fmt(R"("label":"%s","contact_m":[%.3f,%.3f,%.3f],"body_m":[%.3f,%.3f,%.3f],"speed_mps":%.3f)",
               sim::label_name(c.label), c.contact_point_m.x(), c.contact_point_m.y(), c.contact_point_m.z(),
               c.robot_position_m.x(), c.robot_position_m.y(), c.robot_position_m.z(), c.speed_mps));
      e = mission::Event::kFatalFault;
    }
    const bool needs_next = e == mission::Event::kInspected || e == mission::Event::kInspectionFailed ||
                            e == mission::Event::kManholeNotConfirmed || e == mission::Event::kTraversalAborted ||
                            e == mission::Event::kNoPath;
    const mission::Transition t =
        modes_.handle(e, h_.now_ns(), needs_next ? next_query() : mission::NextCompartmentQuery{});
    record_transition(t);
    if (t.to == mission::Mode::kExplore && t.from != mission::Mode::kExplore && t.compartment >= 0) {
      reopen_neighbours(static_cast<std::size_t>(t.compartment));
    }
    if (checkpoint_hook_ && (e == mission::Event::kInspected || e == mission::Event::kLanded)) checkpoint_hook_();
    ignored_in_a_row = t.reason == mission::Reason::kIgnoredEvent ? ignored_in_a_row + 1 : 0;
    if (ignored_in_a_row >= 3) {
      end_reason_ = fmt("stopped: the mode machine ignored %s three times in %s", mission::to_string(e),
                        mission::to_string(modes_.mode()));
      break;
    }
    if (modes_.mode() == mission::Mode::kDone && distance_from_home_m() > kHomeRadiusM) break;
  }
  out.compartments_total = priors_.size();
  out.compartments_inspected = modes_.inspected_count();
  for (std::size_t c = 0; c < priors_.size(); ++c) {
    out.compartment_states.push_back(modes_.state(c));
    if (modes_.state(c) == mission::CompartmentState::kUnreachable) ++out.compartments_unreachable;
    if (modes_.state(c) == mission::CompartmentState::kInspectionFailed) ++out.compartments_inspection_failed;
  }
  out.compartment_ids = ids_;
  // Distinct manholes found and flown (a known one flown again, e.g. on the way home, is not counted again).
  out.manholes_traversed = static_cast<std::uint32_t>(
      std::count_if(passages_.begin(), passages_.end(), [](const Passage& p) { return !p.open; }));
  out.traversal_aborts = traversal_aborts_;
  out.step_clears = step_clears_;
  out.path_guard_stops = path_guard_stops_;
  out.home_error_m = distance_from_home_m();
  out.returned_home = modes_.finished() && out.home_error_m <= kHomeRadiusM;
  out.sorties = sortie_;
  out.min_landing_battery_fraction = min_landing_fraction_;
  out.homing_flights_measured = homing_flights_measured_;
  out.homing_max_overrun_s = homing_max_overrun_s_;
  out.gvi = gvi_tally_;
  out.mission_time_ns = mission_time_ns();
  out.passages = passages_;
  out.compartment_seconds = compartment_seconds_;
  out.completed = out.returned_home && out.compartments_inspected == priors_.size() && h_.collisions() == 0;
  if (out.completed) {
    out.reason = "completed";
  } else if (!end_reason_.empty()) {
    out.reason = end_reason_;
  } else if (h_.collisions() > 0) {
    out.reason = "collision";
  } else if (!out.returned_home) {
    out.reason = "did not return home";
  } else if (time_limit_hit_) {
    out.reason = "time limit reached with work left";
  } else if (out.compartments_unreachable > 0) {
    out.reason = fmt("%zu compartment(s) unreachable", out.compartments_unreachable);
    if (out.compartments_inspection_failed > 0) {
      out.reason += fmt(", %zu not inspected (no inspection path)", out.compartments_inspection_failed);
    }
  } else if (out.compartments_inspection_failed > 0) {
    out.reason = fmt("%zu compartment(s) not inspected (no inspection path)", out.compartments_inspection_failed);
  } else {
    out.reason = "battery swaps used up with work left";
  }
  progress();
  return out;
}

}  // namespace ballast::autonomy
