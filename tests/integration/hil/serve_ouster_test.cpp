// `ballast-sim serve` → the Ouster driver over real UDP on the loopback interface: the simulated OS0-64's
// lidar packets (LEGACY and RNG19) and IMU packets, received by drivers/ouster (recvmmsg + scan assembler)
// and compared with what the simulator swept: ranges, signals, column stamps and XYZ equal to the sent
// scan, every return on a wall of the box, packets paced no faster than the sensor's column rate.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_driver.hpp"
#include "serve_rig.hpp"
#include "sim/serve_devices.hpp"

namespace ballast::test {
namespace {

namespace ouster = drivers::ouster;

/// A pool of pre-sized scans standing in for the rt scan Pool; keeps every published scan in order.
class ScanPool final : public ouster::ScanSink {
 public:
  static constexpr std::size_t kSize = 8;
  ScanPool(std::uint16_t rings, std::uint16_t columns) {
    for (auto& s : scans_) s.reset(rings, columns);
  }
  LidarScan* acquire_scan() override { return next_ < kSize ? &scans_[next_++] : nullptr; }
  void publish_scan(LidarScan& scan) override { published_[count_++] = &scan; }
  [[nodiscard]] std::size_t count() const { return count_; }
  [[nodiscard]] const LidarScan& published(std::size_t k) const { return *published_[k]; }

 private:
  std::array<LidarScan, kSize> scans_{};
  std::array<LidarScan*, kSize> published_{};
  std::size_t next_ = 0;
  std::size_t count_ = 0;
};

class ImuRecorder final : public ouster::ImuPacketSink {
 public:
  ImuRecorder() { samples.reserve(1024); }
  void push_imu(const ouster::OusterImuSample& s) override {
    if (samples.size() < samples.capacity()) samples.push_back(s);
  }
  std::vector<ouster::OusterImuSample> samples;
};

/// The sensor the server will describe, for opening the driver before the server exists (the server
/// needs the driver's ports): the same served_metadata_json the server uses.
ouster::SensorInfo served_info(const sim::Scenario& s, ouster::LidarProfile profile) {
  auto json = sim::served_metadata_json(s.lidar, profile, 7502, 7503);
  EXPECT_TRUE(json.ok()) << (json.ok() ? "" : json.error().message);
  auto info = ouster::parse_metadata(json.ok() ? *json : "", "served");
  EXPECT_TRUE(info.ok()) << (info.ok() ? "" : info.error().message);
  return info.ok() ? *info : ouster::SensorInfo{};
}

struct OusterRun {
  std::unique_ptr<ouster::OusterDriver> driver;
  std::unique_ptr<sim::WireServer> server;
  std::unique_ptr<RecordingObserver> sent;
  std::unique_ptr<ScanPool> received;
  ImuRecorder imu;
};

/// Serves `seconds` of the box scenario to a driver on the loopback interface and drains it.
void serve_to_driver(OusterRun& run, ouster::LidarProfile profile, double seconds) {
  const sim::Scenario scenario = box_scenario();
  const ouster::SensorInfo info = served_info(scenario, profile);
  ASSERT_EQ(info.columns_per_frame, 1024);
  run.received = std::make_unique<ScanPool>(info.beams, info.columns_per_frame);
  ouster::OusterDriverConfig dc;
  dc.bind_address = "127.0.0.1";
  dc.lidar_port = 0;
  dc.imu_port = 0;
  // No partial-scan flush on silence: in a sanitizer build the simulator sweeps slower than real time
  // (time slips) and a pause between two packets must not split a frame; every column still goes out.
  dc.silence_flush_ns = 60 * kNsPerS;
  auto driver = ouster::OusterDriver::open(info, dc, *run.received, &run.imu);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  run.driver = std::move(driver).value();

  sim::ServeConfig config = quiet_config();
  sim::ServeOuster o;
  o.lidar_destination = sim::parse_host_port("127.0.0.1:" + std::to_string(run.driver->lidar_port())).value();
  o.imu_port = run.driver->imu_port();
  o.profile = profile;
  config.ouster = o;
  config.duration_ns = seconds_to_ns(seconds);
  run.sent = std::make_unique<RecordingObserver>(info.beams, info.columns_per_frame);
  auto server = sim::WireServer::create(scenario, config, run.sent.get());
  ASSERT_TRUE(server.ok()) << server.error().message;
  run.server = std::move(server).value();
  ASSERT_NE(run.server->ouster_info(), nullptr);
  EXPECT_EQ(run.server->ouster_info()->profile, profile);
  EXPECT_EQ(run.server->ouster_info()->udp_port_lidar, run.driver->lidar_port());

  ServerThread thread(*run.server);
  while (!thread.finished()) (void)run.driver->poll(5 * kNsPerMs);  // the receive task
  thread.join();
  for (int i = 0; i < 20; ++i) (void)run.driver->poll(5 * kNsPerMs);  // what is still in flight
}

void expect_received_as_sent(const OusterRun& run, ouster::LidarProfile profile) {
  const sim::ServeStats& st = run.server->stats();
  ASSERT_GE(st.scans, 3U);
  EXPECT_EQ(st.udp_send_failures, 0U);
  // Loopback UDP loses nothing while the receive buffer holds what a descheduled receiver has not read yet:
  // with the 8 MiB the driver asks for (SO_RCVBUFFORCE as root, else up to net.core.rmem_max) that is
  // 0.6 s of packets; the kernel default (208 KiB, 16 packets) may drop some on a loaded machine.
  if (run.driver->receive_buffer_bytes() >= (4 << 20)) {
    EXPECT_EQ(run.driver->stats().lidar_datagrams, st.lidar_packets) << "every packet sent arrived";
  } else {
    EXPECT_GE(run.driver->stats().lidar_datagrams, st.lidar_packets * 9 / 10);
  }
  EXPECT_EQ(run.driver->stats().imu_datagrams, st.ouster_imu_packets);
  const auto& as = run.driver->assembler().stats();
  EXPECT_EQ(as.packets_wrong_size + as.packets_bad_type + as.packets_late + as.columns_duplicate +
                as.columns_out_of_order + as.columns_invalid_status + as.columns_bad_measurement_id,
            0U);
  // The sensor's pacing: the run cannot have been faster than the simulated time it served.
  EXPECT_GE(st.wall_ns, st.sim_ns - 2 * kNsPerMs);

  ASSERT_GE(run.received->count(), 3U);
  for (std::size_t k = 0; k < run.received->count(); ++k) {
    const LidarScan& got = run.received->published(k);
    SCOPED_TRACE("frame " + std::to_string(got.frame_id));
    const LidarScan* want = run.sent->scan(got.frame_id);
    ASSERT_NE(want, nullptr) << "a received frame the server never finished";
    EXPECT_EQ(got.missing_columns, 0U);
    EXPECT_EQ(got.range_mm, want->range_mm);
    EXPECT_EQ(got.signal, want->signal);
    EXPECT_EQ(got.near_ir, want->near_ir);
    EXPECT_EQ(got.column_stamp_ns, want->column_stamp_ns);
    std::size_t reflectivity_mismatch = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      const std::uint16_t r = profile == ouster::LidarProfile::kLegacy
                                  ? want->reflectivity[i]
                                  : std::min<std::uint16_t>(want->reflectivity[i], 255);  // RNG19: 8 bits
      reflectivity_mismatch += got.reflectivity[i] != r ? 1 : 0;
    }
    EXPECT_EQ(reflectivity_mismatch, 0U);
    // The driver's XYZ table reproduces the simulator's points from the same millimetre ranges.
    double worst_m = 0;
    std::size_t returns = 0;
    for (std::size_t i = 0; i < got.size(); ++i) {
      if (want->range_mm[i] == 0) {
        EXPECT_TRUE(std::isnan(got.points_sensor[i].x()));
        continue;
      }
      ++returns;
      worst_m = std::max(worst_m, static_cast<double>((got.points_sensor[i] - want->points_sensor[i]).norm()));
    }
    EXPECT_GT(returns, got.size() * 9 / 10) << "inside a closed box nearly every beam returns";
    EXPECT_LT(worst_m, 1e-3) << "driver XYZ vs simulated XYZ";
  }
  // Column timing: the stamps advance at the column rate (100 ms / 1024 columns).
  const LidarScan& first = run.received->published(0);
  for (std::size_t c = 1; c < first.columns; ++c) {
    ASSERT_EQ(first.column_stamp_ns[c] - first.column_stamp_ns[0], static_cast<TimeNs>(c) * 100 * kNsPerMs / 1024);
  }
}

TEST(ServeOuster, DriverAssemblesLegacyScansAsSimulated) {
  OusterRun run;
  serve_to_driver(run, ouster::LidarProfile::kLegacy, 0.35);
  ASSERT_TRUE(run.server);
  expect_received_as_sent(run, ouster::LidarProfile::kLegacy);
}

TEST(ServeOuster, DriverAssemblesRng19ScansAsSimulated) {
  OusterRun run;
  serve_to_driver(run, ouster::LidarProfile::kRng19Rfl8Sig16Nir16, 0.35);
  ASSERT_TRUE(run.server);
  expect_received_as_sent(run, ouster::LidarProfile::kRng19Rfl8Sig16Nir16);
  EXPECT_EQ(run.driver->assembler().stats().packets_init_id_mismatch, 0U);
}

// The geometry, independently of the simulator's own numbers: the received points, placed in the world
// with the hovering robot's pose and the LiDAR mount, lie on the walls of the 4 × 3 × 3 m box.
TEST(ServeOuster, ReceivedPointsLieOnTheWallsOfTheBox) {
  OusterRun run;
  serve_to_driver(run, ouster::LidarProfile::kLegacy, 0.25);
  ASSERT_TRUE(run.server);
  ASSERT_GE(run.received->count(), 2U);
  const sim::Simulator& sim = run.server->simulator();
  const Pose world_sensor = sim.state().pose.compose(sim.lidar().body_to_sensor());
  EXPECT_LT((sim.state().pose.position - Eigen::Vector3d(2.0, 1.5, 1.2)).norm(), 0.01) << "the robot held its start";
  const LidarScan& scan = run.received->published(0);
  std::size_t on_wall = 0;
  std::size_t returns = 0;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    if (scan.range_mm[i] == 0) continue;
    ++returns;
    const Eigen::Vector3d p = world_sensor.transform(scan.points_sensor[i].cast<double>());
    const double to_wall = std::min({std::abs(p.x()), std::abs(p.x() - 4.0), std::abs(p.y()), std::abs(p.y() - 3.0),
                                     std::abs(p.z()), std::abs(p.z() - 3.0)});
    const bool inside = p.x() > -0.01 && p.x() < 4.01 && p.y() > -0.01 && p.y() < 3.01 && p.z() > -0.01 && p.z() < 3.01;
    on_wall += inside && to_wall < 0.01 ? 1 : 0;
  }
  ASSERT_GT(returns, 0U);
  EXPECT_GE(static_cast<double>(on_wall), 0.999 * static_cast<double>(returns));
}

// The Ouster IMU packets carry the simulated IMU samples at 100 Hz, rotated into the sensor frame.
TEST(ServeOuster, ImuPacketsCarryTheSimulatedSamplesAt100Hz) {
  OusterRun run;
  serve_to_driver(run, ouster::LidarProfile::kLegacy, 0.3);
  ASSERT_TRUE(run.server);
  const auto& got = run.imu.samples;
  ASSERT_GE(got.size(), 28U);
  EXPECT_EQ(got.size(), run.server->stats().ouster_imu_packets);
  const Pose mount = run.server->simulator().lidar().body_to_sensor();
  std::size_t matched = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    if (k > 0) {
      EXPECT_EQ(got[k].sys_timestamp_ns - got[k - 1].sys_timestamp_ns, 10U * kNsPerMs);
    }
    for (const ImuSample& s : run.sent->imu()) {
      if (static_cast<std::uint64_t>(s.stamp_ns) != got[k].sys_timestamp_ns) continue;
      const auto want = sim::ouster_imu_sample(s, mount);
      EXPECT_LT((got[k].accel_sensor_mps2 - want.accel_sensor_mps2).norm(), 1e-5);
      EXPECT_LT((got[k].gyro_sensor_radps - want.gyro_sensor_radps).norm(), 1e-6);
      ++matched;
      break;
    }
    // Hovering (after the first few milliseconds of the controller settling): the specific force is about
    // gravity, up.
    EXPECT_NEAR(got[k].accel_sensor_mps2.norm(), 9.80665, 0.15);
  }
  EXPECT_EQ(matched, got.size()) << "every IMU packet is one of the simulated samples";
}

// Same scenario, same seed: the same bytes on the wire, run after run.
TEST(ServeOuster, SameScenarioServesTheSameScans) {
  OusterRun a;
  serve_to_driver(a, ouster::LidarProfile::kLegacy, 0.25);
  OusterRun b;
  serve_to_driver(b, ouster::LidarProfile::kLegacy, 0.25);
  ASSERT_TRUE(a.server && b.server);
  ASSERT_GE(a.received->count(), 2U);
  ASSERT_GE(b.received->count(), 2U);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a.received->published(k).frame_id, b.received->published(k).frame_id);
    EXPECT_EQ(a.received->published(k).range_mm, b.received->published(k).range_mm);
    EXPECT_EQ(a.received->published(k).column_stamp_ns, b.received->published(k).column_stamp_ns);
  }
}

}  // namespace
}  // namespace ballast::test
