#pragma once
// The Ouster receive task's I/O: two UDP sockets (lidar, IMU) feeding a ScanAssembler and an IMU
// sink. poll() is one bounded step of the task: wait up to a timeout, drain what arrived with
// recvmmsg, assemble. No allocation after open(); no blocking past the timeout.
#include <cstdint>
#include <memory>
#include <optional>

#include "core/result.hpp"
#include "drivers/io/udp_socket.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet.hpp"
#include "drivers/ouster/scan_assembler.hpp"

namespace ballast::drivers::ouster {

/// Receives IMU packets. Must not block.
class ImuPacketSink {
 public:
  virtual ~ImuPacketSink() = default;
  virtual void push_imu(const OusterImuSample& sample) = 0;
};

struct OusterDriverConfig {
  std::string bind_address = "0.0.0.0";
  std::optional<std::uint16_t> lidar_port;  ///< default: the metadata's udp_port_lidar
  std::optional<std::uint16_t> imu_port;    ///< default: the metadata's udp_port_imu; 0 = kernel picks
  bool receive_imu = true;
  int receive_buffer_bytes = 8 << 20;  ///< ~650 LEGACY 64-beam packets ≈ 0.25 s at 2560 packets/s
  std::size_t batch = 32;
  TimeNs silence_flush_ns = 200 * kNsPerMs;  ///< deliver a partial scan after this long without packets
};

struct OusterDriverStats {
  std::uint64_t lidar_datagrams = 0;
  std::uint64_t imu_datagrams = 0;
  std::uint64_t imu_rejected = 0;  ///< wrong size or non-finite values
  std::uint64_t truncated = 0;
  TimeNs last_lidar_receive_ns = 0;  ///< kernel timestamp of the newest lidar packet
};

class OusterDriver {
 public:
  static Result<std::unique_ptr<OusterDriver>> open(const SensorInfo& info, const OusterDriverConfig& config,
                                                    ScanSink& scans, ImuPacketSink* imu);

  /// One step: waits up to `timeout_ns` for either socket, then drains both. Returns datagrams handled.
  std::size_t poll(TimeNs timeout_ns);

  [[nodiscard]] std::uint16_t lidar_port() const { return lidar_.local_port(); }
  [[nodiscard]] std::uint16_t imu_port() const { return imu_ ? imu_->local_port() : 0; }
  [[nodiscard]] const OusterDriverStats& stats() const { return stats_; }
  [[nodiscard]] const ScanAssembler& assembler() const { return assembler_; }
  [[nodiscard]] int receive_buffer_bytes() const { return lidar_.receive_buffer_bytes(); }

 private:
  OusterDriver(const SensorInfo& info, ScanSink& scans, ImuPacketSink* imu, io::UdpSocket lidar,
               std::optional<io::UdpSocket> imu_socket, TimeNs silence_flush_ns);
  SensorInfo info_;
  ScanAssembler assembler_;
  ImuPacketSink* imu_sink_;
  io::UdpSocket lidar_;
  std::optional<io::UdpSocket> imu_;
  TimeNs silence_flush_ns_;
  TimeNs last_packet_monotonic_ns_ = 0;
  OusterDriverStats stats_;
};

}  // namespace ballast::drivers::ouster
