// `ouster replay` into the live flight driver over UDP loopback, and record → replay → decode: the real
// capture comes back as the same frame either way.
#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "drivers/io/clock.hpp"
#include "drivers/io/udp_socket.hpp"
#include "drivers/ouster/ouster_driver.hpp"
#include "support/paths.hpp"
#include "unit/ouster/pcap_records.hpp"
#include "unit/ouster/scan_sinks.hpp"
#include "wire/ouster_capture.hpp"
#include "wire/udp_capture.hpp"
#include "wire_test_support.hpp"

namespace ballast::wire {
namespace {

namespace ouster = drivers::ouster;
using namespace test_support;

class CountingImu : public ouster::ImuPacketSink {
 public:
  void push_imu(const ouster::OusterImuSample& /*sample*/) override { ++count; }
  std::size_t count = 0;
};

std::vector<LidarScan> decode_frames(const std::filesystem::path& pcap, const ouster::SensorInfo& info,
                                     OusterPorts ports = {}) {
  std::vector<LidarScan> frames;
  OusterCaptureHandlers h;
  h.on_frame = [&](const LidarScan& s) { frames.push_back(s); };
  auto r = decode_ouster_pcap(pcap, info, ports, h);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error().message);
  return frames;
}

void expect_same_returns(const LidarScan& a, const LidarScan& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.missing_columns, b.missing_columns);
  EXPECT_EQ(a.range_mm, b.range_mm);
  EXPECT_EQ(a.reflectivity, b.reflectivity);
  EXPECT_EQ(a.signal, b.signal);
  EXPECT_EQ(a.near_ir, b.near_ir);
  EXPECT_EQ(a.column_stamp_ns, b.column_stamp_ns) << "sensor time stamps travel inside the packets";
}

sockaddr_in loopback(std::uint16_t port) { return drivers::io::ipv4_address("127.0.0.1", port).value(); }

TEST(OusterReplay, IntoTheLiveDriverDeliversTheSameFrameAsTheCapture) {
  auto info = ouster::load_metadata(metadata(kRng19128));
  ASSERT_TRUE(info.ok());
  const auto reference = decode_frames(capture(kRng19128), *info);
  ASSERT_EQ(reference.size(), 1U);

  ouster::OusterDriverConfig config;
  config.bind_address = "127.0.0.1";
  config.lidar_port = 0;
  config.imu_port = 0;
  ballast::test::FixedScanSink<2> sink(info->beams, info->columns_per_frame);
  CountingImu imu;
  auto driver = ouster::OusterDriver::open(*info, config, sink, &imu);
  ASSERT_TRUE(driver.ok()) << driver.error().message;

  ReplayOptions options;
  options.targets = {{info->udp_port_lidar, loopback(driver.value()->lidar_port())},
                     {info->udp_port_imu, loopback(driver.value()->imu_port())}};
  options.rate = 1.0;  // the capture's own timing: one frame in ~0.1 s
  Result<ReplayStats> stats = Error{"not run"};
  std::thread sender([&] { stats = replay_pcap(capture(kRng19128), options); });
  const TimeNs deadline = drivers::io::monotonic_now_ns() + 5 * kNsPerS;
  while (sink.published() == 0 && drivers::io::monotonic_now_ns() < deadline) (void)driver.value()->poll(20 * kNsPerMs);
  sender.join();
  for (int i = 0; i < 5; ++i) (void)driver.value()->poll(10 * kNsPerMs);  // IMU packets after the last lidar one
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_EQ(stats->datagrams_sent, 74U);
  EXPECT_EQ(stats->send_errors, 0U);
  // The capture spans ~98 ms; replayed at rate 1 it takes about as long (never less).
  EXPECT_GE(stats->elapsed_ns, stats->capture_span_ns);
  ASSERT_EQ(sink.published(), 1U);
  expect_same_returns(*sink.last(), reference[0]);
  EXPECT_EQ(imu.count, 10U);
}

TEST(OusterReplay, RecordReplayDecodeRoundTrips) {
  auto info = ouster::load_metadata(metadata(kLegacy32));
  ASSERT_TRUE(info.ok());
  ballast::test::TempDir dir("wire-record");
  const auto recorded = dir.path() / "recorded.pcap";

  RecordOptions record;
  record.bind_address = "127.0.0.1";
  record.ports = {0};
  record.max_datagrams = 64;
  std::atomic<std::uint16_t> port{0};
  std::atomic<bool> stop{false};
  record.stop = &stop;
  record.on_ready = [&](std::span<const std::uint16_t> ports) { port = ports[0]; };
  record.duration_ns = 10 * kNsPerS;  // a bound in case datagrams are lost
  Result<RecordStats> recorded_stats = Error{"not run"};
  std::thread recorder([&] { recorded_stats = record_udp(record, recorded); });
  const TimeNs deadline = drivers::io::monotonic_now_ns() + 5 * kNsPerS;
  while (port == 0 && drivers::io::monotonic_now_ns() < deadline) std::this_thread::yield();
  ASSERT_NE(port.load(), 0);

  ReplayOptions replay;
  replay.targets = {{7502, loopback(port)}};
  replay.rate = 1.0;
  auto sent = replay_pcap(capture(kLegacy32), replay);
  recorder.join();
  ASSERT_TRUE(sent.ok()) << sent.error().message;
  ASSERT_TRUE(recorded_stats.ok()) << recorded_stats.error().message;
  EXPECT_EQ(sent->datagrams_sent, 64U);
  EXPECT_EQ(recorded_stats->datagrams, 64U);

  // Byte for byte the same datagrams, in order.
  const auto original = ballast::test::read_pcap_udp(capture(kLegacy32));
  const auto copy = ballast::test::read_pcap_udp(recorded);
  ASSERT_EQ(copy.size(), original.size());
  for (std::size_t i = 0; i < copy.size(); ++i) {
    ASSERT_EQ(copy[i].payload, original[i].payload) << "datagram " << i;
    EXPECT_EQ(copy[i].destination_port, port.load());
  }
  OusterPorts ports;
  ports.lidar = port.load();
  const auto reference = decode_frames(capture(kLegacy32), *info);
  const auto frames = decode_frames(recorded, *info, ports);
  ASSERT_EQ(reference.size(), 1U);
  ASSERT_EQ(frames.size(), 1U);
  expect_same_returns(frames[0], reference[0]);
}

TEST(OusterReplay, LoopsAndSkipsPortsWithoutATarget) {
  auto receiver = drivers::io::UdpSocket::open({"127.0.0.1", 0, 4 << 20, 32, 65536});
  ASSERT_TRUE(receiver.ok());
  ReplayOptions replay;
  replay.targets = {{7503, loopback(receiver->local_port())}};  // only the IMU port of the RNG19 capture
  replay.rate = 0.0;
  replay.loop = true;
  replay.max_loops = 3;
  auto stats = replay_pcap(capture(kRng19128), replay);
  ASSERT_TRUE(stats.ok());
  EXPECT_EQ(stats->passes, 3U);
  EXPECT_EQ(stats->datagrams_sent, 30U);
  EXPECT_EQ(stats->other_ports, 3U * 64U);
  std::size_t received = 0;
  for (int i = 0; i < 20 && received < 30; ++i) received += receiver->receive(20 * kNsPerMs).size();
  EXPECT_EQ(received, 30U);
}

TEST(OusterReplay, ParsesHostPortAndRefusesBadOnes) {
  auto ok = parse_host_port("127.0.0.1:7502");
  ASSERT_TRUE(ok.ok());
  EXPECT_EQ(ntohs(ok->sin_port), 7502);
  EXPECT_TRUE(parse_host_port("localhost:1").ok());
  EXPECT_NE(parse_host_port("127.0.0.1").error().message.find("is not HOST:PORT"), std::string::npos);
  EXPECT_NE(parse_host_port("127.0.0.1:70000").error().message.find("port '70000'"), std::string::npos);
  EXPECT_NE(parse_host_port("sensor.local:7502").error().message.find("dotted IPv4"), std::string::npos);
}

}  // namespace
}  // namespace ballast::wire
