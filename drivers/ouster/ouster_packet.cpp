#include "drivers/ouster/ouster_packet.hpp"

#include <cmath>
#include <numbers>

#include "drivers/io/bytes.hpp"
#include "drivers/ouster/xyz_lut.hpp"

namespace ballast::drivers::ouster {

using io::load_le;

PacketLayout PacketLayout::for_sensor(const SensorInfo& info) {
  PacketLayout l;
  l.profile = info.profile;
  l.beams = info.beams;
  l.columns_per_packet = info.columns_per_packet;
  if (info.profile == LidarProfile::kLegacy) {
    l.packet_header_bytes = 0;
    l.column_header_bytes = 16;
    l.column_footer_bytes = 4;
    l.packet_footer_bytes = 0;
    l.range_mask = 0xFFFFF;
  } else {
    l.packet_header_bytes = 32;
    l.column_header_bytes = 12;
    l.column_footer_bytes = 0;
    l.packet_footer_bytes = 32;
    l.range_mask = 0x7FFFF;
  }
  l.column_bytes = l.column_header_bytes + l.beams * kChannelBytes + l.column_footer_bytes;
  l.packet_bytes = l.packet_header_bytes + l.columns_per_packet * l.column_bytes + l.packet_footer_bytes;
  return l;
}

const char* to_string(PacketError error) {
  switch (error) {
    case PacketError::kNone:
      return "ok";
    case PacketError::kWrongSize:
      return "wrong packet size for the metadata's profile and beam count";
    case PacketError::kBadPacketType:
      return "packet_type is not 1 (lidar data)";
  }
  return "?";
}

PacketError LidarPacketView::check() const {
  if (bytes_.size() != layout_->packet_bytes) return PacketError::kWrongSize;
  if (layout_->profile != LidarProfile::kLegacy && load_le<std::uint16_t>(bytes_.data()) != kRngPacketType) {
    return PacketError::kBadPacketType;
  }
  return PacketError::kNone;
}

std::uint16_t LidarPacketView::packet_frame_id() const {
  return layout_->profile == LidarProfile::kLegacy ? 0 : load_le<std::uint16_t>(bytes_.data() + 2);
}

std::uint32_t LidarPacketView::init_id() const {
  return layout_->profile == LidarProfile::kLegacy ? 0 : io::load_le_u24(bytes_.data() + 4);
}

ColumnHeader LidarPacketView::column(std::size_t index, std::uint16_t columns_per_frame) const {
  const std::uint8_t* p = column_ptr(index);
  ColumnHeader h;
  h.timestamp_ns = load_le<std::uint64_t>(p);
  h.measurement_id = load_le<std::uint16_t>(p + 8);
  if (layout_->profile == LidarProfile::kLegacy) {
    h.frame_id = load_le<std::uint16_t>(p + 10);
    h.encoder_ticks = load_le<std::uint32_t>(p + 12);
    h.valid = load_le<std::uint32_t>(p + layout_->column_header_bytes + layout_->beams * kChannelBytes) == 0xFFFFFFFFU;
  } else {
    h.frame_id = packet_frame_id();
    h.valid = (load_le<std::uint16_t>(p + 10) & 0x1U) != 0;
    h.encoder_ticks = columns_per_frame == 0
                          ? 0
                          : static_cast<std::uint32_t>(static_cast<std::uint64_t>(h.measurement_id) *
                                                       kEncoderTicksPerRevolution / columns_per_frame);
  }
  return h;
}

ChannelData LidarPacketView::channel(std::size_t column_index, std::size_t ring) const {
  const std::uint8_t* p = column_ptr(column_index) + layout_->column_header_bytes + ring * kChannelBytes;
  ChannelData c;
  c.range_mm = load_le<std::uint32_t>(p) & layout_->range_mask;
  if (layout_->profile == LidarProfile::kLegacy) {
    c.reflectivity = load_le<std::uint16_t>(p + 4);
    c.signal = load_le<std::uint16_t>(p + 6);
    c.near_ir = load_le<std::uint16_t>(p + 8);
  } else {
    c.reflectivity = p[4];
    c.signal = load_le<std::uint16_t>(p + 6);
    c.near_ir = load_le<std::uint16_t>(p + 8);
  }
  return c;
}

bool parse_imu_packet(std::span<const std::uint8_t> bytes, const SensorInfo& info, OusterImuSample& out) {
  if (bytes.size() != kImuPacketBytes) return false;
  const std::uint8_t* p = bytes.data();
  Eigen::Vector3d accel_g;
  Eigen::Vector3d gyro_dps;
  for (int i = 0; i < 3; ++i) {
    accel_g(i) = static_cast<double>(load_le<float>(p + 24 + 4 * i));
    gyro_dps(i) = static_cast<double>(load_le<float>(p + 36 + 4 * i));
  }
  if (!accel_g.allFinite() || !gyro_dps.allFinite()) return false;
  Eigen::Matrix3d r;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) r(row, col) = info.imu_to_sensor[static_cast<std::size_t>(row * 4 + col)];
  }
  out.sys_timestamp_ns = load_le<std::uint64_t>(p);
  out.accel_timestamp_ns = load_le<std::uint64_t>(p + 8);
  out.gyro_timestamp_ns = load_le<std::uint64_t>(p + 16);
  out.accel_sensor_mps2 = r * (accel_g * kStandardGravityMps2);
  out.gyro_sensor_radps = r * (gyro_dps * (std::numbers::pi / 180.0));
  return true;
}

}  // namespace ballast::drivers::ouster
