#pragma once
// Ouster lidar and IMU packet layouts (DESIGN §4; Ouster Firmware User Manual, "Lidar Data Packet
// Format" for LEGACY and "RNG19_RFL8_SIG16_NIR16" single-return profile, "IMU Data Format").
// Every multi-byte field is little-endian. Sizes follow from the metadata (beams, columns per packet).
//
//   LEGACY, per column:  timestamp u64 ns | measurement_id u16 | frame_id u16 | encoder u32
//                        | beams × {range u32 (& 0xFFFFF mm), reflectivity u16, signal u16, near_ir u16, 2 unused}
//                        | status u32 (0xFFFFFFFF = valid)
//   RNG19_RFL8_SIG16_NIR16: packet header 32 B {packet_type u16 = 1, frame_id u16, init_id u24,
//                        serial u40, ...} | per column: timestamp u64 | measurement_id u16 | status u16
//                        (bit 0 = valid) | beams × {range u32 (& 0x7FFFF mm), reflectivity u8, 1 unused,
//                        signal u16, near_ir u16, 2 unused} | footer 32 B
//   IMU (LEGACY, 48 B):  sys_ts u64 | accel_ts u64 | gyro_ts u64 | accel xyz f32 (g) | gyro xyz f32 (deg/s)
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "core/time.hpp"
#include "drivers/ouster/ouster_metadata.hpp"

namespace ballast::drivers::ouster {

inline constexpr std::size_t kChannelBytes = 12;
inline constexpr std::size_t kImuPacketBytes = 48;
inline constexpr std::uint16_t kRngPacketType = 1;  ///< packet_type of a lidar packet in the non-legacy profiles

struct PacketLayout {
  LidarProfile profile = LidarProfile::kLegacy;
  std::size_t beams = 0;
  std::size_t columns_per_packet = 0;
  std::size_t packet_header_bytes = 0;  ///< 0 (LEGACY) or 32
  std::size_t column_header_bytes = 0;  ///< 16 (LEGACY) or 12
  std::size_t column_footer_bytes = 0;  ///< status word: 4 (LEGACY) or 0
  std::size_t packet_footer_bytes = 0;  ///< 0 (LEGACY) or 32
  std::size_t column_bytes = 0;
  std::size_t packet_bytes = 0;
  std::uint32_t range_mask = 0;  ///< 0xFFFFF (20 bits) or 0x7FFFF (19 bits)

  /// 12,608 B for 64 beams LEGACY; 12,544 B for 64 beams RNG19 (DESIGN §4).
  static PacketLayout for_sensor(const SensorInfo& info);
};

/// One column's header, decoded.
struct ColumnHeader {
  std::uint64_t timestamp_ns = 0;
  std::uint16_t measurement_id = 0;
  std::uint16_t frame_id = 0;
  std::uint32_t encoder_ticks = 0;  ///< LEGACY only; derived from measurement_id for RNG19
  bool valid = false;
};

/// One channel (pixel), decoded.
struct ChannelData {
  std::uint32_t range_mm = 0;
  std::uint16_t reflectivity = 0;
  std::uint16_t signal = 0;
  std::uint16_t near_ir = 0;
};

/// Why a lidar packet was rejected as a whole.
enum class PacketError : std::uint8_t { kNone, kWrongSize, kBadPacketType };
[[nodiscard]] const char* to_string(PacketError error);

/// Read-only view of one lidar packet. check() first; the accessors assume a packet of the right size.
class LidarPacketView {
 public:
  LidarPacketView(const PacketLayout& layout, std::span<const std::uint8_t> bytes) : layout_(&layout), bytes_(bytes) {}

  [[nodiscard]] PacketError check() const;
  /// RNG19 packet-header fields (0 for LEGACY).
  [[nodiscard]] std::uint16_t packet_frame_id() const;
  [[nodiscard]] std::uint32_t init_id() const;
  [[nodiscard]] ColumnHeader column(std::size_t index, std::uint16_t columns_per_frame) const;
  [[nodiscard]] ChannelData channel(std::size_t column_index, std::size_t ring) const;

 private:
  [[nodiscard]] const std::uint8_t* column_ptr(std::size_t index) const {
    return bytes_.data() + layout_->packet_header_bytes + index * layout_->column_bytes;
  }
  const PacketLayout* layout_;
  std::span<const std::uint8_t> bytes_;
};

/// One Ouster IMU packet, converted to SI units. Axes are the Ouster *sensor* frame (imu_to_sensor
/// rotation applied); mounting the sensor on the robot is the caller's extrinsic, not the driver's.
struct OusterImuSample {
  std::uint64_t sys_timestamp_ns = 0;
  std::uint64_t accel_timestamp_ns = 0;
  std::uint64_t gyro_timestamp_ns = 0;
  Eigen::Vector3d accel_sensor_mps2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_sensor_radps = Eigen::Vector3d::Zero();
  TimeNs receive_ns = 0;
};

/// Decodes an IMU packet. Returns false (and leaves `out` untouched) unless it is exactly 48 bytes
/// and every value is finite.
bool parse_imu_packet(std::span<const std::uint8_t> bytes, const SensorInfo& info, OusterImuSample& out);

/// Standard gravity (m/s² per g), the unit of the accelerometer fields.
inline constexpr double kStandardGravityMps2 = 9.80665;

}  // namespace ballast::drivers::ouster
