// ballast-bench map — the voxel map against its baselines, measured in the same run (DESIGN §7):
//   map_insert   one OS0-64 scan (64 × 1024) from inside a 4.0 × 3.5 × 3.0 m compartment, our map vs
//                octomap::OcTree::insertPointCloud on the same world-frame points and origin; agreement = share
//                of voxels both know with the same free/occupied state. Uniform beams over 90° and the real
//                beam angles of ../shared/data/ouster/rmf_os0_64.json.
//   map_memory   bytes per voxel and the total for the sim18 bounds (6 × 3 compartments of 4.0 × 3.5 × 3.0 m)
//   esdf         our exact ESDF of the compartment map vs dynamicEDT3D (initializeMap + update) on the same grid
//   visual_gain  per query, vs the same query on the OcTree with castRay and an unordered_set
//   volume_gain  per query, vs the same query on the OcTree with computeRayKeys + search and an unordered_set
// Each time is the median of --repeat runs (default 5). Progress on stderr, JSON lines on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <random>
#include <string>
#include <unordered_set>
#include <vector>

#include <dynamicEDT3D/dynamicEDT3D.h>
#include <octomap/OcTree.h>

#include "bench/bench_registry.hpp"
#include "mission/map/esdf.hpp"
#include "mission/map/octomap_io.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"
#include "support/paths.hpp"
#include "unit/map/box_world.hpp"
#include "unit/map/thread_pool_runner.hpp"

namespace {

using ballast::Pose;
namespace map = ballast::map;
namespace scene = ballast::test::map_scene;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

std::string num(double v, int digits = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

map::MapConfig compartment_config(double res) {
  map::MapConfig c;
  c.bounds_world = scene::compartment().room;
  c.margin_m = 0.2;
  c.resolution_m = res;
  c.max_range_m = 20.0;
  return c;
}

map::VoxelMap make_map(const map::MapConfig& c) {
  auto m = map::VoxelMap::create(c);
  if (!m.ok()) {
    std::cerr << "map bench: " << m.error().message << "\n";
    std::exit(1);
  }
  return std::move(m).value();
}

octomap::point3d to_point3d(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

void configure(octomap::OcTree& tree) {
  tree.setProbHit(0.7);
  tree.setProbMiss(0.4);
  tree.setClampingThresMin(0.12);
  tree.setClampingThresMax(0.97);
  tree.setOccupancyThres(0.5);
}

// ---- map_insert ------------------------------------------------------------------------------------------------

/// Wall-clock and this thread's CPU time of one call (the CPU time is less disturbed by other processes on a
/// shared machine; both are reported).
struct Timed {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};
template <class Fn>
Timed time_call(Fn&& fn) {
  timespec c0{}, c1{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
  const auto t0 = Clock::now();
  fn();
  const double wall = ms_since(t0);
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
  return {wall, static_cast<double>(c1.tv_sec - c0.tv_sec) * 1e3 + static_cast<double>(c1.tv_nsec - c0.tv_nsec) * 1e-6};
}

void bench_insert(const std::string& beams_name, const std::vector<Eigen::Vector3f>& dirs, int repeat) {
  const scene::BoxWorld world = scene::compartment();
  const Pose pose = scene::compartment_sensor_pose();
  std::vector<Eigen::Vector3f> pts;
  world.scan(pose, dirs, 100.0, pts);
  octomap::Pointcloud cloud;
  for (const auto& p : pts) cloud.push_back(to_point3d(pose.transform(p.cast<double>())));
  const octomap::point3d origin = to_point3d(pose.position);
  ballast::test::ThreadPoolRunner pool(2);

  for (double res : {0.05, 0.1}) {
    map::VoxelMap ours = make_map(compartment_config(res));
    std::vector<double> octo_wall, octo_cpu, st_wall, st_cpu, mt_wall;
    map::OctreeComparison cmp;
    // Interleaved, so that baseline and ours see the same machine load.
    for (int r = 0; r < repeat; ++r) {
      octomap::OcTree tree(res);
      configure(tree);
      const Timed o = time_call([&] { tree.insertPointCloud(cloud, origin, 20.0); });
      octo_wall.push_back(o.wall_ms);
      octo_cpu.push_back(o.cpu_ms);
      ours.clear();
      const Timed s = time_call([&] { ours.integrate_points(pts, pose, 0); });
      st_wall.push_back(s.wall_ms);
      st_cpu.push_back(s.cpu_ms);
      if (r == 0) cmp = map::compare_with_octree(ours, tree);
      ours.clear();
      mt_wall.push_back(time_call([&] { ours.integrate_points(pts, pose, 0, &pool); }).wall_ms);
    }
    const double b = median(octo_wall);
    const double bc = median(octo_cpu);
    const double o1 = median(st_wall);
    const double o1c = median(st_cpu);
    const double o2 = median(mt_wall);
    auto line = [&](std::size_t threads, double ours_ms, const std::string& cpu_part) {
      std::cout << "{\"bench\":\"map_insert\",\"beams\":\"" << beams_name << "\",\"res_m\":" << res
                << ",\"points\":" << pts.size() << ",\"ours_ms\":" << num(ours_ms) << ",\"octomap_ms\":" << num(b)
                << ",\"speedup\":" << num(b / ours_ms, 1) << cpu_part << ",\"agreement\":" << num(cmp.agreement(), 6)
                << ",\"both_known\":" << cmp.both_known << ",\"threads\":" << threads << "}" << std::endl;
    };
    line(1, o1,
         ",\"ours_cpu_ms\":" + num(o1c) + ",\"octomap_cpu_ms\":" + num(bc) + ",\"speedup_cpu\":" + num(bc / o1c, 1));
    line(2, o2, "");
  }
}

// ---- map_memory ------------------------------------------------------------------------------------------------

void bench_memory() {
  for (double res : {0.05, 0.1}) {
    map::MapConfig c;
    c.bounds_world = {{0.0, 0.0, 0.0}, {6 * 4.0, 3 * 3.5, 3.0}};  // sim18: 6 × 3 grid of compartments
    c.margin_m = 0.5;
    c.resolution_m = res;
    const map::VoxelMap m = make_map(c);
    const double n = static_cast<double>(m.voxel_count());
    std::cout << "{\"bench\":\"map_memory\",\"bounds\":\"sim18+0.5m\",\"res_m\":" << res
              << ",\"voxels\":" << m.voxel_count()
              << ",\"bytes_per_voxel\":" << num(static_cast<double>(m.memory_bytes()) / n, 2)
              << ",\"total_mb\":" << num(static_cast<double>(m.memory_bytes()) / 1e6, 1) << "}" << std::endl;
  }
}

// ---- esdf ------------------------------------------------------------------------------------------------------

void bench_esdf(const std::vector<Eigen::Vector3f>& dirs, int repeat) {
  const scene::BoxWorld world{scene::compartment().room, {{{1.0, 2.4, 0.011}, {1.3, 2.7, 3.011}}}};
  const Pose pose = scene::compartment_sensor_pose();
  std::vector<Eigen::Vector3f> pts;
  world.scan(pose, dirs, 100.0, pts);
  for (double res : {0.05, 0.1}) {
    map::VoxelMap m = make_map(compartment_config(res));
    m.integrate_points(pts, pose, 0);
    const map::IndexBox box = m.grid().full_box();
    auto esdf = map::Esdf::create(m.grid(), m.voxel_count());
    std::vector<double> t_ours;
    for (int r = 0; r < repeat; ++r) {
      const auto t0 = Clock::now();
      if (!esdf->compute(m, box).ok()) std::exit(1);
      t_ours.push_back(ms_since(t0));
    }
    const map::Index3 d = m.grid().dims();
    std::vector<map::Index3> obstacles;
    for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {
      if (m.occupancy(v) == map::Occupancy::kOccupied) obstacles.push_back(m.grid().unlinear(v));
    }
    // dynamicEDT3D from scratch on the same grid: its own allocation (initializeEmpty) is not timed; the
    // obstacles are entered (occupyCell) and propagated (update), as DynamicEDTOctomap does.
    std::vector<double> t_edt;
    double max_diff = 0.0;
    for (int r = 0; r < repeat; ++r) {
      DynamicEDT3D edt(d.x * d.x + d.y * d.y + d.z * d.z + 1);
      edt.initializeEmpty(d.x, d.y, d.z, true);
      const auto t0 = Clock::now();
      for (const auto& o : obstacles) edt.occupyCell(o.x, o.y, o.z);
      edt.update(true);
      t_edt.push_back(ms_since(t0));
      if (r == 0) {
        for (int z = 0; z < d.z; ++z) {
          for (int y = 0; y < d.y; ++y) {
            for (int x = 0; x < d.x; ++x) {
              const double theirs = static_cast<double>(edt.getDistance(x, y, z)) * res;
              const double mine = static_cast<double>(esdf->distance_m({x, y, z}));
              max_diff = std::max(max_diff, std::abs(theirs - mine));
            }
          }
        }
      }
    }
    // Exactness spot check: 2000 random voxels against brute force over every obstacle.
    std::mt19937 rng(1);
    std::uniform_int_distribution<map::VoxelIndex> pick(0, static_cast<map::VoxelIndex>(m.voxel_count() - 1));
    double max_err = 0.0;
    for (int k = 0; k < 2000; ++k) {
      const map::Index3 i = m.grid().unlinear(pick(rng));
      std::int64_t best = std::numeric_limits<std::int64_t>::max();
      for (const auto& o : obstacles) {
        const std::int64_t dx = o.x - i.x, dy = o.y - i.y, dz = o.z - i.z;
        best = std::min(best, dx * dx + dy * dy + dz * dz);
      }
      max_err = std::max(
          max_err, std::abs(std::sqrt(static_cast<double>(best)) * res - static_cast<double>(esdf->distance_m(i))));
    }
    const double o = median(t_ours);
    const double b = median(t_edt);
    std::cout << "{\"bench\":\"esdf\",\"res_m\":" << res << ",\"voxels\":" << m.voxel_count()
              << ",\"obstacles\":" << obstacles.size() << ",\"ours_ms\":" << num(o) << ",\"dynamicedt3d_ms\":" << num(b)
              << ",\"speedup\":" << num(b / o, 1) << ",\"max_err_vs_brute_m\":" << num(max_err, 9)
              << ",\"max_diff_vs_dynamicedt3d_m\":" << num(max_diff, 6) << "}" << std::endl;
  }
}

// ---- gains -------------------------------------------------------------------------------------------------------

struct KeyHash {
  std::size_t operator()(const octomap::OcTreeKey& k) const { return octomap::OcTreeKey::KeyHash()(k); }
};

std::vector<Pose> viewpoints(int count) {
  std::vector<Pose> out;
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> x(0.6, 3.4), y(0.6, 2.9), z(0.6, 2.4), yaw(-M_PI, M_PI);
  for (int k = 0; k < count; ++k) out.push_back(Pose::from_position_yaw({x(rng), y(rng), z(rng)}, yaw(rng)));
  return out;
}

void bench_visual_gain(int repeat) {
  const double res = 0.05;
  const double delta_max = 1.5;
  const scene::BoxWorld world{scene::compartment().room, {{{1.0, 2.4, 0.011}, {1.3, 2.7, 3.011}}}};
  map::VoxelMap m = make_map(compartment_config(res));
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) {  // a fully mapped compartment with a pillar
    const Eigen::Vector3d c = m.grid().center_of(v);
    bool free = world.room.contains(c);
    for (const auto& o : world.obstacles) free = free && !o.contains(c);
    m.set_log_odds(v, free ? m.clamp_min_log_odds() : m.clamp_max_log_odds());
  }
  auto tree = map::to_octree(m);
  const map::CameraRays rays = map::CameraRays::create({}).value();
  map::SurfaceFilter filter;
  filter.exclude_z_band(-10.0, world.room.min_m.z() + 0.05);  // V_C: everything but the floor
  map::VoxelSet gain(m.voxel_count(), 200'000);
  const std::vector<Pose> poses = viewpoints(100);
  std::vector<double> t_ours, t_octo;
  double sum_ours = 0, sum_octo = 0;
  std::unordered_set<octomap::OcTreeKey, KeyHash> seen_keys;
  const double limit = std::min(delta_max, rays.model().max_range_m);
  for (int r = 0; r < repeat; ++r) {
    auto t0 = Clock::now();
    double s = 0;
    for (const Pose& p : poses) s += static_cast<double>(map::visual_gain(m, rays, p, delta_max, filter, gain));
    t_ours.push_back(ms_since(t0) * 1000.0 / static_cast<double>(poses.size()));
    sum_ours = s;
    // Baseline: the same query on the OcTree — castRay per ray (stops at occupied, and at unknown like ours),
    // then the same δ, seen and V_C checks, de-duplicated in an unordered_set.
    t0 = Clock::now();
    s = 0;
    for (const Pose& p : poses) {
      seen_keys.clear();
      const octomap::point3d o = to_point3d(p.position);
      const Eigen::Matrix3d rot = p.orientation.toRotationMatrix();
      for (const auto& d : rays.directions_camera()) {
        octomap::point3d hit;
        const octomap::point3d dir = to_point3d(rot * d.cast<double>());
        if (!(*tree)->castRay(o, dir, hit, false, limit + 0.5 * std::sqrt(3.0) * res)) continue;
        const octomap::OcTreeKey k = (*tree)->coordToKey(hit);
        const octomap::point3d c = (*tree)->keyToCoord(k);
        const Eigen::Vector3d cw(c.x(), c.y(), c.z());
        if ((cw - p.position).norm() > limit) continue;
        map::Index3 i;
        if (!m.grid().index_of(cw, &i)) continue;
        const map::VoxelIndex v = m.grid().linear(i);
        if (m.view_distance_m(v) <= delta_max || !filter.accepts(cw)) continue;
        seen_keys.insert(k);
      }
      s += static_cast<double>(seen_keys.size());
    }
    t_octo.push_back(ms_since(t0) * 1000.0 / static_cast<double>(poses.size()));
    sum_octo = s;
  }
  const double o = median(t_ours), b = median(t_octo);
  std::cout << "{\"bench\":\"visual_gain\",\"res_m\":" << res << ",\"rays\":" << rays.directions_camera().size()
            << ",\"delta_max_m\":" << delta_max << ",\"queries\":" << poses.size() << ",\"ours_us\":" << num(o, 1)
            << ",\"octomap_us\":" << num(b, 1) << ",\"speedup\":" << num(b / o, 1)
            << ",\"mean_gain\":" << num(sum_ours / static_cast<double>(poses.size()), 1)
            << ",\"octomap_mean_gain\":" << num(sum_octo / static_cast<double>(poses.size()), 1) << "}" << std::endl;
}

void bench_volume_gain(const std::vector<double>& altitudes_deg, int repeat) {
  const double res = 0.05;
  const scene::BoxWorld world = scene::compartment();
  map::VoxelMap m = make_map(compartment_config(res));
  // A partly explored compartment: one sparse scan (16 × 128) leaves unknown space between its rays.
  const Pose pose = scene::compartment_sensor_pose();
  std::vector<Eigen::Vector3f> pts;
  world.scan(pose, scene::beam_directions(scene::uniform_altitudes_deg(16, 90.0), {}, 128), 100.0, pts);
  m.integrate_points(pts, pose, 0);
  auto tree = map::to_octree(m);
  const map::LidarRays rays = map::LidarRays::from_beam_altitudes(altitudes_deg, 4, 128, 5.0).value();
  map::VoxelSet gain(m.voxel_count(), 2'000'000);
  const std::vector<Pose> poses = viewpoints(50);
  std::vector<double> t_ours, t_octo;
  double sum_ours = 0, sum_octo = 0;
  std::unordered_set<octomap::OcTreeKey, KeyHash> keys;
  octomap::KeyRay ray;
  for (int r = 0; r < repeat; ++r) {
    auto t0 = Clock::now();
    double s = 0;
    for (const Pose& p : poses) s += static_cast<double>(map::volume_gain(m, rays, p, gain));
    t_ours.push_back(ms_since(t0) * 1000.0 / static_cast<double>(poses.size()));
    sum_ours = s;
    // Baseline: GBPlanner's ray model on an OcTree — computeRayKeys to the gain range, search() per key,
    // stop at occupied, count unknown keys once (unordered_set), within the map bounds.
    t0 = Clock::now();
    s = 0;
    const map::Aabb bounds = m.grid().bounds();
    for (const Pose& p : poses) {
      keys.clear();
      const Eigen::Matrix3d rot = p.orientation.toRotationMatrix();
      for (const auto& d : rays.directions_sensor()) {
        const Eigen::Vector3d end = p.position + rot * d.cast<double>() * rays.range_m();
        (*tree)->computeRayKeys(to_point3d(p.position), to_point3d(end), ray);
        for (const octomap::OcTreeKey& k : ray) {
          const octomap::point3d c = (*tree)->keyToCoord(k);
          if (!bounds.contains({c.x(), c.y(), c.z()})) break;
          const octomap::OcTreeNode* n = (*tree)->search(k);
          if (n == nullptr) {
            keys.insert(k);
          } else if ((*tree)->isNodeOccupied(n)) {
            break;
          }
        }
      }
      s += static_cast<double>(keys.size());
    }
    t_octo.push_back(ms_since(t0) * 1000.0 / static_cast<double>(poses.size()));
    sum_octo = s;
  }
  const double o = median(t_ours), b = median(t_octo);
  std::cout << "{\"bench\":\"volume_gain\",\"res_m\":" << res << ",\"rays\":" << rays.directions_sensor().size()
            << ",\"range_m\":" << rays.range_m() << ",\"queries\":" << poses.size() << ",\"ours_us\":" << num(o, 1)
            << ",\"octomap_us\":" << num(b, 1) << ",\"speedup\":" << num(b / o, 1)
            << ",\"mean_gain\":" << num(sum_ours / static_cast<double>(poses.size()), 1)
            << ",\"octomap_mean_gain\":" << num(sum_octo / static_cast<double>(poses.size()), 1) << "}" << std::endl;
}

int run_map_bench(const std::vector<std::string>& args) {
  int repeat = 5;
  std::string only;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--help") {
      std::cout << "ballast-bench map [--repeat N] [--only insert|memory|esdf|gains]\n"
                   "  prints map_insert, map_memory, esdf, visual_gain and volume_gain JSON lines\n";
      return 0;
    }
    if (args[i] == "--repeat" && i + 1 < args.size()) {
      repeat = std::max(1, std::atoi(args[++i].c_str()));
    } else if (args[i] == "--only" && i + 1 < args.size()) {
      only = args[++i];
    } else {
      std::cerr << "ballast-bench map: unknown option '" << args[i] << "' (try --help)\n";
      return 2;
    }
  }
  scene::BeamAngles real;
  try {
    real = scene::read_ouster_beams(ballast::test::shared_data_dir() / "ouster" / "rmf_os0_64.json");
  } catch (const std::exception& e) {
    std::cerr << "ballast-bench map: " << e.what() << "\n";
    return 1;
  }
  const auto uniform = scene::beam_directions(scene::uniform_altitudes_deg(64, 90.0), {}, 1024);
  const auto os0 = scene::beam_directions(real.altitude_deg, real.azimuth_deg, 1024);
  auto wanted = [&](const char* name) { return only.empty() || only == name; };
  if (wanted("insert")) {
    std::cerr << "map bench: map_insert (uniform beams)\n";
    bench_insert("uniform_64x1024", uniform, repeat);
    std::cerr << "map bench: map_insert (rmf_os0_64 beams)\n";
    bench_insert("rmf_os0_64x1024", os0, repeat);
  }
  if (wanted("memory")) bench_memory();
  if (wanted("esdf")) {
    std::cerr << "map bench: esdf\n";
    bench_esdf(uniform, repeat);
  }
  if (wanted("gains")) {
    std::cerr << "map bench: gains\n";
    bench_visual_gain(repeat);
    bench_volume_gain(real.altitude_deg, repeat);
  }
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(map, "voxel map vs OctoMap (insert, gains), ESDF vs dynamicEDT3D, memory", run_map_bench);
