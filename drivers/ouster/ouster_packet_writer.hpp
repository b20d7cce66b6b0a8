#pragma once
// The mirror of the packet parser, for the simulator and the HIL rig: encodes LEGACY or
// RNG19_RFL8_SIG16_NIR16 lidar packets from a LidarScan-shaped column source, and IMU packets, byte
// for byte as an OS0-64 sends them (same layout the parser reads; see ouster_packet.hpp).
// A frame is columns_per_frame / columns_per_packet packets; a sensor sends one packet every
// columns_per_packet / (columns_per_frame × frequency_hz) seconds (packet_period_ns()).
#include <cstdint>
#include <span>

#include "core/lidar_scan.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet.hpp"

namespace ballast::drivers::ouster {

class PacketWriter {
 public:
  explicit PacketWriter(const SensorInfo& info);

  [[nodiscard]] const PacketLayout& layout() const { return layout_; }
  [[nodiscard]] std::size_t packets_per_frame() const { return info_.columns_per_frame / info_.columns_per_packet; }
  /// Time between two lidar packets at the sensor's column rate.
  [[nodiscard]] TimeNs packet_period_ns() const;

  /// Writes the packet holding measurement ids [first_column, first_column + columns_per_packet) of
  /// `scan` (sized beams × columns_per_frame) into `out` (≥ layout().packet_bytes) and returns its size,
  /// or 0 when `out` is too small, the scan has the wrong shape or first_column is not a packet start.
  /// Range is clipped to the profile's bits; column status comes from scan.column_valid; the frame id
  /// is scan.frame_id (low 16 bits); timestamps are scan.column_stamp_ns. Never allocates.
  std::size_t write_lidar_packet(const LidarScan& scan, std::uint16_t first_column, std::span<std::uint8_t> out) const;

  /// Writes a 48-byte IMU packet (accel in m/s², gyro in rad/s, sensor frame → IMU frame per
  /// imu_to_sensor) and returns 48, or 0 when `out` is too small.
  std::size_t write_imu_packet(const OusterImuSample& sample, std::span<std::uint8_t> out) const;

 private:
  SensorInfo info_;
  PacketLayout layout_;
  std::uint64_t serial_number_ = 0;
};

}  // namespace ballast::drivers::ouster
