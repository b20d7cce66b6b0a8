#pragma once
// Shared pieces of the serve loopback tests: a small scenario, the serve loop on its own thread, and an
// observer that keeps copies of what was served (pre-allocated, so it never allocates while serving).
#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "sim/scenario.hpp"
#include "sim/serve.hpp"
#include "support/paths.hpp"

namespace ballast::test {

/// One empty 4 × 3 × 3 m compartment (interior from the origin), the robot hovering in it at
/// (2.0, 1.5, 1.2), yaw 0.3 rad; no vehicle disturbance and no range noise, so the geometry of every
/// return can be checked against the walls. The LiDAR is the real OS0-64 beam table at 1024 × 10 Hz.
inline std::string box_scenario_yaml() {
  const std::string metadata = (shared_data_dir() / "ouster" / "rmf_os0_64.json").string();
  return "name: serve-box\nseed: 11\ncompartments:\n  list:\n    - {id: A, centre_m: [2, 1.5, 1.5], size_m: [4, 3, "
         "3]}\n"
         "mission:\n  start_position_m: [2.0, 1.5, 1.2]\n  start_yaw_deg: 17.1887\n  delta_max_m: 1.25\n"
         "sensors:\n  lidar: {metadata: " +
         metadata +
         ", range_noise_sigma_m: 0, columns: 1024, rate_hz: 10}\n"
         "vehicle: {disturbance_accel_sigma_mps2: 0}\n";
}

inline sim::Scenario box_scenario() {
  auto s = sim::parse_scenario(box_scenario_yaml(), "serve-box.yaml");
  if (!s.ok()) {
    ADD_FAILURE() << s.error().message;
    return {};
  }
  return std::move(s).value();
}

/// Keeps what the server sent: the last kScans LiDAR frames, every IMU sample and battery state, and
/// the vehicle truth of the last tick. All storage is reserved up front.
class RecordingObserver final : public sim::ServeObserver {
 public:
  static constexpr std::size_t kScans = 8;
  RecordingObserver(std::uint16_t rings, std::uint16_t columns) {
    for (auto& s : scans_) s.reset(rings, columns);
    imu_.reserve(16384);
    battery_.reserve(1024);
  }
  void on_scan_sent(const LidarScan& scan) override {
    std::lock_guard lock(mutex_);
    scans_[scan_count_ % kScans] = scan;  // same sizes: copies without allocating
    ++scan_count_;
  }
  void on_imu(const ImuSample& sample) override {
    std::lock_guard lock(mutex_);
    if (imu_.size() < imu_.capacity()) imu_.push_back(sample);
  }
  void on_battery(const sim::BatteryState& b) override {
    std::lock_guard lock(mutex_);
    if (battery_.size() < battery_.capacity()) battery_.push_back(b);
  }
  void on_tick(TimeNs sim_ns, const sim::VehicleState& v) override {
    std::lock_guard lock(mutex_);
    last_tick_ns_ = sim_ns;
    vehicle_ = v;
  }

  /// The sent scan with this frame id, if still kept. Call when the server has stopped.
  [[nodiscard]] const LidarScan* scan(std::uint32_t frame_id) const {
    for (const auto& s : scans_) {
      if (s.frame_id == frame_id && s.missing_columns == 0) return &s;
    }
    return nullptr;
  }
  [[nodiscard]] std::size_t scans_sent() const {
    std::lock_guard lock(mutex_);
    return scan_count_;
  }
  [[nodiscard]] const std::vector<ImuSample>& imu() const { return imu_; }
  [[nodiscard]] const std::vector<sim::BatteryState>& battery() const { return battery_; }
  [[nodiscard]] sim::VehicleState vehicle() const {
    std::lock_guard lock(mutex_);
    return vehicle_;
  }
  [[nodiscard]] TimeNs last_tick_ns() const {
    std::lock_guard lock(mutex_);
    return last_tick_ns_;
  }

 private:
  mutable std::mutex mutex_;
  std::array<LidarScan, kScans> scans_{};
  std::size_t scan_count_ = 0;
  std::vector<ImuSample> imu_;
  std::vector<sim::BatteryState> battery_;
  sim::VehicleState vehicle_;
  TimeNs last_tick_ns_ = 0;
};

/// The serve loop on a thread: started at construction, stopped (or waited for) at stop().
class ServerThread {
 public:
  explicit ServerThread(sim::WireServer& server) : server_(&server) {
    thread_ = std::thread([this] {
      server_->run(stop_);
      finished_.store(true);
    });
  }
  ~ServerThread() { stop(); }
  ServerThread(const ServerThread&) = delete;
  ServerThread& operator=(const ServerThread&) = delete;

  void stop() {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  /// Waits for a server with a duration to finish on its own.
  void join() {
    if (thread_.joinable()) thread_.join();
  }
  [[nodiscard]] bool finished() const { return finished_.load(); }

 private:
  sim::WireServer* server_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> finished_{false};
  std::thread thread_;
};

/// A quiet serve configuration: no status lines.
inline sim::ServeConfig quiet_config() {
  sim::ServeConfig c;
  c.status_period_ns = 0;
  c.status_out = nullptr;
  return c;
}

}  // namespace ballast::test
