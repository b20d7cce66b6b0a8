#pragma once
// Shared set-up for the VE integration tests: scenarios trimmed for speed, the VE loop on the lockstep harness
// (plan → fly → add to the global graph → repeat), and the ground-truth "observable voxels" of a compartment.
//
// Observable voxels: a reference map on the robot map's lattice into which exact scans (Embree against the true
// triangles, a dense 64 × 512 model of the OS0-64 field of view, no noise) are integrated from every pose of a
// 0.5 m lattice in the compartment where the robot box with its margin is clear of the world and under the height
// cap. A voxel of the compartment interior is observable when that reference knows it: what the LiDAR could see
// from anywhere the planner may put the robot.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iterator>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "mission/explore/global_graph.hpp"
#include "mission/explore/path_ops.hpp"
#include "mission/explore/volumetric_explorer.hpp"
#include "mission/map/voxel_map.hpp"
#include "sim/collision.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"
#include "unit/explore/explore_scene.hpp"  // known_share, polyline_clear_by_sampling

namespace ballast::test::explore {

inline sim::Scenario load_scenario(const std::string& name) {
  auto s = sim::load_scenario(sim::resolve_scenario(name));
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  sim::Scenario scenario = s.value();
  scenario.lidar.columns = 512;  // half the columns: the map stays dense enough at 0.1 m, the test twice as fast
  return scenario;
}

inline sitl::HarnessOptions fast_options() {
  sitl::HarnessOptions o;
  o.map_resolution_m = 0.1;
  o.simulator.inspectable = false;
  o.simulator.camera = false;  // VE does not use the camera
  o.simulator.imu = false;
  return o;
}

/// The gain sensor of the planner: the OS0's ±45° field of view, 12 × 36 rays to 5 m (GBPlanner's aerial gain
/// model is similarly sparse: it casts a subset of beams to a gain range shorter than the sensor's).
inline map::LidarRays gain_rays() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  return map::LidarRays::uniform(-45.0 * kDeg, 45.0 * kDeg, 12, 36, 5.0).value();
}

inline map::Aabb to_map(const sim::Aabb& b) { return {b.min, b.max}; }

/// The blueprint prior of the compartment with this id.
inline map::Aabb prior_of(const sitl::Harness& h, const std::string& id) {
  for (const auto& c : h.blueprint().compartments) {
    if (c.id == id) return map::Aabb::from_center_size(c.centre_m, c.size_m);
  }
  ADD_FAILURE() << "no compartment " << id << " in the blueprint";
  return {};
}

struct ObservableSet {
  std::vector<map::VoxelIndex> voxels;  // of the robot map's lattice
  std::size_t poses = 0;
};

inline ObservableSet observable_voxels(const sitl::Harness& h, const sim::Aabb& interior, double max_height_m,
                                       double margin_m) {
  const sim::Simulator& sim = h.simulator();
  auto ref_or = map::VoxelMap::create(h.map().config());
  EXPECT_TRUE(ref_or.ok());
  map::VoxelMap ref = std::move(ref_or).value();
  const Pose body_to_lidar = h.body_to_lidar();
  const Eigen::Vector3d half = 0.5 * h.scenario().vehicle.box_size_m;
  // Dense OS0-64-like directions: 64 rings over ±45°, 512 columns.
  std::vector<Eigen::Vector3f> dirs;
  for (int ring = 0; ring < 64; ++ring) {
    const double phi = (45.0 - 90.0 * ring / 63.0) * std::numbers::pi / 180.0;
    for (int c = 0; c < 512; ++c) {
      const double theta = 2.0 * std::numbers::pi * c / 512.0;
      dirs.emplace_back(Eigen::Vector3d(std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi))
                            .cast<float>());
    }
  }
  std::vector<Eigen::Vector3f> points(dirs.size());
  ObservableSet out;
  const double step = 0.5;
  for (double z = interior.min.z() + half.z() + margin_m; z <= std::min(interior.max.z(), max_height_m); z += step) {
    for (double y = interior.min.y() + half.y() + margin_m; y <= interior.max.y() - half.y() - margin_m; y += step) {
      for (double x = interior.min.x() + half.x() + margin_m; x <= interior.max.x() - half.x() - margin_m; x += step) {
        sim::OrientedBox box;
        box.centre = {x, y, z};
        box.half_size = half;
        if (sim.collision_world().nearest(box, 2.0 * margin_m).distance_m <= margin_m) continue;
        const Pose sensor = Pose::from_position_yaw(box.centre, 0.0).compose(body_to_lidar);
        const Eigen::Matrix3f r = sensor.orientation.toRotationMatrix().cast<float>();
        const Eigen::Vector3f o = sensor.position.cast<float>();
        for (std::size_t i = 0; i < dirs.size(); ++i) {
          const auto hit = sim.ray_scene().cast(o, r * dirs[i], 20.0f);
          points[i] = hit.hit() ? Eigen::Vector3f(dirs[i] * hit.distance_m)
                                : Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
        }
        ref.integrate_points(points, sensor, 0);
        ++out.poses;
      }
    }
  }
  for (map::VoxelIndex v = 0; v < ref.voxel_count(); ++v) {
    if (ref.occupancy(v) != map::Occupancy::kUnknown && interior.contains(ref.grid().center_of(v))) {
      out.voxels.push_back(v);
    }
  }
  return out;
}

/// VE on the harness: one iteration, then fly its path; repeat until "explored", `max_iterations`, a failed
/// flight, or `sim_budget_ns` of simulated time. Every flown path goes into the global graph.
struct VeLoop {
  sitl::Harness* h = nullptr;
  mission::VolumetricExplorer* explorer = nullptr;
  mission::GlobalGraph* global = nullptr;
  map::Aabb prior;
  double max_height_m = std::numeric_limits<double>::infinity();
  int max_iterations = 60;
  TimeNs sim_budget_ns = 300 * kNsPerS;
  /// Called before each iteration; return false to stop (e.g. the battery trigger).
  std::function<bool()> before_iteration;

  // Results.
  mission::VeStatus last = mission::VeStatus::kInvalidRequest;
  int iterations = 0;
  int no_sample_hovers = 0;
  sitl::FlightOutcome worst_flight = sitl::FlightOutcome::kCompleted;
  double max_tracking_error_m = 0.0;
  double max_waypoint_z_m = -1e9;
  bool every_path_free_when_planned = true;

  void run() {
    Eigen::Vector3d direction = Eigen::Vector3d::Zero();
    const TimeNs start_ns = h->now_ns();
    for (int it = 0; it < max_iterations && h->now_ns() - start_ns < sim_budget_ns; ++it) {
      if (before_iteration && !before_iteration()) break;
      mission::VeRequest request;
      request.robot_pose_world = h->pose();
      request.compartment_world = prior;
      request.max_height_m = max_height_m;
      request.exploration_direction_world = direction;
      request.iteration = static_cast<std::uint64_t>(it);
      last = explorer->iterate(h->map(), request);
      ++iterations;
      if (global->graph().empty()) global->add_position(h->map(), h->pose().position);  // home, once cleared
      if (last == mission::VeStatus::kExplored) break;
      if (last == mission::VeStatus::kNoFeasibleSample && no_sample_hovers < 3) {
        ++no_sample_hovers;
        h->hover(kNsPerS / 2);
        continue;
      }
      if (last != mission::VeStatus::kPath) break;
      const mission::Path& path = explorer->path();
      std::vector<Eigen::Vector3d> poly;
      for (const auto& w : path) {
        poly.push_back(w.position_enu_m);
        max_waypoint_z_m = std::max(max_waypoint_z_m, w.position_enu_m.z());
      }
      // Free for the robot box with its margin, except that out of a start within the margin (tracking error) the
      // first segment is planned, and must be free, for the bare box (volumetric_explorer.hpp step 1).
      map::RobotBox first_robot = explorer->robot();
      if (explorer->stats().start_within_margin) first_robot.margin_m = 0.0;
      const std::vector<Eigen::Vector3d> first(poly.begin(),
                                               poly.begin() + std::min<std::ptrdiff_t>(2, std::ssize(poly)));
      const std::vector<Eigen::Vector3d> rest(poly.begin() + std::min<std::ptrdiff_t>(1, std::ssize(poly)), poly.end());
      const bool free_now = mission::polyline_free(h->map(), first_robot, first) &&
                            (rest.size() < 2 || mission::polyline_free(h->map(), explorer->robot(), rest));
      every_path_free_when_planned = every_path_free_when_planned && free_now;
      const sitl::FlightResult flight = h->fly(path, 30 * kNsPerS);
      max_tracking_error_m = std::max(max_tracking_error_m, flight.max_tracking_error_m);
      if (flight.outcome != sitl::FlightOutcome::kCompleted) {
        worst_flight = flight.outcome;
        break;
      }
      global->add_path(h->map(), path);
      global->add_position(h->map(), h->pose().position);
      direction = poly.back() - poly.front();
    }
  }
};

}  // namespace ballast::test::explore
