// ballast-bench serve: what `ballast-sim serve` costs against its baseline, real time. One run of the
// serve loop in sim18 at speed 1 with every wire (Ouster 64×1024 at 10 Hz LEGACY + IMU to loopback UDP
// ports nobody reads, a VN-100 pty, the MAVLink autopilot, the DroneCAN power module on a local bus).
// The VN-100 and the autopilot are idle (no driver configures or commands them): the figure is the
// simulator, the LiDAR sweep and the packet writers, the part that grows with the sensor.
//
// Printed: simulated and wall seconds, the serve thread's CPU seconds, cpu_share = CPU / wall, and
// realtime_headroom = wall / CPU (how many times the loop's work fits in real time on one core).
// Usage: ballast-bench serve [--seconds S] [--scenario NAME]   (default 3 s of sim18)
#include "sim/serve.hpp"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "bench/bench_registry.hpp"
#include "sim/scenario.hpp"

namespace ballast::bench {
namespace {

double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int run(const std::vector<std::string>& args) {
  double seconds = 3.0;
  std::string name = "sim18";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const bool has_value = i + 1 < args.size();
    if (args[i] == "--help" || args[i] == "-h") {
      std::cout << "ballast-bench serve [--seconds S] [--scenario NAME|FILE]\n"
                   "  runs ballast-sim serve's loop (every wire) for S simulated seconds and prints its speed against\n"
                   "  real time\n";
      return 0;
    }
    if (args[i] == "--seconds" && has_value) {
      seconds = std::stod(args[++i]);
    } else if (args[i] == "--scenario" && has_value) {
      name = args[++i];
    } else {
      std::cerr << "ballast-bench serve: unknown or incomplete option '" << args[i] << "' (try --help)\n";
      return 2;
    }
  }
  auto scenario = sim::load_scenario(sim::resolve_scenario(name));
  if (!scenario.ok()) {
    std::cerr << scenario.error().message << "\n";
    return 1;
  }
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ballast-bench-serve";
  std::filesystem::create_directories(dir);
  sim::ServeConfig config;
  config.status_period_ns = 0;
  config.status_out = nullptr;
  config.duration_ns = seconds_to_ns(seconds);
  sim::ServeOuster o;
  o.lidar_destination = sim::parse_host_port("127.0.0.1:47502").value();
  o.imu_port = 47503;
  config.ouster = o;
  config.vn100 = sim::ServeVn100{};
  sim::ServeMavlink m;
  m.bind_address = "127.0.0.1";
  m.port = 0;
  config.mavlink = m;
  sim::ServeCan can;
  can.target = (dir / "can.sock").string();
  config.can = can;
  auto server = sim::WireServer::create(*scenario, config);
  if (!server.ok()) {
    std::cerr << server.error().message << "\n";
    return 1;
  }
  std::cerr << "serve: " << name << " for " << seconds << " s of real time\n";
  const std::atomic<bool> stop{false};
  const double cpu0 = thread_cpu_s();
  server.value()->run(stop);
  const double cpu_s = thread_cpu_s() - cpu0;
  const sim::ServeStats& st = server.value()->stats();
  const double wall_s = ns_to_seconds(st.wall_ns);
  std::printf(
      "{\"bench\":\"serve\",\"scenario\":\"%s\",\"baseline\":\"real time\",\"sim_s\":%.3f,\"wall_s\":%.3f,"
      "\"cpu_s\":%.3f,\"cpu_share\":%.4f,\"realtime_headroom\":%.2f,\"max_tick_work_ms\":%.3f,\"late_ticks\":%llu,"
      "\"ticks\":%llu,\"slip_s\":%.3f,\"lidar_packets\":%llu,\"ouster_imu_packets\":%llu,\"battery_infos\":%llu}\n",
      name.c_str(), ns_to_seconds(st.sim_ns), wall_s, cpu_s, wall_s > 0 ? cpu_s / wall_s : 0.0,
      cpu_s > 0 ? wall_s / cpu_s : 0.0, 1e3 * ns_to_seconds(st.max_work_ns),
      static_cast<unsigned long long>(st.late_ticks), static_cast<unsigned long long>(st.ticks),
      ns_to_seconds(st.slipped_ns), static_cast<unsigned long long>(st.lidar_packets),
      static_cast<unsigned long long>(st.ouster_imu_packets), static_cast<unsigned long long>(st.battery_infos));
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(serve, "ballast-sim serve's serve loop in sim18 (every wire) against real time", run);

}  // namespace ballast::bench
