// The VN-100 driver against the emulator over a real pseudo-terminal (openpty): configuration by
// ASCII command and echo, then binary packets at the configured rate, compared sample by sample.
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include <gtest/gtest.h>

#include "drivers/io/pty.hpp"
#include "drivers/vn100/vn100_driver.hpp"
#include "hil/vn100_emulator.hpp"
#include "support/alloc_counter.hpp"

namespace ballast::drivers::vn100 {
namespace {

class RecordingSink : public ImuSampleSink {
 public:
  RecordingSink() { samples.reserve(4096); }
  void push_imu(const ImuSample& s) override {
    if (samples.size() < samples.capacity()) samples.push_back(s);
  }
  std::vector<ImuSample> samples;
};

struct Rig {
  std::unique_ptr<hil::Vn100Emulator> sensor;
  std::unique_ptr<Vn100Driver> driver;
  RecordingSink sink;
};

void make_rig(Rig& rig) {
  auto pty = io::open_pty();
  ASSERT_TRUE(pty.ok()) << pty.error().message;
  auto master = io::SerialPort::adopt(std::move(pty->master), "pty-master", 921600);
  ASSERT_TRUE(master.ok()) << master.error().message;
  // The driver opens the slave by name, as it would open /dev/ttyS1.
  auto driver = Vn100Driver::open(pty->slave_name, 921600, rig.sink);
  ASSERT_TRUE(driver.ok()) << driver.error().message;
  rig.sensor = std::make_unique<hil::Vn100Emulator>(std::move(master.value()));
  rig.driver = std::move(driver.value());
}

// configure() blocks waiting for the echo, so the emulator answers from a helper thread.
Status configure_with_sensor(Rig& rig, const BinaryOutputConfig& c, TimeNs timeout_ns, int attempts) {
  std::atomic<bool> done{false};
  std::thread sensor([&] {
    while (!done.load()) {
      rig.sensor->service_commands();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  Status s = rig.driver->configure(c, timeout_ns, attempts);
  done.store(true);
  sensor.join();
  return s;
}

Vn100Measurement measurement(int k) {
  Vn100Measurement m;
  const auto f = static_cast<float>(k);
  m.fields = kTimeStartup | kQuaternion | kAngularRate | kAccel;
  m.time_startup_ns = 1'000'000ULL * static_cast<std::uint64_t>(k);
  m.quaternion_xyzw = Eigen::Vector4f(0.0F, 0.0F, std::sin(0.01F * f), std::cos(0.01F * f));
  m.angular_rate_frd_radps = {0.001F * f, -0.002F * f, 0.5F};
  m.accel_frd_mps2 = {0.1F, -0.2F, -9.81F + 0.001F * f};
  return m;
}

TEST(Vn100PtyLoopback, ConfiguresThenReceivesEverySampleTheSensorSent) {
  Rig rig;
  make_rig(rig);
  ASSERT_TRUE(rig.driver);
  BinaryOutputConfig c;
  c.rate_divisor = 4;  // 200 Hz
  c.common_fields = kTimeStartup | kQuaternion | kAngularRate | kAccel;
  const Status s = configure_with_sensor(rig, c, 500 * kNsPerMs, 3);
  ASSERT_TRUE(s.ok()) << s.error().message;
  ASSERT_TRUE(rig.sensor->output_enabled());
  EXPECT_EQ(rig.sensor->output().rate_divisor, 4);
  EXPECT_EQ(rig.sensor->output().common_fields, c.common_fields);

  constexpr int kPackets = 400;
  test::AllocationWindow window;
  int sent = 0;
  for (TimeNs t = 0; sent < kPackets; t += kNsPerMs) {  // virtual time: 1 ms steps
    if (rig.sensor->step(t, measurement(sent))) ++sent;
    (void)rig.driver->poll(0);
  }
  for (int i = 0; i < 100 && rig.sink.samples.size() < kPackets; ++i) (void)rig.driver->poll(5 * kNsPerMs);
  EXPECT_EQ(window.allocations(), 0U) << "the receive path allocated";
  EXPECT_EQ(rig.sensor->packets_written(), static_cast<std::uint64_t>(kPackets)) << "200 Hz over 2 s of virtual time";

  ASSERT_EQ(rig.sink.samples.size(), static_cast<std::size_t>(kPackets));
  for (int k = 0; k < kPackets; ++k) {
    ImuSample want;
    ASSERT_TRUE(to_imu_sample(measurement(k), 0, want));
    const ImuSample& got = rig.sink.samples[static_cast<std::size_t>(k)];
    ASSERT_EQ(got.sensor_time_ns, want.sensor_time_ns) << k;
    ASSERT_EQ(got.gyro_flu_radps, want.gyro_flu_radps) << k;
    ASSERT_EQ(got.accel_flu_mps2, want.accel_flu_mps2) << k;
    ASSERT_NEAR(got.orientation_enu_flu.angularDistance(want.orientation_enu_flu), 0.0, 1e-9) << k;
    ASSERT_GT(got.stamp_ns, 0);
  }
  EXPECT_EQ(rig.driver->parser_stats().bad_crc, 0U);
}

TEST(Vn100PtyLoopback, CorruptBytesOnTheWireAreCountedAndSkipped) {
  Rig rig;
  make_rig(rig);
  ASSERT_TRUE(rig.driver);
  BinaryOutputConfig c;
  c.common_fields = kTimeStartup | kAccel | kAngularRate;
  ASSERT_TRUE(configure_with_sensor(rig, c, 500 * kNsPerMs, 3).ok());
  std::array<std::uint8_t, 64> corrupt{};
  const std::size_t n = write_common_packet(measurement(1), c.common_fields, corrupt);
  corrupt[n / 2] ^= 0x10;
  const std::uint8_t garbage[] = {0x00, 0xFA, 0x7E, 0x24, 0x99};
  rig.sensor->write_raw(garbage);
  rig.sensor->write_raw(std::span<const std::uint8_t>(corrupt.data(), n));
  (void)rig.sensor->emit(measurement(2));
  for (int i = 0; i < 50 && rig.driver->stats().samples < 1; ++i) (void)rig.driver->poll(5 * kNsPerMs);
  ASSERT_EQ(rig.sink.samples.size(), 1U);
  EXPECT_EQ(rig.sink.samples[0].sensor_time_ns, 2'000'000U);
  EXPECT_GE(rig.driver->parser_stats().bad_crc + rig.driver->parser_stats().bad_header +
                rig.driver->parser_stats().unsupported,
            1U);
}

TEST(Vn100PtyLoopback, RefusedWriteReportsTheSensorsErrorCode) {
  Rig rig;
  make_rig(rig);
  ASSERT_TRUE(rig.driver);
  rig.sensor->refuse_writes(12);
  const Status s = configure_with_sensor(rig, BinaryOutputConfig{}, 300 * kNsPerMs, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(s.error().message, "vn100: register 75 write refused: VNERR 12 (insufficient baud rate)");
}

TEST(Vn100PtyLoopback, SilentSensorTimesOutAfterTheRetries) {
  Rig rig;
  make_rig(rig);
  ASSERT_TRUE(rig.driver);
  rig.sensor->set_silent(true);
  const Status s = configure_with_sensor(rig, BinaryOutputConfig{}, 50 * kNsPerMs, 2);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("no answer to the register 75 write after 2 attempts of 50 ms"), std::string::npos)
      << s.error().message;
}

TEST(Vn100SerialPort, RejectsUnsupportedBaudAndMissingDevice) {
  auto bad = io::SerialPort::open("/dev/null", 1234);
  ASSERT_FALSE(bad.ok());
  auto missing = io::SerialPort::open("/dev/ttyBALLAST-NONE", 115200);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("/dev/ttyBALLAST-NONE: open failed"), std::string::npos);
  EXPECT_TRUE(io::is_supported_baud(921600));
  EXPECT_FALSE(io::is_supported_baud(1'000'000));
}

}  // namespace
}  // namespace ballast::drivers::vn100
