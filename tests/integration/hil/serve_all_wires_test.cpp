// Every wire at once, from one simulated state, as the HIL rig drives a flight computer: the Ouster (UDP),
// the VN-100 (pty), the autopilot (MAVLink/UDP) and the power module (DroneCAN, local bus), each received
// by its real driver. The two IMU wires carry the same simulated samples; after start-up neither the serve
// loop nor the drivers allocate.
#include <thread>

#include <gtest/gtest.h>

#include "drivers/autopilot/autopilot_session.hpp"
#include "drivers/autopilot/byte_link.hpp"
#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/io/clock.hpp"
#include "drivers/ouster/ouster_driver.hpp"
#include "drivers/vn100/vn100_driver.hpp"
#include "serve_rig.hpp"
#include "sim/serve_devices.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::test {
namespace {

namespace ouster = drivers::ouster;
namespace vn = drivers::vn100;

class RingScans final : public ouster::ScanSink {
 public:
  RingScans(std::uint16_t rings, std::uint16_t columns) {
    for (auto& s : scans_) s.reset(rings, columns);
  }
  LidarScan* acquire_scan() override { return &scans_[next_++ % scans_.size()]; }
  void publish_scan(LidarScan& scan) override { complete += scan.complete() ? 1 : 0; }
  std::size_t complete = 0;

 private:
  std::array<LidarScan, 3> scans_{};
  std::size_t next_ = 0;
};

class OusterImu final : public ouster::ImuPacketSink {
 public:
  OusterImu() { samples.reserve(512); }
  void push_imu(const ouster::OusterImuSample& s) override {
    if (samples.size() < samples.capacity()) samples.push_back(s);
  }
  std::vector<ouster::OusterImuSample> samples;
};

class Vn100Samples final : public vn::ImuSampleSink {
 public:
  Vn100Samples() { samples.reserve(1024); }
  void push_imu(const ImuSample& s) override {
    if (samples.size() < samples.capacity()) samples.push_back(s);
  }
  std::vector<ImuSample> samples;
};

TEST(ServeAllWires, DriversReceiveOneStateOnEveryWireWithoutAllocating) {
  TempDir dir("serve-all");
  const sim::Scenario scenario = box_scenario();
  auto json = sim::served_metadata_json(scenario.lidar, ouster::LidarProfile::kLegacy, 7502, 7503);
  ASSERT_TRUE(json.ok());
  auto info = ouster::parse_metadata(*json, "served");
  ASSERT_TRUE(info.ok());

  RingScans scans(info->beams, info->columns_per_frame);
  OusterImu ouster_imu;
  ouster::OusterDriverConfig odc;
  odc.bind_address = "127.0.0.1";
  odc.lidar_port = 0;
  odc.imu_port = 0;
  odc.silence_flush_ns = 60 * kNsPerS;  // see serve_ouster_test.cpp: slow builds must not split frames
  auto lidar = ouster::OusterDriver::open(*info, odc, scans, &ouster_imu);
  ASSERT_TRUE(lidar.ok()) << lidar.error().message;

  sim::ServeConfig config = quiet_config();
  sim::ServeOuster o;
  o.lidar_destination = sim::parse_host_port("127.0.0.1:" + std::to_string(lidar.value()->lidar_port())).value();
  o.imu_port = lidar.value()->imu_port();
  config.ouster = o;
  config.vn100 = sim::ServeVn100{};
  sim::ServeMavlink m;
  m.bind_address = "127.0.0.1";
  m.port = 0;
  config.mavlink = m;
  sim::ServeCan can;
  can.target = (dir.path() / "can.sock").string();
  config.can = can;
  RecordingObserver sent(info->beams, info->columns_per_frame);
  auto server = sim::WireServer::create(scenario, config, &sent);
  ASSERT_TRUE(server.ok()) << server.error().message;
  sim::WireServer& s = *server.value();

  Vn100Samples vn100_samples;
  auto imu = vn::Vn100Driver::open(s.vn100_device(), 921600, vn100_samples);
  ASSERT_TRUE(imu.ok()) << imu.error().message;
  auto remote = drivers::io::ipv4_address("127.0.0.1", s.mavlink_port());
  auto link = drivers::autopilot::UdpByteLink::open("127.0.0.1", 0, remote.value());
  ASSERT_TRUE(link.ok());
  drivers::autopilot::AutopilotSession session(drivers::autopilot::SessionConfig{}, link.value());
  drivers::autopilot::PositionSetpointEnu sp;
  sp.position_enu_m = Eigen::Vector3d(2.0, 1.5, 1.2);
  session.set_setpoint(sp);
  auto bus = drivers::dronecan::LocalCanTransport::connect(can.target);
  ASSERT_TRUE(bus.ok()) << bus.error().message;
  drivers::dronecan::DroneCanNode node(drivers::dronecan::NodeConfig{}, bus.value());

  std::uint64_t allocations = 0;
  {
    ServerThread thread(s);
    vn::BinaryOutputConfig c;
    c.rate_divisor = 2;  // 400 Hz: every simulated sample, so each Ouster IMU instant has its VN-100 twin
    const Status configured = imu.value()->configure(c, 300 * kNsPerMs, 3);
    ASSERT_TRUE(configured.ok()) << configured.error().message;
    // One receive loop for all four drivers, as the flight program's tasks would run them, until the
    // server has served `until_ns` of simulated time (a sanitizer build serves slower than real time).
    auto serve_drivers = [&](TimeNs until_ns) {
      const TimeNs t0 = drivers::io::monotonic_now_ns();
      while (sent.last_tick_ns() < until_ns && drivers::io::monotonic_now_ns() - t0 < 60 * kNsPerS) {
        (void)lidar.value()->poll(kNsPerMs);
        (void)imu.value()->poll(0);
        session.step(drivers::io::monotonic_now_ns());
        node.step(drivers::io::monotonic_now_ns(), 0);
      }
    };
    const TimeNs start_ns = sent.last_tick_ns();
    serve_drivers(start_ns + 300 * kNsPerMs);  // start-up: first scans, first telemetry
    AllocationWindow window;
    serve_drivers(start_ns + 900 * kNsPerMs);
    allocations = window.allocations();
    thread.stop();
  }
  EXPECT_EQ(allocations, 0U) << "after start-up neither the serve loop nor the drivers allocate";
  EXPECT_GE(scans.complete, 6U);
  EXPECT_GE(vn100_samples.samples.size(), 200U);
  EXPECT_GE(ouster_imu.samples.size(), 60U);
  EXPECT_GT(session.vehicle().position_ns, 0) << "LOCAL_POSITION_NED arrived";
  EXPECT_LT((session.vehicle().position_enu_m - s.simulator().state().pose.position).norm(), 0.01);
  EXPECT_GE(node.stats().battery_infos, 5U);

  // One state, two IMUs: where the VN-100 (FRD, 200 Hz) and the Ouster (sensor frame, 100 Hz) report the
  // same instant, they report the same sample, each in its own frame.
  const Eigen::Matrix3d body_from_sensor = s.simulator().lidar().body_to_sensor().orientation.toRotationMatrix();
  std::size_t common = 0;
  for (const auto& os : ouster_imu.samples) {
    for (const auto& vs : vn100_samples.samples) {
      if (vs.sensor_time_ns != os.sys_timestamp_ns) continue;
      EXPECT_LT((body_from_sensor * os.accel_sensor_mps2 - vs.accel_flu_mps2).norm(), 1e-4);
      EXPECT_LT((body_from_sensor * os.gyro_sensor_radps - vs.gyro_flu_radps).norm(), 1e-5);
      ++common;
    }
  }
  EXPECT_GE(common, 40U);
}

}  // namespace
}  // namespace ballast::test
