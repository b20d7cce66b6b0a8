// ballast-bench sim_raycast: ray casting in the sim18 world on one core (DESIGN §7: ratios against a
// baseline measured in the same run). The baseline is Embree's single-ray rtcIntersect1 on the same
// rays; the LiDAR path uses 16-wide packets. Also reported: the whole LiDAR model per scan, and the
// lockstep simulator's speed against real time (physics 400 Hz, LiDAR 64×1024 at 10 Hz, IMU 400 Hz,
// camera ground truth at 10 Hz).
//
// Times are this thread's CPU time (the machine may be shared); the simulator case also gives wall time.
// Usage: ballast-bench sim_raycast [--seconds S]   (S per case, default 1.0)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <iostream>
#include <string>

#include "bench/bench_registry.hpp"
#include "sim/lidar.hpp"
#include "sim/rng.hpp"
#include "sim/simulator.hpp"

namespace ballast::bench {
namespace {

// CPU time of this thread: "rays/s on one core" even when the machine is shared (wall time would
// count the time other processes held the core).
struct Clock {
  using time_point = double;
  static double now() {
    timespec ts{};
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
};
double seconds_since(double t0) { return Clock::now() - t0; }
double wall_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// LiDAR rays of whole 64×1024 scans from the centre of every compartment, in column order (the order
// the simulator casts them), as one batch.
sim::RayBatch lidar_rays(const sim::Scenario& s, const sim::LidarModel& lidar) {
  sim::RayBatch batch;
  const std::size_t per_scan = static_cast<std::size_t>(lidar.rings()) * lidar.columns();
  batch.reserve(per_scan * s.compartments.size());
  std::size_t i = 0;
  for (const sim::Compartment& c : s.compartments) {
    const Pose body = Pose::from_position_yaw(c.interior.centre() + Eigen::Vector3d(0.3, -0.2, -0.4), 0.3);
    const Pose sensor = body.compose(lidar.body_to_sensor());
    const Eigen::Matrix3f rot = sensor.orientation.toRotationMatrix().cast<float>();
    const Eigen::Vector3f pos = sensor.position.cast<float>();
    for (std::size_t col = 0; col < lidar.columns(); ++col) {
      const Eigen::Vector3f origin = rot * lidar.origin_sensor(col) + pos;
      for (std::size_t r = 0; r < lidar.rings(); ++r)
        batch.set(i++, origin, rot * lidar.direction_sensor(r, col), 50.0f);
    }
  }
  batch.count = i;
  return batch;
}

struct Measure {
  double rays_per_s = 0;
  std::size_t hits = 0;
};

Measure measure(const sim::RayScene& scene, const sim::RayBatch& batch, sim::RayMode mode, double budget_s) {
  std::vector<float> distance(batch.count);
  std::vector<std::uint32_t> triangle(batch.count);
  scene.cast(batch, distance.data(), triangle.data(), mode);  // warm-up
  std::size_t rays = 0;
  const auto t0 = Clock::now();
  double elapsed = 0;
  do {
    scene.cast(batch, distance.data(), triangle.data(), mode);
    rays += batch.count;
    elapsed = seconds_since(t0);
  } while (elapsed < budget_s);
  Measure m;
  m.rays_per_s = static_cast<double>(rays) / elapsed;
  for (std::uint32_t t : triangle) m.hits += t != sim::kNoHit ? 1 : 0;
  return m;
}

void print_case(const std::string& name, double rays_per_s, double baseline_rays_per_s, const std::string& extra = "") {
  std::printf(
      "{\"suite\":\"sim_raycast\",\"case\":\"%s\",\"mrays_per_s\":%.2f,\"baseline\":\"embree_rtcIntersect1\","
      "\"baseline_mrays_per_s\":%.2f,\"speedup\":%.2f,\"target_mrays_per_s\":10%s}\n",
      name.c_str(), rays_per_s * 1e-6, baseline_rays_per_s * 1e-6, rays_per_s / baseline_rays_per_s, extra.c_str());
}

int run(const std::vector<std::string>& args) {
  double budget_s = 1.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--seconds" && i + 1 < args.size()) {
      budget_s = std::stod(args[++i]);
    } else if (args[i] == "--help") {
      std::cout << "ballast-bench sim_raycast [--seconds S]: rays/s in sim18 on one core, and the simulator's "
                   "speed against real time\n";
      return 0;
    } else {
      std::cerr << "sim_raycast: unknown argument '" << args[i] << "' (try --help)\n";
      return 2;
    }
  }
  auto scenario = sim::load_scenario(sim::resolve_scenario("sim18"));
  if (!scenario.ok()) {
    std::cerr << scenario.error().message << "\n";
    return 1;
  }
  auto world = sim::build_world(*scenario);
  if (!world.ok()) {
    std::cerr << world.error().message << "\n";
    return 1;
  }
  const auto t_build = Clock::now();
  auto scene = sim::RayScene::create(*world);
  const double build_s = seconds_since(t_build);
  if (!scene.ok()) {
    std::cerr << scene.error().message << "\n";
    return 1;
  }
  auto intrinsics = sim::LidarIntrinsics::load(scenario->lidar.metadata);
  if (!intrinsics.ok()) {
    std::cerr << intrinsics.error().message << "\n";
    return 1;
  }
  sim::LidarModel lidar(scenario->lidar, *intrinsics, 1);
  std::fprintf(stderr, "sim_raycast: sim18, %zu triangles, BVH built in %.3f s; %.1f s per case\n",
               (*scene)->triangle_count(), build_s, budget_s);

  // Coherent LiDAR rays.
  const sim::RayBatch rays = lidar_rays(*scenario, lidar);
  const Measure single = measure(**scene, rays, sim::RayMode::kSingle, budget_s);
  const Measure packet = measure(**scene, rays, sim::RayMode::kPacket16, budget_s);
  const Measure stream = measure(**scene, rays, sim::RayMode::kStream, budget_s);
  const std::string hits = ",\"rays_per_batch\":" + std::to_string(rays.count) + ",\"hit_share\":" +
                           std::to_string(static_cast<double>(single.hits) / static_cast<double>(rays.count));
  print_case("lidar_single", single.rays_per_s, single.rays_per_s, hits);
  print_case("lidar_packet16", packet.rays_per_s, single.rays_per_s, hits);
  print_case("lidar_stream", stream.rays_per_s, single.rays_per_s, hits);

  // Incoherent rays (random origins in the tank, random directions): the ground-truth visibility load.
  sim::RayBatch random;
  random.reserve(rays.count);
  sim::Rng rng(7);
  const sim::Aabb bounds = scenario->bounds();
  for (std::size_t i = 0; i < rays.count; ++i) {
    const Eigen::Vector3f o(static_cast<float>(rng.uniform(bounds.min.x(), bounds.max.x())),
                            static_cast<float>(rng.uniform(bounds.min.y(), bounds.max.y())),
                            static_cast<float>(rng.uniform(0.3, 2.7)));
    const Eigen::Vector3f d = Eigen::Vector3f(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()),
                                              static_cast<float>(rng.normal()))
                                  .normalized();
    random.set(i, o, d, 50.0f);
  }
  random.count = rays.count;
  const Measure random_single = measure(**scene, random, sim::RayMode::kSingle, budget_s);
  const Measure random_packet = measure(**scene, random, sim::RayMode::kPacket16, budget_s);
  print_case("random_single", random_single.rays_per_s, single.rays_per_s);
  print_case("random_packet16", random_packet.rays_per_s, single.rays_per_s);

  // The LiDAR model as the simulator runs it (rays + noise + quantisation + points), per scan.
  {
    LidarScan scan;
    lidar.prepare(scan);
    const Pose body = Pose::from_position_yaw(scenario->compartments[7].interior.centre(), 0.2);
    const Pose sensor = body.compose(lidar.body_to_sensor());
    std::size_t scans = 0;
    const auto t0 = Clock::now();
    double elapsed = 0;
    do {
      for (std::size_t c = 0; c < lidar.columns(); ++c) lidar.cast_column(**scene, *world, sensor, c, 0, scan);
      ++scans;
      elapsed = seconds_since(t0);
    } while (elapsed < budget_s);
    const double per_scan_ms = 1e3 * elapsed / static_cast<double>(scans);
    print_case("lidar_model_scan", static_cast<double>(scans * scan.size()) / elapsed, single.rays_per_s,
               ",\"ms_per_scan_64x1024\":" + std::to_string(per_scan_ms));
  }

  // The whole lockstep simulator flying through sim18 (inspectable set off: it is a one-off, cached).
  {
    sim::SimulatorOptions options;
    options.inspectable = false;
    options.cache_dir.clear();
    const auto t_create = Clock::now();
    auto simulator = sim::Simulator::create(*scenario, options);
    const double create_s = seconds_since(t_create);
    if (!simulator.ok()) {
      std::cerr << simulator.error().message << "\n";
      return 1;
    }
    std::size_t scans = 0;
    sim::SimulatorSinks sinks;
    sinks.lidar = [&](const LidarScan&) { ++scans; };
    (*simulator)->set_sinks(sinks);
    const double simulated_s = std::max(5.0, 5.0 * budget_s);
    const double w0 = wall_now();
    const auto t0 = Clock::now();
    for (int k = 1; k <= static_cast<int>(simulated_s * 20); ++k) {
      sim::Setpoint sp;  // a slow circle around the start, in K1
      const double t = k * 0.05;
      sp.position_enu_m = scenario->mission.start_position_m +
                          Eigen::Vector3d(0.8 * (1.0 - std::cos(0.3 * t)), 0.6 * std::sin(0.3 * t), 0.0);
      sp.yaw_rad = 0.3 * t;
      (*simulator)->set_setpoint(sp);
      (*simulator)->step_to(k * 50 * kNsPerMs);
    }
    const double cpu_s = seconds_since(t0);
    const double wall_s = wall_now() - w0;
    std::printf(
        "{\"suite\":\"sim_raycast\",\"case\":\"simulator_realtime\",\"simulated_s\":%.1f,\"cpu_s\":%.3f,"
        "\"realtime_factor_cpu\":%.1f,\"wall_s\":%.3f,\"realtime_factor_wall\":%.1f,\"baseline\":\"real_time\","
        "\"scans\":%zu,\"create_s\":%.3f,\"collisions\":%zu}\n",
        simulated_s, cpu_s, simulated_s / cpu_s, wall_s, simulated_s / wall_s, scans, create_s,
        (*simulator)->collisions().size());
  }

  // The inspectable set of sim18, computed from scratch (it is cached in use).
  {
    const auto t0 = Clock::now();
    const sim::CollisionWorld collision(*world);
    const auto samples = sim::SurfaceSamples::build(*scenario, *world, collision);
    const double samples_s = seconds_since(t0);
    const auto t1 = Clock::now();
    auto set = sim::inspectable_set(*scenario, *world, samples, **scene, collision, {});
    const double set_s = seconds_since(t1);
    if (!set.ok()) return 1;
    std::printf(
        "{\"suite\":\"sim_raycast\",\"case\":\"inspectable_sim18\",\"samples\":%zu,\"candidate_poses\":%zu,"
        "\"samples_s\":%.3f,\"inspectable_s\":%.3f,\"baseline\":\"none\"}\n",
        samples.size(), set->candidate_poses, samples_s, set_s);
  }
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(sim_raycast, "ray casting in sim18 (Embree packets vs single rays), simulator speed", run);

}  // namespace ballast::bench
