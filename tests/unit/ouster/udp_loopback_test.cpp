// The Ouster driver against its emulator over real UDP sockets on the loopback interface: the real
// 128-beam capture's lidar and IMU packets go out through one socket and come back as a scan and IMU
// samples, identical to what direct assembly of the same bytes gives.
#include <gtest/gtest.h>

#include "drivers/io/udp_socket.hpp"
#include "drivers/ouster/ouster_driver.hpp"
#include "pcap_records.hpp"
#include "scan_sinks.hpp"
#include "support/alloc_counter.hpp"
#include "support/paths.hpp"

namespace ballast::drivers::ouster {
namespace {

class CountingImuSink : public ImuPacketSink {
 public:
  void push_imu(const OusterImuSample& s) override {
    if (count < samples.size()) samples[count] = s;
    ++count;
  }
  std::array<OusterImuSample, 16> samples{};
  std::size_t count = 0;
};

TEST(OusterUdpLoopback, DriverReceivesTheEmulatedSensorLikeTheCapture) {
  const auto dir = test::shared_data_dir() / "ouster";
  auto info = load_metadata(dir / "OS-2-128-U1_v2.3.0_1024x10.json");
  ASSERT_TRUE(info.ok());
  const auto records = test::read_pcap_udp(dir / "OS-2-128-U1_v2.3.0_1024x10.pcap");

  // Reference: the same bytes assembled directly.
  test::FixedScanSink<1> reference(info->beams, info->columns_per_frame);
  ScanAssembler direct(*info, reference);
  for (const auto& r : records) {
    if (r.destination_port == info->udp_port_lidar) (void)direct.add_packet(r.payload);
  }
  ASSERT_EQ(reference.published(), 1U);

  OusterDriverConfig config;
  config.bind_address = "127.0.0.1";
  config.lidar_port = 0;  // ephemeral ports: tests run in parallel
  config.imu_port = 0;
  test::FixedScanSink<2> sink(info->beams, info->columns_per_frame);
  CountingImuSink imu;
  auto driver = OusterDriver::open(*info, config, sink, &imu);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  OusterDriver& d = *driver.value();
  EXPECT_GE(d.receive_buffer_bytes(), 208 * 1024) << "SO_RCVBUF should be enlarged (or at least the default)";

  auto sender = io::UdpSocket::open({"127.0.0.1", 0, 1 << 20, 1, 64});
  ASSERT_TRUE(sender.ok());
  auto lidar_dst = io::ipv4_address("127.0.0.1", d.lidar_port());
  auto imu_dst = io::ipv4_address("127.0.0.1", d.imu_port());
  ASSERT_TRUE(lidar_dst.ok() && imu_dst.ok());

  test::AllocationWindow window;
  std::size_t sent_imu = 0;
  for (const auto& r : records) {
    const bool is_lidar = r.destination_port == info->udp_port_lidar;
    ASSERT_TRUE(sender->send_to(r.payload, is_lidar ? *lidar_dst : *imu_dst));
    if (!is_lidar) ++sent_imu;
    (void)d.poll(0);  // drain as we go, like the receive task
  }
  for (int i = 0; i < 200 && (sink.published() == 0 || imu.count < sent_imu); ++i) (void)d.poll(10 * kNsPerMs);
  EXPECT_EQ(window.allocations(), 0U) << "the receive path allocated";

  ASSERT_EQ(sink.published(), 1U);
  EXPECT_EQ(imu.count, sent_imu);
  const LidarScan& got = *sink.last();
  const LidarScan& want = *reference.last();
  EXPECT_EQ(got.frame_id, want.frame_id);
  EXPECT_EQ(got.missing_columns, 0U);
  EXPECT_EQ(got.range_mm, want.range_mm);
  EXPECT_EQ(got.signal, want.signal);
  EXPECT_EQ(got.near_ir, want.near_ir);
  EXPECT_EQ(got.reflectivity, want.reflectivity);
  EXPECT_EQ(got.column_stamp_ns, want.column_stamp_ns);
  EXPECT_EQ(d.stats().lidar_datagrams, 64U);
  EXPECT_EQ(d.stats().truncated, 0U);
  EXPECT_GT(d.stats().last_lidar_receive_ns, 0);
  EXPECT_GT(imu.samples[0].receive_ns, 0) << "kernel receive timestamp";
}

TEST(OusterUdpLoopback, SilenceFlushesAPartialScan) {
  auto info = load_metadata(test::shared_data_dir() / "ouster" / "OS-1-32-G_v2.1.1_1024x10.json");
  ASSERT_TRUE(info.ok());
  const auto records = test::read_pcap_udp(test::shared_data_dir() / "ouster" / "OS-1-32-G_v2.1.1_1024x10.pcap");
  OusterDriverConfig config;
  config.bind_address = "127.0.0.1";
  config.lidar_port = 0;
  config.receive_imu = false;
  config.silence_flush_ns = 20 * kNsPerMs;
  test::FixedScanSink<2> sink(info->beams, info->columns_per_frame);
  auto driver = OusterDriver::open(*info, config, sink, nullptr);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  auto sender = io::UdpSocket::open({"127.0.0.1", 0, 1 << 20, 1, 64});
  ASSERT_TRUE(sender.ok());
  auto dst = io::ipv4_address("127.0.0.1", driver.value()->lidar_port());
  for (std::size_t k = 0; k < 40; ++k) ASSERT_TRUE(sender->send_to(records[k].payload, *dst));
  for (int i = 0; i < 100 && sink.published() == 0; ++i) (void)driver.value()->poll(5 * kNsPerMs);
  ASSERT_EQ(sink.published(), 1U);
  EXPECT_EQ(sink.last()->missing_columns, 24U * 16U);
}

}  // namespace
}  // namespace ballast::drivers::ouster
