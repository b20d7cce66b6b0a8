// `ballast-sim serve` → the VN-100 driver over a real pseudo-terminal: the driver opens the served pty by
// its symlink as it would open /dev/ttyS1, configures binary output register 75 by ASCII command, and the
// samples it delivers are the simulator's IMU samples (FLU/ENU back from the sensor's FRD/NED) at the
// configured 800 Hz / divisor.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "drivers/vn100/vn100_driver.hpp"
#include "serve_rig.hpp"

namespace ballast::test {
namespace {

namespace vn = drivers::vn100;

class SampleRecorder final : public vn::ImuSampleSink {
 public:
  SampleRecorder() { samples.reserve(4096); }
  void push_imu(const ImuSample& s) override {
    if (samples.size() < samples.capacity()) samples.push_back(s);
  }
  std::vector<ImuSample> samples;
};

TEST(ServeVn100, DriverConfiguresThePtyAndReceivesTheSimulatedSamples) {
  TempDir dir("serve-vn100");
  const auto link = dir.path() / "vn100";
  sim::ServeConfig config = quiet_config();
  config.vn100 = sim::ServeVn100{link};
  config.duration_ns = seconds_to_ns(0.8);
  RecordingObserver sent(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &sent);
  ASSERT_TRUE(server.ok()) << server.error().message;
  ASSERT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_EQ(std::filesystem::read_symlink(link).string(), server.value()->vn100_device());

  SampleRecorder received;
  auto driver = vn::Vn100Driver::open(link.string(), 921600, received);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  {
    ServerThread thread(*server.value());
    vn::BinaryOutputConfig c;
    c.rate_divisor = 4;  // 200 Hz
    c.common_fields = vn::kTimeStartup | vn::kQuaternion | vn::kAngularRate | vn::kAccel;
    const Status s = driver.value()->configure(c, 300 * kNsPerMs, 3);
    ASSERT_TRUE(s.ok()) << s.error().message;
    while (!thread.finished()) (void)driver.value()->poll(5 * kNsPerMs);
    thread.join();
    for (int i = 0; i < 10; ++i) (void)driver.value()->poll(5 * kNsPerMs);
  }
  const auto& got = received.samples;
  ASSERT_GE(got.size(), 100U) << "0.8 s at 200 Hz, after configuration";
  EXPECT_EQ(got.size(), server.value()->stats().vn100_packets) << "every packet written was parsed";
  EXPECT_EQ(driver.value()->parser_stats().bad_crc, 0U);
  EXPECT_EQ(driver.value()->parser_stats().garbage_bytes, 0U);
  EXPECT_EQ(server.value()->stats().vn100_bytes_discarded, 0U) << "the driver kept up: nothing flushed";

  std::size_t matched = 0;
  for (std::size_t k = 0; k < got.size(); ++k) {
    if (k > 0) {
      EXPECT_EQ(got[k].sensor_time_ns - got[k - 1].sensor_time_ns, 5U * kNsPerMs) << "800 Hz / 4";
    }
    for (const ImuSample& s : sent.imu()) {
      if (static_cast<std::uint64_t>(s.stamp_ns) != got[k].sensor_time_ns) continue;
      EXPECT_LT((got[k].gyro_flu_radps - s.gyro_flu_radps).norm(), 1e-6);
      EXPECT_LT((got[k].accel_flu_mps2 - s.accel_flu_mps2).norm(), 1e-5);
      ASSERT_TRUE(got[k].has_orientation);
      EXPECT_LT(got[k].orientation_enu_flu.angularDistance(s.orientation_enu_flu), 1e-5);
      ++matched;
      break;
    }
  }
  EXPECT_EQ(matched, got.size()) << "every received sample is a simulated one";
  // The robot hovers at yaw 0.3 rad (the scenario's start): the sensor's attitude says so too.
  const Eigen::Vector3d x_axis = got.back().orientation_enu_flu * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(x_axis.y(), x_axis.x()), 0.3, 1e-3);

  server.value().reset();
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << "the link goes with the server";
}

// Nobody reads the pty after configuring it: the server keeps serving (it never blocks on the pty) and
// counts what it had to discard, as a UART overrun loses bytes. A write that blocked would time out and
// lose its packet: at 800 Hz / 2 every simulated sample after the switch must have been written.
TEST(ServeVn100, UnreadPtyIsFlushedNotBlocking) {
  sim::ServeConfig config = quiet_config();
  config.vn100 = sim::ServeVn100{};
  config.duration_ns = seconds_to_ns(0.6);
  RecordingObserver sent(64, 1024);
  auto server = sim::WireServer::create(box_scenario(), config, &sent);
  ASSERT_TRUE(server.ok()) << server.error().message;
  SampleRecorder received;
  auto driver = vn::Vn100Driver::open(server.value()->vn100_device(), 921600, received);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  ServerThread thread(*server.value());
  vn::BinaryOutputConfig c;
  c.rate_divisor = 2;  // 400 Hz: every simulated sample
  c.common_fields = vn::kTimeStartup | vn::kQuaternion | vn::kAngularRate | vn::kAccel | vn::kMagPres | vn::kImu;
  const Status s = driver.value()->configure(c, 300 * kNsPerMs, 3);
  ASSERT_TRUE(s.ok()) << s.error().message;
  const TimeNs enabled_by_ns = sent.last_tick_ns();  // output was switched on before the echo came back
  thread.join();                                     // the driver reads nothing more
  std::size_t samples_after = 0;
  for (const ImuSample& m : sent.imu()) samples_after += m.stamp_ns > enabled_by_ns ? 1 : 0;
  const sim::ServeStats& st = server.value()->stats();
  ASSERT_GT(samples_after, 100U);
  EXPECT_GE(st.vn100_packets, samples_after) << "no packet lost to a blocked write";
  EXPECT_GT(st.vn100_bytes_discarded, 3072U);
}

}  // namespace
}  // namespace ballast::test
