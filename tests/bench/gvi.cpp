// ballast-bench gvi — the GVI plan (Algorithm 1, mission/inspect) for one explored compartment (DESIGN §7:
// "GVI plan for one compartment ≤ 1 s"):
//   gvi_plan   the whole plan on a fixed explored compartment (sim18 K1 by default, 0.05 m voxels): the map
//              is built from static simulated OS0-64 scans (the scenario's LiDAR model and noise, seeded) at
//              a fixed set of poses inside the compartment, with no camera coverage yet, so the plan has
//              every surface to cover. The baseline measured in the same run is the nearest-neighbour
//              ordering of the same selection over the same graph distances: nn_path_m, against our
//              open-path TSP order's tour_m (both without shortcutting; path_m is the flown path, with
//              shortcuts). ms is the median of --repeat plans; stage times are of the median run. The mission
//              configuration orders by flight time (turns at the yaw rate, then the tour model's refinement), not
//              length, so its tour is longer than the nearest neighbour's: flight_model_s is the tour model's
//              flying time of our order (mission::tour_flight_time_s), nn_flight_model_s and
//              nn_cost_flight_model_s that of the nearest-neighbour order by length and by the TSP's pair cost.
//
//   `mission_threads` is the mission configuration again with its gains on --threads workers (rt::WorkerPool,
//   default 2): the same plan (checked: same_plan), its time against the one-thread `mission` row.
//
//   build/bin/ballast-bench gvi [--scenario NAME] [--compartment ID] [--resolution M] [--repeat N] [--threads N]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "autonomy/mission_runner.hpp"
#include "bench/bench_registry.hpp"
#include "mission/inspect/gvi_planner.hpp"
#include "mission/inspect/tour_flight.hpp"
#include "mission/map/voxel_map.hpp"
#include "sim/ground_truth.hpp"
#include "sim/lidar.hpp"
#include "sim/scenario.hpp"
#include "sim/simulator.hpp"
#include "unit/map/thread_pool_runner.hpp"

namespace ballast::bench {
namespace {

using Clock = std::chrono::steady_clock;

TimeNs steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
}

std::string num(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

/// The nearest-neighbour open path over `costs`: from node 0 always to the nearest unvisited node (ties: lowest
/// index).
std::vector<mission::tsp::Node> nearest_neighbour_order(const mission::tsp::RealCostMatrix& costs) {
  const std::size_t n = costs.size();
  std::vector<mission::tsp::Node> order;
  if (n == 0) return order;
  std::vector<std::uint8_t> visited(n, 0);
  std::size_t at = 0;
  visited[0] = 1;
  order.push_back(0);
  for (std::size_t step = 1; step < n; ++step) {
    std::size_t best = n;
    for (std::size_t j = 0; j < n; ++j) {
      if (visited[j] == 0 && (best == n || costs(at, j) < costs(at, best))) best = j;
    }
    visited[best] = 1;
    order.push_back(static_cast<mission::tsp::Node>(best));
    at = best;
  }
  return order;
}

double nearest_neighbour_cost(const mission::tsp::RealCostMatrix& costs) {
  return mission::tsp::open_path_cost(costs, nearest_neighbour_order(costs));
}

/// The tour model's flying time (mission::tour_flight_time_s) of `order` over the plan's nodes: node 0 the robot
/// at `start`, node order[k] (k ≥ 1) the k-th visit's waypoint (its position and heading). NaN without a model.
double modelled_flight_s(const mission::GviPlan& plan, const mission::GviConfig& config, const Eigen::Vector3d& start,
                         std::span<const mission::tsp::Node> order) {
  if (!(config.yaw_rate_radps > 0.0) || plan.order.order.size() != plan.visit_waypoints.size() + 1) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const std::size_t k = plan.order.order.size();
  std::vector<Eigen::Vector3d> positions(k, start);
  std::vector<double> yaws(k, std::numeric_limits<double>::quiet_NaN());
  for (std::size_t v = 0; v + 1 < k; ++v) {
    const mission::Waypoint& w = plan.path[plan.visit_waypoints[v]];
    const auto node = static_cast<std::size_t>(plan.order.order[v + 1]);
    positions[node] = w.position_enu_m;
    yaws[node] = w.yaw_rad;
  }
  const mission::TourNodes nodes{positions, yaws, &plan.order.costs_m};
  return mission::tour_flight_time_s(mission::order_flight_model(config), nodes, order);
}

struct Options {
  std::string scenario = "sim18";
  std::string compartment = "K1";
  double resolution_m = 0.05;
  int repeat = 5;
  int threads = 2;
};

int fail(const std::string& message) {
  std::cerr << "gvi bench: " << message << "\n";
  return 1;
}

constexpr const char* kUsage = "--scenario NAME --compartment ID --resolution M --repeat N --threads N";

int run_gvi_bench(const std::vector<std::string>& args) {
  Options o;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has_value = i + 1 < args.size();
    if (a == "--help" || a == "-h") {
      std::cout
          << "ballast-bench gvi [" << kUsage
          << "]\n"
             "  plans GVI (Algorithm 1) on one explored compartment and prints a gvi_plan JSON line: viewpoints,\n"
             "  selected, path_m, ms, and nn_path_m (the nearest-neighbour order of the same selection)\n";
      return 0;
    }
    if (a == "--scenario" && has_value) {
      o.scenario = args[++i];
    } else if (a == "--compartment" && has_value) {
      o.compartment = args[++i];
    } else if (a == "--resolution" && has_value) {
      o.resolution_m = std::stod(args[++i]);
    } else if (a == "--repeat" && has_value) {
      o.repeat = std::max(1, std::stoi(args[++i]));
    } else if (a == "--threads" && has_value) {
      o.threads = std::clamp(std::stoi(args[++i]), 1, 16);
    } else {
      return fail("unknown or incomplete argument '" + a + "' (use " + kUsage + ")");
    }
  }

  // ── the world and the robot's priors ──
  auto scenario = sim::load_scenario(sim::resolve_scenario(o.scenario));
  if (!scenario.ok()) return fail(scenario.error().message);
  sim::SimulatorOptions sim_options;
  sim_options.inspectable = false;
  sim_options.camera = false;
  sim_options.imu = false;
  auto simulator = sim::Simulator::create(*scenario, sim_options);
  if (!simulator.ok()) return fail(simulator.error().message);
  const sim::Simulator& world = **simulator;
  const sim::Blueprint blueprint = scenario->blueprint();
  const auto it = std::find_if(blueprint.compartments.begin(), blueprint.compartments.end(),
                               [&](const sim::BlueprintCompartment& c) { return c.id == o.compartment; });
  if (it == blueprint.compartments.end()) return fail("no compartment '" + o.compartment + "' in " + o.scenario);
  const map::Aabb prior = map::Aabb::from_center_size(it->centre_m, it->size_m);
  const auto truth_index = scenario->find(o.compartment);
  const sim::Aabb interior = scenario->compartments[*truth_index].interior;

  // ── the explored compartment: static OS0-64 scans from a 3 × 3 × 3 set of poses ──
  map::MapConfig map_config;
  map_config.bounds_world = prior;
  map_config.margin_m = 1.0;
  map_config.resolution_m = o.resolution_m;
  map_config.max_range_m = 20.0;
  auto created = map::VoxelMap::create(map_config);
  if (!created.ok()) return fail(created.error().message);
  map::VoxelMap voxel_map = std::move(created).value();
  auto intrinsics = sim::LidarIntrinsics::load(scenario->lidar.metadata);
  if (!intrinsics.ok()) return fail(intrinsics.error().message);
  sim::LidarModel lidar(scenario->lidar, *intrinsics, scenario->seed);
  LidarScan scan;
  lidar.prepare(scan);
  sim::OrientedBox body;
  body.half_size = 0.5 * scenario->vehicle.box_size_m;
  std::size_t scans = 0;
  const auto t_map = Clock::now();
  for (const double fz : {0.3, 0.5, 0.72}) {
    for (const double fy : {0.25, 0.5, 0.75}) {
      for (const double fx : {0.25, 0.5, 0.75}) {
        const Eigen::Vector3d p = interior.min + Eigen::Vector3d(fx, fy, fz).cwiseProduct(interior.size());
        body.centre = p;
        if (world.collision_world().nearest(body, 0.15).distance_m < 0.15) continue;  // inside structure
        const Pose sensor =
            Pose::from_position_yaw(p, 0.3 * static_cast<double>(scans)).compose(lidar.body_to_sensor());
        const TimeNs t0 = static_cast<TimeNs>(scans) * lidar.frame_period_ns();
        for (std::size_t c = 0; c < lidar.columns(); ++c) {
          lidar.cast_column(world.ray_scene(), world.geometry(), sensor, c, t0 + lidar.column_offset_ns(c), scan);
        }
        scan.stamp_ns = t0;
        if (!voxel_map.integrate_scan(scan, sensor).ok()) return fail("a scan was refused");
        ++scans;
      }
    }
  }
  std::cerr << "gvi bench: mapped " << o.scenario << " " << o.compartment << " from " << scans << " scans in "
            << num(std::chrono::duration<double, std::milli>(Clock::now() - t_map).count(), 0) << " ms\n";

  // ── the planner, configured from the scenario ──
  mission::GviConfig config;
  config.delta_min_m = scenario->mission.delta_min_m;
  config.delta_max_m = scenario->mission.delta_max_m;
  config.max_height_m = scenario->mission.max_flight_height_m;
  config.robot.size_m = scenario->vehicle.box_size_m;
  config.body_to_camera = sim::CameraModel(scenario->camera).body_to_camera;
  map::CameraModel camera;
  camera.hfov_rad = scenario->camera.hfov_deg * std::numbers::pi / 180.0;
  camera.vfov_rad = scenario->camera.vfov_deg * std::numbers::pi / 180.0;
  camera.max_range_m = scenario->mission.delta_max_m + 1.0;
  auto rays = map::CameraRays::create(camera);
  if (!rays.ok()) return fail(rays.error().message);
  map::SurfaceFilter vc;
  if (!scenario->mission.inspect_floor) {
    const double floor_z = prior.min_m.z();
    vc.exclude_z_band(floor_z - 10.0, floor_z + 1.5 * o.resolution_m);
  }
  const Eigen::Vector3d start = scenario->mission.start_position_m;
  // Two settings: Algorithm 1 with the paper's choices (GviConfig's defaults) and the mission's
  // (mission::with_mission_settings: more headings, boundary layers, flight-time order).
  mission::GviConfig mission_config = config;
  mission_config.nominal_speed_mps = scenario->mission.nominal_speed_mps;
  mission_config = mission::with_mission_settings(mission_config, o.resolution_m);
  {  // what the mission's GVI flights fly with (MissionRunner::create): the order's refinement models it
    mission::GuidanceConfig base;
    base.nominal_speed_mps = scenario->mission.nominal_speed_mps;
    mission_config.order_guidance = autonomy::gvi_guidance(base, autonomy::MissionConfig{});
  }
  map::CameraModel coarse = camera;
  coarse.pixel_step_px = 12;  // the mission's gain rays (with_mission_settings)
  auto coarse_rays = map::CameraRays::create(coarse);
  if (!coarse_rays.ok()) return fail(coarse_rays.error().message);
  test::ThreadPoolRunner pool(static_cast<std::size_t>(o.threads));
  mission::GviPlan one_thread_plan;
  for (const auto& [config_name, planner_config] : {std::pair<const char*, mission::GviConfig>{"paper", config},
                                                    {"mission", mission_config},
                                                    {"mission_threads", mission_config}}) {
    const bool threaded = std::string(config_name) == "mission_threads";
    const map::CameraRays& plan_rays = std::string(config_name) == "paper" ? *rays : *coarse_rays;
    auto planner = mission::GviPlanner::create(voxel_map.grid(), prior.size_m(), plan_rays.directions_camera().size(),
                                               planner_config);
    if (!planner.ok()) return fail(planner.error().message);
    planner->set_clock(steady_now_ns);
    if (threaded) planner->set_task_runner(&pool);
    std::vector<std::pair<double, mission::GviPlan>> runs;
    for (int r = 0; r < o.repeat; ++r) {
      const auto t0 = Clock::now();
      auto plan = planner->plan(voxel_map, plan_rays, vc, prior, start);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (!plan.ok()) return fail(plan.error().message);
      runs.emplace_back(ms, std::move(plan).value());
    }
    std::sort(runs.begin(), runs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    const auto& [ms, plan] = runs[runs.size() / 2];
    if (std::string(config_name) == "mission") one_thread_plan = plan;
    const bool same_plan = plan.visit_viewpoints == one_thread_plan.visit_viewpoints &&
                           plan.stats.covered_voxels == one_thread_plan.stats.covered_voxels &&
                           plan.stats.path_m == one_thread_plan.stats.path_m;
    const double nn_m = nearest_neighbour_cost(plan.order.costs_m);
    // The orders' modelled flights (the mission configuration orders by flight time, not length): ours, and the
    // nearest neighbour's by length and by the TSP's pair cost.
    const double ours_s = modelled_flight_s(plan, planner_config, start, plan.order.order);
    const double nn_s = modelled_flight_s(plan, planner_config, start, nearest_neighbour_order(plan.order.costs_m));
    const double nn_cost_s =
        modelled_flight_s(plan, planner_config, start, nearest_neighbour_order(plan.order.tsp_costs));
    std::string stages;
    for (std::size_t s = 0; s < plan.stats.stage_ns.size(); ++s) {
      stages += std::string(s ? "," : "") + "\"" + mission::to_string(static_cast<mission::GviStage>(s)) +
                "\":" + num(1e-6 * static_cast<double>(plan.stats.stage_ns[s]), 1);
    }
    std::cout << "{\"bench\":\"gvi_plan\",\"config\":\"" << config_name << "\",\"scenario\":\"" << o.scenario
              << "\",\"compartment\":\"" << o.compartment << "\",\"resolution_m\":" << num(o.resolution_m, 3)
              << ",\"viewpoints\":" << plan.stats.viewpoints << ",\"reachable\":"
              << plan.stats.viewpoints - static_cast<std::uint32_t>(plan.stats.extension.viewpoints_unreachable)
              << ",\"graph_vertices\":" << plan.stats.graph_vertices << ",\"graph_edges\":" << plan.stats.graph_edges
              << ",\"coverable_voxels\":" << plan.stats.coverable_voxels
              << ",\"covered_voxels\":" << plan.stats.covered_voxels << ",\"selected\":" << plan.stats.selected
              << ",\"path_m\":" << num(plan.stats.path_m, 2) << ",\"tour_m\":" << num(plan.order.cost_m, 2)
              << ",\"nn_path_m\":" << num(nn_m, 2) << ",\"nn_over_tour\":" << num(nn_m / plan.order.cost_m, 3)
              << (std::isfinite(ours_s) ? ",\"flight_model_s\":" + num(ours_s, 1) + ",\"nn_flight_model_s\":" +
                                              num(nn_s, 1) + ",\"nn_cost_flight_model_s\":" + num(nn_cost_s, 1)
                                        : std::string())
              << ",\"ms\":" << num(ms, 1) << ",\"threads\":" << (threaded ? o.threads : 1)
              << (threaded ? std::string(",\"same_plan\":") + (same_plan ? "true" : "false") : std::string())
              << ",\"stages_ms\":{" << stages << "}}\n";
  }
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(gvi, "GVI plan of one explored compartment; TSP order vs nearest neighbour", run_gvi_bench);

}  // namespace ballast::bench
