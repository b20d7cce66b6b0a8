#pragma once
// `ballast-sim serve`: one simulated vehicle in one scenario, served on the wires the flight computer's
// drivers read (issue 9, DESIGN §5 "the HIL rig emits the same data on the wires"):
//
//   Ouster OS0   UDP: lidar packets (LEGACY or RNG19_RFL8_SIG16_NIR16, 16 columns each, sent as soon as
//                their 16 columns are swept: the sensor's column rate) + 48-byte IMU packets at 100 Hz
//   VN-100       a pseudo-terminal (openpty): answers register writes, binary packets at 800 Hz / divisor
//   autopilot    MAVLink 2 on UDP: hil::Px4Emulator (PX4-like offboard state machine); the setpoints it
//                accepts in OFFBOARD + armed drive the simulated position controller
//   power module DroneCAN on a CAN bus (a local bus at a path, or SocketCAN): BatteryInfo at 10 Hz and
//                NodeStatus at 1 Hz from node 10
//
// All from the same Simulator: the IMU samples feed both IMU wires, the pose sweeps the LiDAR, the
// battery model feeds MAVLink and DroneCAN. Time: the simulator runs at `speed` × the wall clock
// (CLOCK_MONOTONIC, clock_nanosleep TIMER_ABSTIME every tick); every device stamps with simulated time
// (nanoseconds since the simulation started), the clock a real sensor would have since power-on.
//
// The loop (run) is one thread, never blocks on a wire (non-blocking sockets; a VN-100 pty nobody reads is
// flushed as a UART overrun would lose the bytes), and does not allocate after create().
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <netinet/in.h>

#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "hil/px4_emulator.hpp"
#include "sim/scenario.hpp"
#include "sim/simulator.hpp"

namespace ballast::sim {

struct ServeOuster {
  sockaddr_in lidar_destination{};  ///< where the lidar packets go (the sensor's udp_dest:udp_port_lidar)
  std::uint16_t imu_port = 7503;    ///< IMU packets to the same host on this port; 0 = none
  drivers::ouster::LidarProfile profile = drivers::ouster::LidarProfile::kLegacy;
  std::filesystem::path metadata_out;  ///< write the served sensor's metadata JSON here ("" = do not)
};

struct ServeVn100 {
  std::filesystem::path link;  ///< symlink to the pty slave ("" = none; the slave path is printed either way)
};

struct ServeMavlink {
  std::string bind_address = "0.0.0.0";
  std::uint16_t port = 14580;  ///< PX4 SITL's offboard-API port; 0 = kernel picks (tests)
  hil::Px4EmulatorConfig px4;
};

struct ServeCan {
  enum class Kind : std::uint8_t { kLocal, kSocketCan };
  Kind kind = Kind::kLocal;
  std::string target;                         ///< socket path (kLocal) or interface name (kSocketCan)
  std::uint8_t node_id = 10;                  ///< the emulated power module
  TimeNs battery_period_ns = 100 * kNsPerMs;  ///< BatteryInfo rate: 10 Hz, a typical power-module rate
};

struct ServeConfig {
  std::optional<ServeOuster> ouster;
  std::optional<ServeVn100> vn100;
  std::optional<ServeMavlink> mavlink;
  std::optional<ServeCan> can;
  double speed = 1.0;                  ///< simulated seconds per wall-clock second (0.05 … 20)
  TimeNs duration_ns = 0;              ///< simulated time to serve; 0 = until stopped
  TimeNs tick_ns = kNsPerMs;           ///< pacing period, wall clock
  TimeNs max_step_ns = 50 * kNsPerMs;  ///< at most this much simulated time per tick; beyond, time slips
  TimeNs status_period_ns = kNsPerS;   ///< status lines (wall clock); 0 = none
  std::FILE* status_out = stdout;
};

/// Counters of one serve run (what the status line prints). Read after run() returns, or from the
/// serving thread (observer callbacks).
struct ServeStats {
  TimeNs sim_ns = 0;   ///< simulated time served
  TimeNs wall_ns = 0;  ///< wall time run() took
  std::uint64_t ticks = 0;
  std::uint64_t late_ticks = 0;  ///< the work of a tick ran past the next tick
  TimeNs slipped_ns = 0;         ///< simulated time given up because the simulator could not keep up
  TimeNs work_ns = 0;            ///< wall time spent working (the rest is sleep)
  TimeNs max_work_ns = 0;
  std::uint64_t lidar_packets = 0;
  std::uint64_t scans = 0;
  std::uint64_t ouster_imu_packets = 0;
  std::uint64_t udp_send_failures = 0;
  std::uint64_t vn100_packets = 0;
  std::uint64_t vn100_bytes_discarded = 0;  ///< written to a pty nobody read (flushed, as a UART overrun)
  std::uint64_t setpoints_applied = 0;
  std::uint64_t setpoints_refused = 0;
  std::uint64_t battery_infos = 0;
  std::uint64_t can_back_pressure = 0;
};

/// Sees what was served, on the serving thread. Must not block (copy and return).
class ServeObserver {
 public:
  virtual ~ServeObserver() = default;
  /// A LiDAR frame, after its last packet was sent.
  virtual void on_scan_sent(const LidarScan& /*scan*/) {}
  /// Every simulated IMU sample (both IMU wires are made from these).
  virtual void on_imu(const ImuSample& /*sample*/) {}
  /// Every battery state the simulator produced (the DroneCAN BatteryInfo of each, when CAN is served).
  virtual void on_battery(const BatteryState& /*battery*/) {}
  /// Once per tick, after the simulator stepped: the vehicle truth at `sim_ns`.
  virtual void on_tick(TimeNs /*sim_ns*/, const VehicleState& /*vehicle*/) {}
};

class WireServer {
 public:
  /// Builds the simulator (LiDAR only when the Ouster is served; no camera ground truth) and opens every
  /// configured wire. Errors name the wire and the reason. A SocketCAN bus on a kernel without CAN is
  /// skipped (can_skipped() says why), not an error: the other wires still serve.
  static Result<std::unique_ptr<WireServer>> create(const Scenario& scenario, const ServeConfig& config,
                                                    ServeObserver* observer = nullptr);
  ~WireServer();
  WireServer(const WireServer&) = delete;
  WireServer& operator=(const WireServer&) = delete;

  /// Serves until `stop` becomes true or config.duration_ns of simulated time is served. Call once.
  void run(const std::atomic<bool>& stop);

  /// What is served where, one line per wire (for the start-up banner).
  [[nodiscard]] const std::string& description() const { return description_; }
  [[nodiscard]] const ServeStats& stats() const { return stats_; }
  [[nodiscard]] const Simulator& simulator() const { return *sim_; }
  /// The sensor the Ouster packets describe (null when the Ouster is not served).
  [[nodiscard]] const drivers::ouster::SensorInfo* ouster_info() const;
  /// The served metadata JSON (empty when the Ouster is not served).
  [[nodiscard]] const std::string& ouster_metadata_json() const;
  /// The VN-100 pty slave (/dev/pts/N), empty when not served.
  [[nodiscard]] const std::string& vn100_device() const;
  /// The bound MAVLink UDP port (0 when not served).
  [[nodiscard]] std::uint16_t mavlink_port() const;
  /// The PX4-like autopilot (null when MAVLink is not served). Read it from the serving thread or after run().
  [[nodiscard]] const hil::Px4Emulator* autopilot() const;
  /// Why the CAN bus is not served although asked for (empty otherwise).
  [[nodiscard]] const std::string& can_skipped() const { return can_skipped_; }
  /// The DroneCAN power module's node statistics (null when CAN is not served).
  [[nodiscard]] const drivers::dronecan::NodeStats* power_module_stats() const;

  struct Wires;  // the opened devices (serve.cpp)

 private:
  WireServer() = default;
  void on_scan(const LidarScan& scan);
  void on_imu(const ImuSample& sample);
  void on_battery(const BatteryState& battery);
  void send_lidar_packets(const LidarScan& scan, std::size_t columns_ready);
  void serve_autopilot();
  void serve_vn100_commands();
  void print_status(TimeNs wall_ns, bool final_line);

  ServeConfig config_;
  ServeObserver* observer_ = nullptr;
  std::unique_ptr<Simulator> sim_;
  std::unique_ptr<Wires> wires_;
  std::string description_;
  std::string can_skipped_;
  ServeStats stats_;
  bool ran_ = false;
};

/// Parses "HOST:PORT" (dotted IPv4 or "localhost"; port 1 … 65535). Errors say what is wrong.
Result<sockaddr_in> parse_host_port(const std::string& text);

}  // namespace ballast::sim
