// Fuzz target: the flight program's configuration and path files (YAML through the config reader). A
// malformed file must be refused with a message naming the file — never crash, hang or load silently
// into something the task table or the map would then reject.
#include <string>

#include "config/config.hpp"
#include "fc/flight_config.hpp"
#include "fuzz_target.hpp"

namespace {

constexpr const char* kConfig = R"(data_dir: /var/lib/ballast
cores: {big_cpus: "4-7", little_cpus: "0-3"}
realtime: {base_period_us: 2500, lock_memory: true}
lidar:
  metadata_file: /etc/ballast/ouster-metadata.json
  lidar_port: 7502
  body_to_lidar: {translation_m: [0, 0, 0.12], rpy_deg: [0, 0, 0]}
imu: {enabled: true, device: /dev/ttyS1, baud: 921600, rate_divisor: 4}
autopilot:
  link: udp
  udp: {bind_address: 0.0.0.0, port: 14540, remote_address: 127.0.0.1, remote_port: 14580}
  request_offboard: false
dronecan: {enabled: true, local_socket: /run/ballast/can.sock, node_id: 100}
map: {resolution_m: 0.1, bounds_min_m: [-4, -4, -1], bounds_max_m: [4, 4, 3], snapshot_period_s: 10}
guidance: {nominal_speed_mps: 0.85}
tasks:
  - {name: lidar, rate_hz: 200, core: little, priority: 90, budget_us: 2000}
  - {name: imu, rate_hz: 400, core: little, priority: 91, budget_us: 500}
  - {name: autopilot, rate_hz: 100, core: little, priority: 85, budget_us: 1000}
  - {name: dronecan, rate_hz: 10, core: little, priority: 50, budget_us: 1000}
  - {name: guidance, rate_hz: 50, core: big, priority: 80, budget_us: 2000}
  - {name: mapping, rate_hz: 20, core: big, priority: 60, budget_us: 40000}
  - {name: health, rate_hz: 10, core: little, priority: 30, budget_us: 500}
  - {name: logger, rate_hz: 1, core: little, priority: 5, budget_us: 900000, max_periods: 5}
)";

constexpr const char* kPath = R"(waypoints:
  - {position_enu_m: [0, 0, 1]}
  - {position_enu_m: [1, 0, 1], yaw_rad: 1.5, stop: true, dwell_s: 2}
)";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto document = ballast::config::Document::parse(text, "fuzz.yaml");
  if (!document.ok()) {
    if (document.error().message.find("fuzz.yaml") == std::string::npos) __builtin_trap();
    return 0;
  }
  auto config = ballast::fc::parse_flight_config(*document);
  if (config.ok()) {
    // What the reader accepts, the rest of start-up can use: a table with rows, a valid map.
    if (config->tasks.empty() || !(config->map.resolution_m > 0.0)) __builtin_trap();
  } else if (config.error().message.find("fuzz.yaml") == std::string::npos) {
    __builtin_trap();  // every refusal names the file
  }
  auto path = ballast::fc::parse_path(*document);
  if (path.ok() ? path->empty() : path.error().message.find("fuzz.yaml") == std::string::npos) __builtin_trap();
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  const std::string config = kConfig;
  const std::string path = kPath;
  return {{config.begin(), config.end()}, {path.begin(), path.end()}};
}
