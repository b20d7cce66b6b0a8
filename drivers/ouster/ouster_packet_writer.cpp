#include "drivers/ouster/ouster_packet_writer.hpp"

#include <algorithm>
#include <cstring>
#include <numbers>

#include "drivers/io/bytes.hpp"
#include "drivers/ouster/xyz_lut.hpp"

namespace ballast::drivers::ouster {

using io::store_le;

PacketWriter::PacketWriter(const SensorInfo& info) : info_(info), layout_(PacketLayout::for_sensor(info)) {
  for (char c : info.serial_number) {
    if (c >= '0' && c <= '9') serial_number_ = serial_number_ * 10 + static_cast<std::uint64_t>(c - '0');
  }
  serial_number_ &= (1ULL << 40) - 1;
}

TimeNs PacketWriter::packet_period_ns() const {
  const TimeNs frame_ns = kNsPerS / (info_.frequency_hz == 0 ? 10 : info_.frequency_hz);
  return frame_ns * info_.columns_per_packet / info_.columns_per_frame;
}

std::size_t PacketWriter::write_lidar_packet(const LidarScan& scan, std::uint16_t first_column,
                                             std::span<std::uint8_t> out) const {
  if (out.size() < layout_.packet_bytes) return 0;
  if (scan.rings != info_.beams || scan.columns != info_.columns_per_frame ||
      scan.range_mm.size() != static_cast<std::size_t>(scan.rings) * scan.columns ||
      scan.column_valid.size() != scan.columns || scan.column_stamp_ns.size() != scan.columns) {
    return 0;
  }
  if (first_column % info_.columns_per_packet != 0 || first_column >= info_.columns_per_frame) return 0;
  std::uint8_t* p = out.data();
  std::memset(p, 0, layout_.packet_bytes);
  const auto frame_id = static_cast<std::uint16_t>(scan.frame_id & 0xFFFF);
  if (layout_.profile != LidarProfile::kLegacy) {
    store_le<std::uint16_t>(p, kRngPacketType);
    store_le<std::uint16_t>(p + 2, frame_id);
    const std::uint32_t init = info_.initialization_id & 0xFFFFFF;
    p[4] = static_cast<std::uint8_t>(init & 0xFF);
    p[5] = static_cast<std::uint8_t>((init >> 8) & 0xFF);
    p[6] = static_cast<std::uint8_t>((init >> 16) & 0xFF);
    for (int b = 0; b < 5; ++b) p[7 + b] = static_cast<std::uint8_t>((serial_number_ >> (8 * b)) & 0xFF);
  }
  const std::size_t columns = scan.columns;
  for (std::size_t k = 0; k < layout_.columns_per_packet; ++k) {
    const std::size_t m = first_column + k;
    std::uint8_t* c = p + layout_.packet_header_bytes + k * layout_.column_bytes;
    const bool valid = scan.column_valid[m] != 0;
    store_le<std::uint64_t>(c, static_cast<std::uint64_t>(scan.column_stamp_ns[m]));
    store_le<std::uint16_t>(c + 8, static_cast<std::uint16_t>(m));
    if (layout_.profile == LidarProfile::kLegacy) {
      store_le<std::uint16_t>(c + 10, frame_id);
      store_le<std::uint32_t>(c + 12, static_cast<std::uint32_t>(m * kEncoderTicksPerRevolution / columns));
      store_le<std::uint32_t>(c + layout_.column_header_bytes + layout_.beams * kChannelBytes,
                              valid ? 0xFFFFFFFFU : 0U);
    } else {
      store_le<std::uint16_t>(c + 10, valid ? 1 : 0);
    }
    if (!valid) continue;  // an invalid column carries zeros, as the sensor sends it
    for (std::size_t ring = 0; ring < layout_.beams; ++ring) {
      const std::size_t i = ring * columns + m;
      std::uint8_t* ch = c + layout_.column_header_bytes + ring * kChannelBytes;
      store_le<std::uint32_t>(ch, std::min(scan.range_mm[i], layout_.range_mask));
      if (layout_.profile == LidarProfile::kLegacy) {
        store_le<std::uint16_t>(ch + 4, scan.reflectivity[i]);
      } else {
        ch[4] = static_cast<std::uint8_t>(std::min<std::uint16_t>(scan.reflectivity[i], 255));
      }
      store_le<std::uint16_t>(ch + 6, scan.signal[i]);
      store_le<std::uint16_t>(ch + 8, scan.near_ir[i]);
    }
  }
  return layout_.packet_bytes;
}

std::size_t PacketWriter::write_imu_packet(const OusterImuSample& sample, std::span<std::uint8_t> out) const {
  if (out.size() < kImuPacketBytes) return 0;
  Eigen::Matrix3d r;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) r(row, col) = info_.imu_to_sensor[static_cast<std::size_t>(row * 4 + col)];
  }
  // The parser applies imu_to_sensor; the wire carries IMU-frame values, so undo the rotation here.
  const Eigen::Vector3d accel_g = r.transpose() * sample.accel_sensor_mps2 / kStandardGravityMps2;
  const Eigen::Vector3d gyro_dps = r.transpose() * sample.gyro_sensor_radps * (180.0 / std::numbers::pi);
  std::uint8_t* p = out.data();
  store_le<std::uint64_t>(p, sample.sys_timestamp_ns);
  store_le<std::uint64_t>(p + 8, sample.accel_timestamp_ns);
  store_le<std::uint64_t>(p + 16, sample.gyro_timestamp_ns);
  for (int i = 0; i < 3; ++i) {
    store_le<float>(p + 24 + 4 * i, static_cast<float>(accel_g(i)));
    store_le<float>(p + 36 + 4 * i, static_cast<float>(gyro_dps(i)));
  }
  return kImuPacketBytes;
}

}  // namespace ballast::drivers::ouster
