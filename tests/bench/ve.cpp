// ballast-bench ve — one VE iteration (mission/explore) on a fixed, half-explored simulated compartment map, against
// named baselines measured in the same run (DESIGN §7: "one VE iteration ≤ 50 ms on one desktop core", GBPlanner's
// reported ≈ 0.65 s):
//   ve_iteration               the default configuration (unique-voxel gain, vertices within 0.5 m share a gain,
//                              robot-box checks on the not-free table)
//   ve_iteration_no_clustering baseline: the same iteration with a gain query at every vertex
//   ve_iteration_map_checks    baseline: the same iteration with every robot-box check by the map's own queries
//                              (map::box_collision / segment_collision; same samples, so the same graph)
//   ve_gain_stage              the gain stage alone on the same graph: ours (unique voxels, clustered) against
//                              GBPlanner-style counting (every unknown ray sample at a voxel step, every vertex), and
//                              how much the raw count over-states the unique one
// The map: sim18's first compartment (4.0 × 3.5 × 3.0 m, web frames, longitudinals, brackets) at 0.05 m voxels,
// after 0.3 s of hover at the scenario's start near a corner (three scans): the near side known, the far side and
// the shadows of the structure unknown. Each time is the median of --repeat iterations (default 25, ≥ 20), each
// iteration with its own sample stream (VeRequest::iteration). Single thread. "ms" is wall time, "cpu_ms" the
// thread's CPU time (the honest figure on a shared machine). Progress on stderr, JSON on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <numbers>
#include <string>
#include <vector>

#include "bench/bench_registry.hpp"
#include "mission/explore/volumetric_explorer.hpp"
#include "mission/map/queries.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"

namespace {

namespace map = ballast::map;
namespace mission = ballast::mission;
using ballast::Pose;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

/// CPU time of the calling thread (ms): on a shared machine the wall time also counts the time other processes hold
/// the core, the thread's CPU time does not.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

std::string num(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

/// GBPlanner's VolumeGain (gbplanner_ros, computeVolumetricGainRayModel): every ray sampled at a fixed step (here
/// one voxel), each unknown sample inside the region counted, the ray stopped at the first occupied sample. The same
/// voxel seen by several rays, or twice by one ray, counts each time.
std::size_t raw_sample_gain(const map::VoxelMap& m, const map::LidarRays& rays, const Pose& sensor,
                            const map::IndexBox& region) {
  const double step = m.grid().resolution_m();
  const auto samples = static_cast<int>(rays.range_m() / step);
  const Eigen::Matrix3d r = sensor.orientation.toRotationMatrix();
  std::size_t count = 0;
  for (const Eigen::Vector3f& d : rays.directions_sensor()) {
    const Eigen::Vector3d dir = r * d.cast<double>();
    for (int k = 1; k <= samples; ++k) {
      map::Index3 i;
      if (!m.grid().index_of(sensor.position + (step * k) * dir, &i)) break;
      const map::Occupancy o = m.occupancy(m.grid().linear(i));
      if (o == map::Occupancy::kOccupied) break;
      if (o == map::Occupancy::kUnknown && region.contains(i)) ++count;
    }
  }
  return count;
}

struct IterationStats {
  double ms = 0.0;
  double cpu_ms = 0.0;
  double vertices = 0.0, edges = 0.0, gain_queries = 0.0, samples = 0.0;
  double rejected_sample_box = 0.0, rejected_near = 0.0, rejected_collision = 0.0, rejected_full = 0.0;
  double best_gain = 0.0;
};

IterationStats time_iterations(mission::VolumetricExplorer& e, map::VoxelMap& m, mission::VeRequest request,
                               int repeat) {
  std::vector<double> ms, cpu_ms, vertices, edges, queries, samples, best, sample_box, near, collision, full;
  request.iteration = 1000;  // warm-up (also clears the unknown under the robot box once)
  e.iterate(m, request);
  for (int k = 0; k < repeat; ++k) {
    request.iteration = static_cast<std::uint64_t>(k);
    const auto t0 = Clock::now();
    const double c0 = thread_cpu_ms();
    e.iterate(m, request);
    cpu_ms.push_back(thread_cpu_ms() - c0);
    ms.push_back(ms_since(t0));
    vertices.push_back(static_cast<double>(e.stats().vertices));
    edges.push_back(static_cast<double>(e.stats().edges));
    queries.push_back(static_cast<double>(e.stats().gain_queries));
    samples.push_back(static_cast<double>(e.stats().samples));
    best.push_back(e.stats().best_exploration_gain);
    sample_box.push_back(static_cast<double>(e.stats().rejected_sample_box));
    near.push_back(static_cast<double>(e.stats().rejected_near));
    collision.push_back(static_cast<double>(e.stats().rejected_collision));
    full.push_back(static_cast<double>(e.stats().rejected_full));
  }
  IterationStats out;
  out.ms = median(ms);
  out.cpu_ms = median(cpu_ms);
  out.vertices = median(vertices);
  out.edges = median(edges);
  out.gain_queries = median(queries);
  out.samples = median(samples);
  out.rejected_sample_box = median(sample_box);
  out.rejected_near = median(near);
  out.rejected_collision = median(collision);
  out.rejected_full = median(full);
  out.best_gain = median(best);
  return out;
}

int bench_at(double resolution_m, int repeat, bool iteration_only);

int run_ve_bench(const std::vector<std::string>& args) {
  int repeat = 25;
  std::vector<double> resolutions{0.1, 0.05};
  bool iteration_only = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--help") {
      std::cout << "ballast-bench ve [--repeat N] [--resolution M] [--iteration-only]\n"
                   "  prints ve_iteration, ve_iteration_no_clustering, ve_iteration_map_checks and ve_gain_stage JSON\n"
                   "  lines per map resolution (default: 0.1 m and 0.05 m); --iteration-only: ve_iteration alone (for\n"
                   "  profiling)\n";
      return 0;
    }
    if (args[i] == "--iteration-only") {
      iteration_only = true;
    } else if (args[i] == "--repeat" && i + 1 < args.size()) {
      repeat = std::max(20, std::atoi(args[++i].c_str()));
    } else if (args[i] == "--resolution" && i + 1 < args.size()) {
      resolutions = {std::atof(args[++i].c_str())};
      if (!(resolutions[0] >= 0.02 && resolutions[0] <= 0.5)) {
        std::cerr << "ballast-bench ve: --resolution must be in [0.02, 0.5] m\n";
        return 2;
      }
    } else {
      std::cerr << "ballast-bench ve: unknown option '" << args[i] << "' (try --help)\n";
      return 2;
    }
  }
  for (const double r : resolutions) {
    if (const int rc = bench_at(r, repeat, iteration_only); rc != 0) return rc;
  }
  return 0;
}

int bench_at(double resolution_m, int repeat, bool iteration_only) {
  // The fixed map: sim18, the start compartment after 0.3 s of hover at the start.
  auto scenario = ballast::sim::load_scenario(ballast::sim::resolve_scenario("sim18"));
  if (!scenario.ok()) {
    std::cerr << "ballast-bench ve: " << scenario.error().message << "\n";
    return 1;
  }
  ballast::sitl::HarnessOptions options;
  options.map_resolution_m = resolution_m;
  options.simulator.inspectable = false;
  options.simulator.camera = false;
  options.simulator.imu = false;
  std::cerr << "ve bench: building the sim18 map at " << resolution_m << " m\n";
  auto harness = ballast::sitl::Harness::create(scenario.value(), options);
  if (!harness.ok()) {
    std::cerr << "ballast-bench ve: " << harness.error().message << "\n";
    return 1;
  }
  ballast::sitl::Harness& h = *harness.value();
  h.hover(300 * ballast::kNsPerMs);
  map::VoxelMap& m = h.map();
  map::Aabb prior;
  for (const auto& c : h.blueprint().compartments) {
    if (c.id == "K1") prior = map::Aabb::from_center_size(c.centre_m, c.size_m);
  }
  const map::IndexBox box = m.grid().index_box_of(prior);
  std::size_t known = 0;
  for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z)
    for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y)
      for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x)
        known += m.occupancy(map::Index3{x, y, z}) != map::Occupancy::kUnknown ? 1U : 0U;
  const double known_share = static_cast<double>(known) / static_cast<double>(box.voxel_count());

  constexpr double kDeg = std::numbers::pi / 180.0;
  const map::LidarRays rays = map::LidarRays::uniform(-45.0 * kDeg, 45.0 * kDeg, 12, 36, 5.0).value();
  mission::VeRequest request;
  request.robot_pose_world = h.pose();
  request.compartment_world = prior;
  request.max_height_m = scenario->mission.max_flight_height_m;
  request.exploration_direction_world = {1.0, 0.0, 0.0};

  const mission::VeConfig ours;
  mission::VeConfig unclustered;
  unclustered.gain_cluster_radius_m = 0.0;
  mission::VeConfig map_checks;  // every robot-box check by the map's queries (no not-free table)
  map_checks.max_table_entries = 0;
  auto e_ours = mission::VolumetricExplorer::create(ours, m, h.robot_box(), rays, h.body_to_lidar());
  auto e_base = mission::VolumetricExplorer::create(unclustered, m, h.robot_box(), rays, h.body_to_lidar());
  auto e_map = mission::VolumetricExplorer::create(map_checks, m, h.robot_box(), rays, h.body_to_lidar());
  if (!e_ours.ok() || !e_base.ok() || !e_map.ok()) {
    std::cerr << "ballast-bench ve: explorer: could not be created\n";
    return 1;
  }
  std::cerr << "ve bench: ve_iteration (" << repeat << " iterations)\n";
  const IterationStats a = time_iterations(e_ours.value(), m, request, repeat);
  std::cout << "{\"bench\":\"ve_iteration\",\"vertices\":" << num(a.vertices, 0) << ",\"edges\":" << num(a.edges, 0)
            << ",\"ms\":" << num(a.ms) << ",\"cpu_ms\":" << num(a.cpu_ms)
            << ",\"gain_queries\":" << num(a.gain_queries, 0) << ",\"samples\":" << num(a.samples, 0)
            << ",\"rejected_sample_box\":" << num(a.rejected_sample_box, 0)
            << ",\"rejected_near\":" << num(a.rejected_near, 0)
            << ",\"rejected_collision\":" << num(a.rejected_collision, 0)
            << ",\"rejected_full\":" << num(a.rejected_full, 0) << ",\"resolution_m\":" << num(resolution_m, 2)
            << ",\"compartment_known_share\":" << num(known_share) << ",\"iterations\":" << repeat
            << ",\"gbplanner_reported_ms\":650,\"speedup_vs_reported\":" << num(650.0 / a.ms, 1) << "}\n";
  if (iteration_only) return 0;
  std::cerr << "ve bench: ve_iteration_no_clustering\n";
  const IterationStats b = time_iterations(e_base.value(), m, request, repeat);
  std::cerr << "ve bench: ve_iteration_map_checks\n";
  const IterationStats c = time_iterations(e_map.value(), m, request, repeat);
  std::cout << "{\"bench\":\"ve_iteration_no_clustering\",\"resolution_m\":" << num(resolution_m, 2)
            << ",\"vertices\":" << num(b.vertices, 0) << ",\"edges\":" << num(b.edges, 0) << ",\"ms\":" << num(b.ms)
            << ",\"gain_queries\":" << num(b.gain_queries, 0) << ",\"cpu_ms\":" << num(b.cpu_ms)
            << ",\"baseline_for\":\"ve_iteration\",\"ratio\":" << num(b.ms / a.ms, 2)
            << ",\"cpu_ratio\":" << num(b.cpu_ms / a.cpu_ms, 2)
            << ",\"best_gain_ratio\":" << num(a.best_gain / b.best_gain) << "}\n";
  std::cout << "{\"bench\":\"ve_iteration_map_checks\",\"resolution_m\":" << num(resolution_m, 2)
            << ",\"vertices\":" << num(c.vertices, 0) << ",\"edges\":" << num(c.edges, 0) << ",\"ms\":" << num(c.ms)
            << ",\"cpu_ms\":" << num(c.cpu_ms) << ",\"baseline_for\":\"ve_iteration\",\"ratio\":" << num(c.ms / a.ms, 2)
            << ",\"cpu_ratio\":" << num(c.cpu_ms / a.cpu_ms, 2)
            << ",\"same_graph\":" << (c.vertices == a.vertices && c.edges == a.edges ? "true" : "false") << "}\n";

  // The gain stage alone on the graph of one iteration: ours vs GBPlanner's raw ray-sample counting per vertex.
  request.iteration = 0;
  mission::VolumetricExplorer& e = e_ours.value();
  e.iterate(m, request);
  const mission::Graph& g = e.graph();
  const map::IndexBox region = e.gain_region();
  std::vector<double> ours_ms, raw_ms;
  double raw_total = 0.0, unique_total = 0.0;
  for (int k = 0; k < repeat; ++k) {
    auto t0 = Clock::now();
    // Clustered unique gains, as iterate() computes them (the first vertex within the radius is the representative).
    std::vector<mission::VertexId> reps;
    reps.reserve(g.size());
    double sum = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const Eigen::Vector3d& p = g.position(static_cast<mission::VertexId>(i));
      bool shared = false;
      for (const auto r : reps) shared = shared || (g.position(r) - p).norm() <= ours.gain_cluster_radius_m;
      if (shared) continue;
      reps.push_back(static_cast<mission::VertexId>(i));
      sum += static_cast<double>(e.vertex_gain(m, p, region));
    }
    ours_ms.push_back(ms_since(t0));
    t0 = Clock::now();
    double raw = 0.0;
    for (std::size_t i = 0; i < g.size(); ++i) {
      const Pose sensor = Pose{g.position(static_cast<mission::VertexId>(i)), Eigen::Quaterniond::Identity()}.compose(
          h.body_to_lidar());
      raw += static_cast<double>(raw_sample_gain(m, rays, sensor, region));
    }
    raw_ms.push_back(ms_since(t0));
    if (k == 0) {
      raw_total = raw;
      for (std::size_t i = 0; i < g.size(); ++i) unique_total += e.vertex_gains()[i];
      (void)sum;
    }
  }
  std::cout << "{\"bench\":\"ve_gain_stage\",\"resolution_m\":" << num(resolution_m, 2) << ",\"vertices\":" << g.size()
            << ",\"ms\":" << num(median(ours_ms))
            << ",\"baseline\":\"gbplanner_raw_ray_samples_every_vertex\",\"baseline_ms\":" << num(median(raw_ms))
            << ",\"ratio\":" << num(median(raw_ms) / median(ours_ms), 2)
            << ",\"raw_over_unique_gain\":" << num(raw_total / std::max(1.0, unique_total), 2) << "}\n";
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(ve, "one VE iteration on a half-explored sim18 compartment vs no clustering, raw-sample gains",
                    run_ve_bench);
