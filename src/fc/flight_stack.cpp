#include "fc/flight_stack.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>

#include <nlohmann/json.hpp>

#include "drivers/autopilot/byte_link.hpp"
#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/ouster/ouster_driver.hpp"
#include "drivers/vn100/vn100_driver.hpp"
#include "fc/deskew.hpp"
#include "fc/flight_messages.hpp"
#include "fc/realtime_check.hpp"
#include "fc/unix_can_transport.hpp"
#include "mission/guidance/path_follower.hpp"
#include "mission/map/octomap_io.hpp"
#include "rt/latest_value.hpp"
#include "rt/pool.hpp"
#include "rt/spsc_ring.hpp"

namespace ballast::fc {
namespace {

namespace ap = drivers::autopilot;
namespace ouster = drivers::ouster;
namespace vn = drivers::vn100;
namespace can = drivers::dronecan;

constexpr std::size_t kScanSlots = 4;  // one being filled, one queued, one being integrated, one spare
constexpr std::size_t kGyroRing = 1024;
constexpr std::size_t kOdometryRing = 256;
constexpr std::size_t kScansPerMappingRun = 2;  // bounded work per run; the ring holds the rest

// Single-writer counter: a load and a store, readable from any thread.
void bump(std::atomic<std::uint64_t>& counter, std::uint64_t by) noexcept {
  counter.store(counter.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}

std::string format_cpus(const std::vector<int>& cpus) {
  if (cpus.empty()) return "-";
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(cpus[i]);
    if (j > i) out += "-" + std::to_string(cpus[j]);
    i = j + 1;
  }
  return out;
}

std::string format(const char* fmt, auto... args) {
  char line[512];
  std::snprintf(line, sizeof(line), fmt, args...);
  return line;
}

// The executive's development-mode notice, kept so the stack writes one combined line.
std::mutex g_notice_mutex;
std::string g_executive_notice;
void record_executive_notice(std::string_view line) noexcept {
  std::lock_guard lock(g_notice_mutex);
  g_executive_notice.assign(line);
}

}  // namespace

// The flight counters (FlightCounters in the header), one single-writer atomic each.
enum Counter : std::size_t {
  kScansReceived,
  kScansIntegrated,
  kScansDeskewedWithImu,
  kScansRejected,
  kScansWithoutPose,
  kScansDroppedQueueFull,
  kReturnsIntegrated,
  kGyroSamples,
  kGyroDroppedQueueFull,
  kOdometrySamples,
  kSetpointsPublished,
  kOffboardRequests,
  kPathsStarted,
  kPathsRejected,
  kPathsCompleted,
  kFailsafeHolds,
  kLidarSilentEvents,
  kImuSilentEvents,
  kLinkLostEvents,
  kSnapshotsWritten,
  kSnapshotFailures,
  kCounterCount,
};
constexpr std::array<const char*, kCounterCount> kCounterNames = {
    "scans_received",          "scans_integrated",         "scans_deskewed_with_imu", "scans_rejected",
    "scans_without_pose",      "scans_dropped_queue_full", "returns_integrated",      "gyro_samples",
    "gyro_dropped_queue_full", "odometry_samples",         "setpoints_published",     "offboard_requests",
    "paths_started",           "paths_rejected",           "paths_completed",         "failsafe_holds",
    "lidar_silent_events",     "imu_silent_events",        "link_lost_events",        "snapshots_written",
    "snapshot_failures",
};

struct FlightStack::Impl {
  FlightConfig config;
  StackOptions options;
  std::filesystem::path data_dir;
  ouster::SensorInfo sensor;
  rt::CoreMap cores;
  std::vector<std::string> development_notes;  // what development mode runs without, beyond the executive's
  bool started = false;
  bool stopped = false;

  // ── between tasks (DESIGN §3) ──
  rt::Pool<LidarScan, kScanSlots> scan_pool;
  std::array<TimeNs, kScanSlots> scan_arrival_ns{};
  rt::SpscRing<rt::PoolHandle, kScanSlots> scan_ring;
  rt::SpscRing<GyroSample, kGyroRing> gyro_ring;
  rt::SpscRing<OdometrySample, kOdometryRing> odometry_ring;
  rt::LatestValue<OdometrySample> odometry;
  rt::LatestValue<SetpointSample> setpoint;
  rt::LatestValue<AutopilotStatus> autopilot_status;
  rt::LatestValue<HealthFlags> health;
  std::atomic<TimeNs> last_scan_ns{0};
  std::atomic<TimeNs> last_gyro_ns{0};
  std::atomic<int> phase{0};  // OffboardPhase, for autopilot_phase()

  // Path hand-off: the submitter fills `pending_path` while `path_ready` is false, guidance takes it.
  std::vector<mission::Waypoint> pending_path;
  std::size_t pending_count = 0;
  std::atomic<bool> path_ready{false};

  // Snapshot hand-off: logger requests, mapping copies the map, logger writes the copy.
  std::atomic<bool> snapshot_requested{false};
  std::atomic<bool> snapshot_ready{false};

  std::array<std::atomic<std::uint64_t>, kCounterCount> counters{};
  void bump(Counter c, std::uint64_t by = 1) noexcept { fc::bump(counters[c], by); }

  // ── devices ──
  std::unique_ptr<ouster::OusterDriver> lidar_driver;
  std::unique_ptr<vn::Vn100Driver> imu_driver;
  std::unique_ptr<ap::ByteLink> autopilot_link;
  std::unique_ptr<ap::AutopilotSession> session;
  std::unique_ptr<can::CanTransport> can_transport;
  std::unique_ptr<can::DroneCanNode> can_node;
  std::string lidar_endpoint, autopilot_endpoint, can_endpoint;

  // ── mapping and guidance state ──
  std::unique_ptr<map::VoxelMap> voxel_map;
  std::unique_ptr<map::VoxelMap> snapshot_map;
  std::vector<Eigen::Vector3f> deskewed;
  MotionHistory history;
  std::unique_ptr<mission::PathFollower> follower;

  // ── tasks ──
  struct LidarTask final : ouster::ScanSink, ouster::ImuPacketSink {
    Impl* s = nullptr;
    TimeNs now_ns = 0;
    bool feeds_gyro = false;  // the Ouster IMU is the deskew source (no VN-100)
    void run(TimeNs now) {
      now_ns = now;
      (void)s->lidar_driver->poll(0);
    }
    LidarScan* acquire_scan() override {
      const auto handle = s->scan_pool.acquire();
      return handle ? &s->scan_pool[*handle] : nullptr;
    }
    void publish_scan(LidarScan& scan) override {
      rt::PoolHandle handle;
      for (std::uint32_t i = 0; i < kScanSlots; ++i) {
        if (&s->scan_pool[rt::PoolHandle{i}] == &scan) handle.index = i;
      }
      if (!handle.valid()) return;
      s->bump(kScansReceived);
      s->scan_arrival_ns[handle.index] = now_ns;
      if (!s->scan_ring.try_push(handle)) {
        (void)s->scan_pool.release(handle);
        s->bump(kScansDroppedQueueFull);
        return;
      }
      s->last_scan_ns.store(now_ns, std::memory_order_release);
    }
    void push_imu(const ouster::OusterImuSample& sample) override {
      if (!feeds_gyro) return;
      // The Ouster IMU reports in the sensor frame; deskew wants the body frame.
      const Eigen::Vector3d w = s->config.lidar.body_to_lidar.orientation * sample.gyro_sensor_radps;
      GyroSample g{now_ns, {static_cast<float>(w.x()), static_cast<float>(w.y()), static_cast<float>(w.z())}};
      s->push_gyro(g);
    }
  } lidar_task;

  struct ImuTask final : vn::ImuSampleSink {
    Impl* s = nullptr;
    TimeNs now_ns = 0;
    bool lockstep = false;
    void run(TimeNs now) {
      now_ns = now;
      (void)s->imu_driver->poll(0);
    }
    void push_imu(const ImuSample& sample) override {
      // Serial reads are stamped with CLOCK_MONOTONIC, the executive's real-time clock; in lockstep the
      // executive's time is virtual, so the release time stands in.
      GyroSample g{lockstep ? now_ns : sample.stamp_ns,
                   {static_cast<float>(sample.gyro_flu_radps.x()), static_cast<float>(sample.gyro_flu_radps.y()),
                    static_cast<float>(sample.gyro_flu_radps.z())}};
      s->push_gyro(g);
    }
  } imu_task;

  void push_gyro(const GyroSample& g) {
    if (gyro_ring.try_push(g)) {
      bump(kGyroSamples);
      last_gyro_ns.store(g.stamp_ns, std::memory_order_release);
    } else {
      bump(kGyroDroppedQueueFull);
    }
  }

  struct AutopilotTask {
    Impl* s = nullptr;
    std::uint64_t setpoint_version = 0;
    bool offboard_requested = false;
    TimeNs retry_at_ns = 0;
    TimeNs last_position_ns = 0;
    void run(TimeNs now) {
      SetpointSample sp;
      const std::uint64_t version = s->setpoint.read(sp);
      if (version != setpoint_version && version > 0) {
        setpoint_version = version;
        ap::PositionSetpointEnu out;
        out.position_enu_m = {sp.position_enu_m[0], sp.position_enu_m[1], sp.position_enu_m[2]};
        out.yaw_enu_rad = sp.yaw_enu_rad;
        out.velocity_enu_mps = Eigen::Vector3d(sp.velocity_enu_mps[0], sp.velocity_enu_mps[1], sp.velocity_enu_mps[2]);
        out.acceleration_enu_mps2 =
            Eigen::Vector3d(sp.acceleration_enu_mps2[0], sp.acceleration_enu_mps2[1], sp.acceleration_enu_mps2[2]);
        out.yaw_rate_enu_radps = sp.yaw_rate_enu_radps;
        s->session->set_setpoint(out);
      }
      // The offboard sequence needs a streaming setpoint first (autopilot_session.hpp); after a failure
      // it is asked again every 5 s.
      if (s->config.autopilot.request_offboard && setpoint_version > 0) {
        const bool failed = s->session->phase() == ap::OffboardPhase::kFailed;
        if (!offboard_requested || (failed && now >= retry_at_ns)) {
          s->session->request_offboard();
          offboard_requested = true;
          retry_at_ns = now + 5 * kNsPerS;
          s->bump(kOffboardRequests);
        }
      }
      s->session->step(now);
      const ap::VehicleState& v = s->session->vehicle();
      if (v.position_ns != 0 && v.position_ns != last_position_ns) {
        last_position_ns = v.position_ns;
        OdometrySample o;
        o.stamp_ns = v.position_ns;
        o.position_enu_m = {v.position_enu_m.x(), v.position_enu_m.y(), v.position_enu_m.z()};
        o.velocity_enu_mps = {v.velocity_enu_mps.x(), v.velocity_enu_mps.y(), v.velocity_enu_mps.z()};
        const Eigen::Quaterniond q = v.orientation_enu_flu.normalized();
        o.orientation_wxyz = {q.w(), q.x(), q.y(), q.z()};
        s->odometry.publish(o);
        (void)s->odometry_ring.try_push(o);  // a full ring means mapping is behind: it keeps the newest it has
        s->bump(kOdometrySamples);
      }
      AutopilotStatus st;
      st.phase = static_cast<std::uint8_t>(s->session->phase());
      st.link_alive = s->session->link_alive(now);
      st.armed = v.armed;
      st.offboard = v.offboard;
      s->autopilot_status.publish(st);
      s->phase.store(st.phase, std::memory_order_relaxed);
    }
  } autopilot_task;

  struct DroneCanTask {
    Impl* s = nullptr;
    void run(TimeNs now) { s->can_node->step(now, 0); }
  } dronecan_task;

  struct GuidanceTask {
    Impl* s = nullptr;
    bool holding = false;
    bool following = false;
    void run(TimeNs now) {
      OdometrySample o;
      if (s->odometry.read(o) == 0) return;  // nothing to hold yet: no setpoint, no offboard
      const Pose pose = o.pose();
      if (!holding) {
        s->follower->hold(pose.position, pose.yaw_rad());
        holding = true;
      }
      AutopilotStatus st;
      (void)s->autopilot_status.read(st);
      HealthFlags h;
      (void)s->health.read(h);
      if (h.any() && following) {  // DESIGN §8: a sensor or the link failed: stop where we are
        s->follower->hold(pose.position, pose.yaw_rad());
        following = false;
        s->bump(kFailsafeHolds);
      }
      if (s->path_ready.load(std::memory_order_acquire) &&
          st.phase == static_cast<std::uint8_t>(ap::OffboardPhase::kActive) && !h.any()) {
        const Status ok = s->follower->set_path(std::span(s->pending_path.data(), s->pending_count), pose);
        s->path_ready.store(false, std::memory_order_release);
        if (ok.ok()) {
          following = true;
          s->bump(kPathsStarted);
        } else {
          s->bump(kPathsRejected);
        }
      }
      const mission::GuidanceSetpoint g = s->follower->update(now, pose);
      if (following && s->follower->finished()) {
        following = false;
        s->bump(kPathsCompleted);
      }
      SetpointSample sp;
      sp.stamp_ns = now;
      sp.position_enu_m = {g.position_enu_m.x(), g.position_enu_m.y(), g.position_enu_m.z()};
      sp.velocity_enu_mps = {g.velocity_enu_mps.x(), g.velocity_enu_mps.y(), g.velocity_enu_mps.z()};
      sp.acceleration_enu_mps2 = {g.acceleration_enu_mps2.x(), g.acceleration_enu_mps2.y(),
                                  g.acceleration_enu_mps2.z()};
      sp.yaw_enu_rad = g.yaw_rad;
      sp.yaw_rate_enu_radps = g.yaw_rate_radps;
      s->setpoint.publish(sp);
      s->bump(kSetpointsPublished);
    }
  } guidance_task;

  struct MappingTask {
    Impl* s = nullptr;
    void run(TimeNs /*now*/) {
      OdometrySample o;
      while (s->odometry_ring.try_pop(o)) s->history.push_odometry(o);
      GyroSample g;
      while (s->gyro_ring.try_pop(g)) s->history.push_gyro(g);
      if (s->snapshot_requested.load(std::memory_order_acquire) && !s->snapshot_ready.load(std::memory_order_acquire)) {
        if (s->snapshot_map->copy_from(*s->voxel_map).ok()) s->snapshot_ready.store(true, std::memory_order_release);
      }
      for (std::size_t k = 0; k < kScansPerMappingRun; ++k) {
        rt::PoolHandle handle;
        if (!s->scan_ring.try_pop(handle)) break;
        integrate(s->scan_pool[handle], s->scan_arrival_ns[handle.index]);
        (void)s->scan_pool.release(handle);
      }
    }
    void integrate(const LidarScan& scan, TimeNs arrival_ns) {
      const DeskewResult d = deskew_scan(scan, arrival_ns, s->history, s->config.lidar.body_to_lidar, s->deskewed);
      if (!d.ok) {
        s->bump(kScansWithoutPose);
        return;
      }
      const map::ScanStats stats =
          s->voxel_map->integrate_points(std::span(s->deskewed.data(), scan.size()), d.sensor_end_world, d.end_ns);
      if (!stats.ok()) {
        s->bump(kScansRejected);
        return;
      }
      s->bump(kScansIntegrated);
      if (d.used_gyro) s->bump(kScansDeskewedWithImu);
      s->bump(kReturnsIntegrated, stats.returns_integrated);
    }
  } mapping_task;

  struct HealthTask {
    Impl* s = nullptr;
    TimeNs first_ns = -1;
    HealthFlags last;
    void run(TimeNs now) {
      if (first_ns < 0) first_ns = now;
      HealthFlags h;
      const auto silent = [&](const std::atomic<TimeNs>& last_ns, TimeNs timeout_ns) {
        const TimeNs seen = last_ns.load(std::memory_order_acquire);
        return now - (seen == 0 ? first_ns : std::max(seen, first_ns)) > timeout_ns;
      };
      h.lidar_silent = silent(s->last_scan_ns, s->config.lidar.silence_timeout_ns);
      h.imu_silent = s->config.imu.enabled && silent(s->last_gyro_ns, s->config.imu.silence_timeout_ns);
      AutopilotStatus st;
      (void)s->autopilot_status.read(st);
      h.autopilot_link_lost = !st.link_alive && now - first_ns > s->config.autopilot.session.link_timeout_ns;
      if (h.lidar_silent && !last.lidar_silent) s->bump(kLidarSilentEvents);
      if (h.imu_silent && !last.imu_silent) s->bump(kImuSilentEvents);
      if (h.autopilot_link_lost && !last.autopilot_link_lost) s->bump(kLinkLostEvents);
      last = h;
      s->health.publish(h);
    }
  } health_task;

  struct LoggerTask {
    Impl* s = nullptr;
    TimeNs next_snapshot_ns = -1;
    void run(TimeNs now) {
      const TimeNs period = s->config.snapshot_period_ns;
      if (period <= 0) return;
      if (next_snapshot_ns < 0) next_snapshot_ns = now + period;
      if (now >= next_snapshot_ns && !s->snapshot_requested.load(std::memory_order_acquire)) {
        s->snapshot_requested.store(true, std::memory_order_release);
        next_snapshot_ns += period * ((now - next_snapshot_ns) / period + 1);
      }
      if (s->snapshot_ready.load(std::memory_order_acquire)) {
        // Off the real-time threads' path: this allocates (OctoMap) and writes files.
        if (s->write_map(*s->snapshot_map).ok()) {
          s->bump(kSnapshotsWritten);
        } else {
          s->bump(kSnapshotFailures);
        }
        (void)s->write_stats(/*include_drivers=*/false);
        // Clear the request first: mapping copies only while requested and not ready.
        s->snapshot_requested.store(false, std::memory_order_release);
        s->snapshot_ready.store(false, std::memory_order_release);
      }
    }
  } logger_task;

  std::unique_ptr<rt::VirtualClock> own_clock;
  std::unique_ptr<rt::Executive> executive;

  // Writes `m` as map.bt (through a temporary file and rename, so a reader never sees half a file).
  Status write_map(const map::VoxelMap& m) const {
    const std::filesystem::path final_path = data_dir / "map.bt";
    const std::filesystem::path tmp_path = data_dir / "map.bt.tmp";
    {
      std::ofstream out(tmp_path, std::ios::binary | std::ios::trunc);
      if (!out) return Error{tmp_path.string() + ": cannot open for writing"};
      if (Status s = map::write_octomap_binary(m, out); !s.ok())
        return Error{tmp_path.string() + ": " + s.error().message};
      out.flush();
      if (!out) return Error{tmp_path.string() + ": write failed"};
    }
    std::error_code ec;
    std::filesystem::rename(tmp_path, final_path, ec);
    if (ec) return Error{final_path.string() + ": rename failed: " + ec.message()};
    return {};
  }

  // Driver counters are plain integers their tasks write: included only once the tasks are stopped.
  Status write_stats(bool include_drivers) const;
  [[nodiscard]] FlightCounters read_counters() const {
    const auto at = [&](Counter k) { return counters[k].load(std::memory_order_relaxed); };
    FlightCounters c;
    c.scans_received = at(kScansReceived);
    c.scans_integrated = at(kScansIntegrated);
    c.scans_deskewed_with_imu = at(kScansDeskewedWithImu);
    c.scans_rejected = at(kScansRejected);
    c.scans_without_pose = at(kScansWithoutPose);
    c.scans_dropped_queue_full = at(kScansDroppedQueueFull);
    c.returns_integrated = at(kReturnsIntegrated);
    c.gyro_samples = at(kGyroSamples);
    c.gyro_dropped_queue_full = at(kGyroDroppedQueueFull);
    c.odometry_samples = at(kOdometrySamples);
    c.setpoints_published = at(kSetpointsPublished);
    c.offboard_requests = at(kOffboardRequests);
    c.paths_started = at(kPathsStarted);
    c.paths_rejected = at(kPathsRejected);
    c.paths_completed = at(kPathsCompleted);
    c.failsafe_holds = at(kFailsafeHolds);
    c.lidar_silent_events = at(kLidarSilentEvents);
    c.imu_silent_events = at(kImuSilentEvents);
    c.link_lost_events = at(kLinkLostEvents);
    c.snapshots_written = at(kSnapshotsWritten);
    c.snapshot_failures = at(kSnapshotFailures);
    return c;
  }
  [[nodiscard]] nlohmann::json stats_json(bool include_drivers) const;
};

// ── create ───────────────────────────────────────────────────────────────────────────────────────────

Result<std::unique_ptr<FlightStack>> FlightStack::create(const FlightConfig& config, const StackOptions& options) {
  const bool lockstep = options.clock_mode == rt::ClockMode::lockstep;
  if (lockstep && options.virtual_clock == nullptr) return Error{"flight stack: lockstep needs a virtual clock"};
  auto impl = std::make_unique<Impl>();
  Impl& s = *impl;
  s.config = config;
  s.options = options;
  s.data_dir = config.data_dir;

  // 1. Real-time permissions, before any device is opened (flight mode refuses without them).
  int max_priority = 1;
  for (const TaskRow& t : config.tasks) {
    if (t.enabled) max_priority = std::max(max_priority, t.priority);
  }
  if (!lockstep) {
    const std::vector<std::string> missing =
        missing_realtime(read_realtime_facts(), max_priority, config.realtime.lock_memory);
    if (!missing.empty() && !options.development) {
      std::string message = "flight mode refuses to start without real-time guarantees (or run with --dev):";
      for (const auto& m : missing) message += "\n  - " + m;
      return Error{message};
    }
  }
  // 2. Core classes: big = Cortex-A73, little = Cortex-A53 (from MIDR), or the configured lists.
  if (auto cores = rt::detect_core_map(config.cores); cores.ok()) {
    s.cores = std::move(cores.value());
  } else if (options.development || lockstep) {
    s.cores.source = "none: tasks are not pinned";
    if (!lockstep) s.development_notes.push_back("core classes: " + cores.error().message);
  } else {
    return Error{"cores: " + cores.error().message};
  }

  // 3. The data directory (map snapshots, statistics).
  std::error_code ec;
  std::filesystem::create_directories(s.data_dir, ec);
  if (ec || !std::filesystem::is_directory(s.data_dir)) {
    return Error{"data_dir " + s.data_dir.string() + ": cannot create: " + ec.message()};
  }

  // 4. The map, its snapshot copy, and the deskew buffer.
  auto sensor = ouster::load_metadata(config.lidar.metadata_file);
  if (!sensor) return Error{"lidar.metadata_file: " + sensor.error().message};
  s.sensor = std::move(sensor.value());
  map::MapConfig map_config = config.map;
  map_config.max_points_per_scan = static_cast<std::size_t>(s.sensor.beams) * s.sensor.columns_per_frame;
  auto voxel_map = map::VoxelMap::create(map_config);
  if (!voxel_map) return Error{"map: " + voxel_map.error().message};
  s.voxel_map = std::make_unique<map::VoxelMap>(std::move(voxel_map.value()));
  auto snapshot_map = map::VoxelMap::create(map_config);
  if (!snapshot_map) return Error{"map: " + snapshot_map.error().message};
  s.snapshot_map = std::make_unique<map::VoxelMap>(std::move(snapshot_map.value()));
  s.deskewed.assign(map_config.max_points_per_scan, Eigen::Vector3f::Zero());
  s.scan_pool.prepare_each([&](LidarScan& scan) { scan.reset(s.sensor.beams, s.sensor.columns_per_frame); });
  s.follower = std::make_unique<mission::PathFollower>(config.guidance);
  s.pending_path.resize(config.guidance.max_waypoints);

  // 5. The devices.
  s.lidar_task.s = &s;
  s.lidar_task.feeds_gyro = config.lidar.receive_imu && !config.imu.enabled;
  ouster::OusterDriverConfig lidar_config;
  lidar_config.bind_address = config.lidar.bind_address;
  lidar_config.lidar_port = config.lidar.lidar_port;
  lidar_config.imu_port = config.lidar.imu_port;
  lidar_config.receive_imu = config.lidar.receive_imu;
  auto lidar = ouster::OusterDriver::open(s.sensor, lidar_config, s.lidar_task, &s.lidar_task);
  if (!lidar) return Error{"lidar: " + lidar.error().message};
  s.lidar_driver = std::move(lidar.value());
  s.lidar_endpoint = config.lidar.bind_address + ":" + std::to_string(s.lidar_driver->lidar_port());

  s.imu_task.s = &s;
  s.imu_task.lockstep = lockstep;
  if (config.imu.enabled) {
    vn::BinaryOutputConfig output;
    output.rate_divisor = config.imu.rate_divisor;
    output.common_fields = vn::kTimeStartup | vn::kQuaternion | vn::kAngularRate | vn::kAccel;
    if (Status st = vn::check_output_config(output, config.imu.baud); !st.ok()) {
      return Error{"imu: " + st.error().message};
    }
    auto imu = vn::Vn100Driver::open(config.imu.device, config.imu.baud, s.imu_task);
    if (!imu) return Error{"imu: " + imu.error().message};
    s.imu_driver = std::move(imu.value());
    if (Status st = s.imu_driver->configure(output, config.imu.configure_timeout_ns); !st.ok()) {
      return Error{"imu " + config.imu.device + ": " + st.error().message};
    }
  }

  const AutopilotSection& apc = config.autopilot;
  if (apc.link == AutopilotLink::udp) {
    std::optional<sockaddr_in> remote;
    if (!apc.udp_remote_address.empty()) {
      auto address = drivers::io::ipv4_address(apc.udp_remote_address, apc.udp_remote_port);
      if (!address) return Error{"autopilot.udp.remote_address: " + address.error().message};
      remote = *address;
    }
    auto link = ap::UdpByteLink::open(apc.udp_bind_address, apc.udp_port, remote);
    if (!link) return Error{"autopilot: " + link.error().message};
    auto udp = std::make_unique<ap::UdpByteLink>(std::move(link.value()));
    s.autopilot_endpoint = "udp " + apc.udp_bind_address + ":" + std::to_string(udp->local_port()) + " -> " +
                           (remote ? apc.udp_remote_address + ":" + std::to_string(apc.udp_remote_port)
                                   : std::string("whoever sends first"));
    s.autopilot_link = std::move(udp);
  } else {
    auto port = drivers::io::SerialPort::open(apc.serial_device, apc.serial_baud);
    if (!port) return Error{"autopilot: " + port.error().message};
    s.autopilot_link = std::make_unique<ap::SerialByteLink>(std::move(port.value()));
    s.autopilot_endpoint = "serial " + apc.serial_device + " @ " + std::to_string(apc.serial_baud) + " baud";
  }
  s.session = std::make_unique<ap::AutopilotSession>(apc.session, *s.autopilot_link);
  s.autopilot_task.s = &s;

  s.dronecan_task.s = &s;
  if (config.dronecan.enabled) {
    if (!config.dronecan.interface.empty()) {
      auto t = can::SocketCanTransport::open(config.dronecan.interface);
      if (!t) return Error{"dronecan: " + t.error().message};
      s.can_transport = std::make_unique<can::SocketCanTransport>(std::move(t.value()));
      s.can_endpoint = "SocketCAN " + config.dronecan.interface;
    } else {
      auto t = UnixSocketCanTransport::connect(config.dronecan.local_socket);
      if (!t) return Error{"dronecan: " + t.error().message};
      s.can_transport = std::make_unique<UnixSocketCanTransport>(std::move(t.value()));
      s.can_endpoint = "local socket " + config.dronecan.local_socket;
    }
    can::NodeConfig node;
    node.node_id = config.dronecan.node_id;
    s.can_node = std::make_unique<can::DroneCanNode>(node, *s.can_transport);
  }
  s.guidance_task.s = &s;
  s.mapping_task.s = &s;
  s.health_task.s = &s;
  s.logger_task.s = &s;

  // 6. The task table and the executive.
  std::vector<rt::TaskSpec> table;
  for (const TaskRow& t : config.tasks) {
    if (!t.enabled) continue;
    const rt::TaskRef ref = [&]() -> rt::TaskRef {
      switch (t.id) {
        case TaskId::lidar:
          return s.lidar_task;
        case TaskId::imu:
          return s.imu_task;
        case TaskId::autopilot:
          return s.autopilot_task;
        case TaskId::dronecan:
          return s.dronecan_task;
        case TaskId::guidance:
          return s.guidance_task;
        case TaskId::mapping:
          return s.mapping_task;
        case TaskId::health:
          return s.health_task;
        case TaskId::logger:
          break;
      }
      return s.logger_task;
    }();
    table.push_back(
        {to_string(t.id), ref, rt::Rate::hz(t.rate_hz), t.core_class, t.priority, t.budget_us, t.max_periods});
  }
  rt::ExecutiveConfig exec;
  exec.base_period_ns = config.realtime.base_period_ns;
  exec.clock_mode = options.clock_mode;
  exec.virtual_clock = options.virtual_clock;
  exec.realtime_mode = options.development ? rt::RealtimeMode::development : rt::RealtimeMode::flight;
  exec.cores = s.cores;
  exec.lock_memory = config.realtime.lock_memory;
  exec.thread_stack_bytes = config.realtime.thread_stack_bytes;
  exec.prefault_stack_bytes = config.realtime.prefault_stack_bytes;
  exec.notice = &record_executive_notice;
  auto executive = rt::Executive::create(exec, table);
  if (!executive) return Error{"tasks: " + executive.error().message};
  s.executive = std::move(executive.value());
  return std::unique_ptr<FlightStack>(new FlightStack(std::move(impl)));
}

FlightStack::FlightStack(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

FlightStack::~FlightStack() {
  if (impl_ && impl_->started && !impl_->stopped) (void)stop();
}

Status FlightStack::start() {
  Impl& s = *impl_;
  if (s.started) return Error{"flight stack: already started"};
  {
    std::lock_guard lock(g_notice_mutex);
    g_executive_notice.clear();
  }
  if (rt::Status st = s.executive->start(); !st.ok()) return Error{st.error().message};
  s.started = true;
  if (s.options.development && s.options.clock_mode == rt::ClockMode::real_time) {
    std::vector<std::string> without = s.development_notes;
    for (const auto& m : s.executive->missing_realtime()) without.push_back(m);
    if (!without.empty()) {
      std::string line = "ballast-fc: development mode (--dev): running without real-time guarantees, not for flight:";
      for (const auto& m : without) line += " [" + m + "]";
      if (s.options.notice != nullptr) {
        s.options.notice(line);
      } else {
        rt::write_notice_to_stderr(line);
      }
    }
  }
  return {};
}

Status FlightStack::stop() {
  Impl& s = *impl_;
  if (!s.started || s.stopped) return {};
  s.executive->stop();
  s.stopped = true;
  // The threads are joined: the live map is ours to read.
  Status map_status = s.write_map(*s.voxel_map);
  if (map_status.ok()) {
    s.bump(kSnapshotsWritten);
  } else {
    s.bump(kSnapshotFailures);
  }
  Status stats_status = s.write_stats(/*include_drivers=*/true);
  if (!map_status.ok()) return map_status;
  return stats_status;
}

bool FlightStack::submit_path(std::span<const mission::Waypoint> path) {
  Impl& s = *impl_;
  if (path.empty() || path.size() > s.pending_path.size() || s.path_ready.load(std::memory_order_acquire)) return false;
  std::copy(path.begin(), path.end(), s.pending_path.begin());
  s.pending_count = path.size();
  s.path_ready.store(true, std::memory_order_release);
  return true;
}

FlightCounters FlightStack::counters() const { return impl_->read_counters(); }
const rt::Executive& FlightStack::executive() const { return *impl_->executive; }
rt::Executive& FlightStack::executive() { return *impl_->executive; }
ap::OffboardPhase FlightStack::autopilot_phase() const {
  return static_cast<ap::OffboardPhase>(impl_->phase.load(std::memory_order_relaxed));
}
std::uint16_t FlightStack::lidar_port() const { return impl_->lidar_driver->lidar_port(); }
std::uint16_t FlightStack::autopilot_udp_port() const {
  const auto* udp = dynamic_cast<const ap::UdpByteLink*>(impl_->autopilot_link.get());
  return udp != nullptr ? udp->local_port() : 0;
}
const map::VoxelMap& FlightStack::map() const { return *impl_->voxel_map; }
const std::filesystem::path& FlightStack::data_dir() const { return impl_->data_dir; }

// ── reports ──────────────────────────────────────────────────────────────────────────────────────────

std::string FlightStack::startup_report() const {
  const Impl& s = *impl_;
  const FlightConfig& c = s.config;
  const rt::Executive& e = *s.executive;
  std::string out = "ballast-fc start-up report\n";
  const auto row = [&](const char* key, const std::string& value) {
    out += format("  %-11s %s\n", key, value.c_str());
  };
  row("config", c.source);
  row("mode", s.options.development ? "development (--dev): real-time refusals are tolerated, not for flight"
                                    : "flight: every real-time permission is required");
  row("clock", s.options.clock_mode == rt::ClockMode::lockstep
                   ? "lockstep (virtual time)"
                   : format("real-time, CLOCK_MONOTONIC, base tick %lld us",
                            static_cast<long long>(c.realtime.base_period_ns / kNsPerUs)));
  row("cores", s.cores.big.empty() && s.cores.little.empty() ? s.cores.source : s.cores.describe());
  row("mlockall", !c.realtime.lock_memory                           ? "not requested (realtime.lock_memory: false)"
                  : s.options.clock_mode == rt::ClockMode::lockstep ? "not used in lockstep"
                                                                    : "requested (MCL_CURRENT | MCL_FUTURE)");
  if (s.options.clock_mode == rt::ClockMode::real_time) {
    if (e.realtime_granted() && s.development_notes.empty()) {
      row("real-time", "granted: memory lock, SCHED_FIFO priorities and CPU pinning as in the table below");
    } else {
      for (const auto& m : s.development_notes) row("real-time", "MISSING " + m);
      for (const auto& m : e.missing_realtime()) row("real-time", "MISSING " + m);
    }
  }
  row("lidar", format("%s (sn %s, fw %s), %u x %u @ %u Hz, %s, udp %s, Ouster IMU %s", s.sensor.product_line.c_str(),
                      s.sensor.serial_number.c_str(), s.sensor.firmware.c_str(), s.sensor.beams,
                      s.sensor.columns_per_frame, s.sensor.frequency_hz, ouster::to_string(s.sensor.profile),
                      s.lidar_endpoint.c_str(), c.lidar.receive_imu ? "on" : "off"));
  row("imu", c.imu.enabled ? format("VN-100 on %s @ %u baud, %.0f Hz (divisor %u)", c.imu.device.c_str(), c.imu.baud,
                                    800.0 / c.imu.rate_divisor, c.imu.rate_divisor)
                           : std::string("disabled (imu.enabled: false)"));
  row("autopilot", format("MAVLink 2, %s, setpoints %.0f Hz, offboard %s", s.autopilot_endpoint.c_str(),
                          1e9 / static_cast<double>(c.autopilot.session.setpoint_period_ns),
                          c.autopilot.request_offboard ? "requested at start" : "on request only"));
  row("dronecan",
      c.dronecan.enabled ? format("%s, node %u", s.can_endpoint.c_str(), c.dronecan.node_id) : std::string("disabled"));
  row("map",
      format("%.3f m voxels, %zu voxels, %.1f MB (x2 with the snapshot copy), world [%.1f %.1f %.1f]..[%.1f "
             "%.1f %.1f] m + %.2f m margin",
             c.map.resolution_m, s.voxel_map->voxel_count(), static_cast<double>(s.voxel_map->memory_bytes()) / 1e6,
             c.map.bounds_world.min_m.x(), c.map.bounds_world.min_m.y(), c.map.bounds_world.min_m.z(),
             c.map.bounds_world.max_m.x(), c.map.bounds_world.max_m.y(), c.map.bounds_world.max_m.z(), c.map.margin_m));
  row("buffers",
      format("%zu scans of %u x %u points; rings: scans %zu, gyro %zu, odometry %zu; path %zu waypoints", kScanSlots,
             s.sensor.beams, s.sensor.columns_per_frame, kScanSlots, kGyroRing, kOdometryRing, s.pending_path.size()));
  row("data", s.data_dir.string() +
                  (c.snapshot_period_ns > 0
                       ? format(": map.bt every %.0f s and at stop, stats.json with each snapshot and at stop",
                                1e-9 * static_cast<double>(c.snapshot_period_ns))
                       : std::string(": map.bt and stats.json at stop")));
  row("guidance", format("holds its first odometry position until a path is given; %.2f m/s nominal",
                         c.guidance.nominal_speed_mps));
  out += "  task table:\n";
  out += format("    %-10s %8s %6s %-6s %-8s %4s %10s %11s\n", "task", "rate_hz", "group", "core", "cpus", "prio",
                "budget_us", "max_periods");
  for (std::size_t i = 0; i < e.task_count(); ++i) {
    const std::size_t g = e.group_of_task(i);
    const rt::GroupInfo info = e.group_info(g);
    out += format("    %-10s %8.2f %6zu %-6s %-8s %4d %10lld %11u\n", std::string(e.task_name(i)).c_str(),
                  1e9 / static_cast<double>(info.period_ns), g, std::string(rt::to_string(info.core_class)).c_str(),
                  format_cpus(s.cores.cpus(info.core_class)).c_str(), info.priority,
                  static_cast<long long>(e.task_budget_ns(i) / kNsPerUs), info.max_periods);
  }
  for (const TaskRow& t : c.tasks) {
    if (!t.enabled) out += format("    %-10s disabled (its device is off)\n", std::string(to_string(t.id)).c_str());
  }
  return out;
}

nlohmann::json FlightStack::Impl::stats_json(bool include_drivers) const {
  nlohmann::json j;
  const rt::Executive& e = *executive;
  nlohmann::json tasks = nlohmann::json::array();
  for (std::size_t i = 0; i < e.task_count(); ++i) {
    const rt::TaskStatsSnapshot t = e.task_stats(i);
    tasks.push_back({{"name", std::string(e.task_name(i))},
                     {"group", e.group_of_task(i)},
                     {"runs", t.runs},
                     {"exec_min_us", static_cast<double>(t.exec_min_ns) / 1e3},
                     {"exec_mean_us", static_cast<double>(t.exec_mean_ns()) / 1e3},
                     {"exec_max_us", static_cast<double>(t.exec_max_ns) / 1e3},
                     {"budget_us", e.task_budget_ns(i) / kNsPerUs},
                     {"overruns", t.overruns},
                     {"slips", t.slips},
                     {"jitter_max_us", static_cast<double>(t.jitter_max_ns) / 1e3},
                     {"jitter_p99_upper_us", t.jitter_quantile_upper_us(0.99)}});
  }
  j["tasks"] = tasks;
  nlohmann::json groups = nlohmann::json::array();
  for (std::size_t g = 0; g < e.group_count(); ++g) {
    const rt::GroupStatsSnapshot gs = e.group_stats(g);
    groups.push_back({{"group", g},
                      {"cycles", gs.cycles},
                      {"slips", gs.slips},
                      {"skipped_releases", gs.skipped_releases},
                      {"cycle_max_us", static_cast<double>(gs.cycle_max_ns) / 1e3}});
  }
  j["groups"] = groups;
  nlohmann::json by_name;
  for (std::size_t k = 0; k < kCounterCount; ++k)
    by_name[kCounterNames[k]] = counters[k].load(std::memory_order_relaxed);
  j["counters"] = by_name;
  j["map"] = {{"resolution_m", config.map.resolution_m}, {"voxels", voxel_map->voxel_count()}};
  if (!include_drivers) return j;
  const ouster::ScanAssemblerStats& a = lidar_driver->assembler().stats();
  j["lidar"] = {{"datagrams", lidar_driver->stats().lidar_datagrams},
                {"truncated", lidar_driver->stats().truncated},
                {"packets", a.packets},
                {"packets_wrong_size", a.packets_wrong_size},
                {"packets_late", a.packets_late},
                {"scans_delivered", a.scans_delivered},
                {"scans_incomplete", a.scans_incomplete},
                {"missing_columns", a.missing_columns},
                {"frames_dropped_no_buffer", a.frames_dropped_no_buffer},
                {"columns_invalid_status", a.columns_invalid_status}};
  if (imu_driver) {
    const vn::Vn100ParserStats& p = imu_driver->parser_stats();
    j["imu"] = {{"bytes", imu_driver->stats().bytes},
                {"samples", imu_driver->stats().samples},
                {"packets", p.packets},
                {"bad_crc", p.bad_crc},
                {"garbage_bytes", p.garbage_bytes},
                {"read_errors", imu_driver->stats().read_errors},
                {"sensor_errors", imu_driver->stats().sensor_errors}};
  }
  const ap::SessionStats& ss = session->stats();
  j["autopilot"] = {{"phase", ap::to_string(session->phase())},   {"failure", session->failure()},
                    {"heartbeats_sent", ss.heartbeats_sent},      {"setpoints_sent", ss.setpoints_sent},
                    {"commands_sent", ss.commands_sent},          {"acks_received", ss.acks_received},
                    {"write_failures", ss.write_failures},        {"frames", session->parser_stats().frames},
                    {"bad_crc", session->parser_stats().bad_crc}, {"armed", session->vehicle().armed},
                    {"offboard", session->vehicle().offboard}};
  if (can_node) {
    j["dronecan"] = {{"node_status_sent", can_node->stats().node_status_sent},
                     {"battery_infos", can_node->stats().battery_infos},
                     {"esc_statuses", can_node->stats().esc_statuses},
                     {"decode_errors", can_node->stats().decode_errors},
                     {"bad_crc", can_node->reassembler_stats().bad_crc}};
  }
  return j;
}

Status FlightStack::Impl::write_stats(bool include_drivers) const {
  const std::filesystem::path final_path = data_dir / "stats.json";
  const std::filesystem::path tmp_path = data_dir / "stats.json.tmp";
  {
    std::ofstream out(tmp_path, std::ios::trunc);
    if (!out) return Error{tmp_path.string() + ": cannot open for writing"};
    out << stats_json(include_drivers).dump(2) << "\n";
    if (!out) return Error{tmp_path.string() + ": write failed"};
  }
  std::error_code ec;
  std::filesystem::rename(tmp_path, final_path, ec);
  if (ec) return Error{final_path.string() + ": rename failed: " + ec.message()};
  return {};
}

std::string FlightStack::statistics_json() const { return impl_->stats_json(impl_->stopped).dump(2); }

std::string FlightStack::statistics_report() const {
  const Impl& s = *impl_;
  std::string out = "ballast-fc statistics\n" + s.executive->report();
  const FlightCounters c = s.read_counters();
  out += format(
      "scans: received %llu, integrated %llu (IMU deskew %llu), rejected %llu, no pose %llu, queue full %llu; "
      "returns %llu\n",
      static_cast<unsigned long long>(c.scans_received), static_cast<unsigned long long>(c.scans_integrated),
      static_cast<unsigned long long>(c.scans_deskewed_with_imu), static_cast<unsigned long long>(c.scans_rejected),
      static_cast<unsigned long long>(c.scans_without_pose),
      static_cast<unsigned long long>(c.scans_dropped_queue_full),
      static_cast<unsigned long long>(c.returns_integrated));
  out += format("imu: gyro samples %llu (queue full %llu); odometry samples %llu\n",
                static_cast<unsigned long long>(c.gyro_samples),
                static_cast<unsigned long long>(c.gyro_dropped_queue_full),
                static_cast<unsigned long long>(c.odometry_samples));
  out += format("guidance: setpoints %llu, paths started %llu / completed %llu / rejected %llu, failsafe holds %llu\n",
                static_cast<unsigned long long>(c.setpoints_published),
                static_cast<unsigned long long>(c.paths_started), static_cast<unsigned long long>(c.paths_completed),
                static_cast<unsigned long long>(c.paths_rejected), static_cast<unsigned long long>(c.failsafe_holds));
  out += format("autopilot: phase %s%s%s, offboard requests %llu, setpoints sent %llu, link-lost events %llu\n",
                ap::to_string(s.session->phase()), *s.session->failure() != '\0' ? " — " : "", s.session->failure(),
                static_cast<unsigned long long>(c.offboard_requests),
                static_cast<unsigned long long>(s.session->stats().setpoints_sent),
                static_cast<unsigned long long>(c.link_lost_events));
  out += format("health: lidar-silent events %llu, imu-silent events %llu\n",
                static_cast<unsigned long long>(c.lidar_silent_events),
                static_cast<unsigned long long>(c.imu_silent_events));
  out += format("data: %llu map snapshots written (%llu failed) in %s\n",
                static_cast<unsigned long long>(c.snapshots_written),
                static_cast<unsigned long long>(c.snapshot_failures), s.data_dir.string().c_str());
  return out;
}

}  // namespace ballast::fc
