// Fuzz target: Ouster IMU packet decoding.
#include "drivers/ouster/ouster_packet_writer.hpp"
#include "fuzz_target.hpp"

using namespace ballast::drivers::ouster;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const SensorInfo info = [] {
    SensorInfo s;
    s.imu_to_sensor = {1, 0, 0, 6.253, 0, 1, 0, -11.775, 0, 0, 1, 7.645, 0, 0, 0, 1};
    return s;
  }();
  OusterImuSample sample;
  if (parse_imu_packet(std::span(data, size), info, sample)) {
    // A decoded sample is finite by contract.
    if (!sample.accel_sensor_mps2.allFinite() || !sample.gyro_sensor_radps.allFinite()) __builtin_trap();
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  SensorInfo info;
  OusterImuSample s;
  s.sys_timestamp_ns = 765719656040;
  s.accel_timestamp_ns = 765719870590;
  s.gyro_timestamp_ns = 765720093360;
  s.accel_sensor_mps2 = {0.08, 1.08, 10.01};
  s.gyro_sensor_radps = {0.003, 0.007, -0.008};
  std::vector<std::uint8_t> packet(kImuPacketBytes);
  (void)PacketWriter(info).write_imu_packet(s, packet);
  return {packet};
}
