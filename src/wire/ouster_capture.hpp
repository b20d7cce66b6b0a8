#pragma once
// Ouster captures: the UDP datagrams of a pcap file (or of a live socket) through the flight driver's own
// parser and frame assembler (drivers/ouster), so the tool sees a capture exactly as ballast-fc would.
//
// Datagrams to the metadata's lidar port go to ScanAssembler, those to the IMU port to parse_imu_packet;
// any other port is counted and skipped. A datagram on the lidar port that is not a lidar packet of this
// metadata (wrong size, wrong packet type) is counted by the assembler and named in the summary: a
// capture of the wrong sensor, the wrong profile or another program on the port reads as such.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet.hpp"
#include "drivers/ouster/scan_assembler.hpp"
#include "wire/udp_frames.hpp"

namespace ballast::wire {

struct OusterPorts {
  std::optional<std::uint16_t> lidar;  ///< default: the metadata's udp_port_lidar
  std::optional<std::uint16_t> imu;    ///< default: the metadata's udp_port_imu
};

struct OusterCaptureSummary {
  std::uint64_t pcap_records = 0;
  std::uint64_t udp_datagrams = 0;
  std::uint64_t lidar_datagrams = 0;  ///< on the lidar port
  std::uint64_t imu_datagrams = 0;    ///< on the IMU port
  std::uint64_t imu_packets = 0;      ///< IMU datagrams that decoded
  std::uint64_t imu_rejected = 0;     ///< wrong size or non-finite values
  std::uint64_t other_datagrams = 0;  ///< other ports
  std::uint64_t frames = 0;
  std::uint64_t frames_complete = 0;
  std::uint64_t frames_incomplete = 0;
  std::uint64_t valid_returns = 0;          ///< pixels with a range > 0, over all frames
  std::uint64_t last_wrong_size_bytes = 0;  ///< size of the last lidar-port datagram of the wrong size
  double imu_mean_accel_g = 0.0;            ///< |a| averaged over the IMU packets (1 g at rest)
  drivers::ouster::ScanAssemblerStats assembler;
  UdpExtractStats udp;
  /// Set when the file stopped being readable part-way (truncated record): what was read before counts.
  std::string read_error;

  /// Lidar-port datagrams that were not lidar packets of this metadata.
  [[nodiscard]] std::uint64_t rejected_lidar_datagrams() const {
    return assembler.packets_wrong_size + assembler.packets_bad_type;
  }
};

/// Receives decoded frames and IMU samples. `scan` is only valid during the call.
struct OusterCaptureHandlers {
  std::function<void(const LidarScan& scan)> on_frame;
  std::function<void(const drivers::ouster::OusterImuSample& sample)> on_imu;
};

/// Feeds datagrams to the driver's assembler, scans into a buffer of its own, and calls the handlers.
class OusterCaptureDecoder : private drivers::ouster::ScanSink {
 public:
  OusterCaptureDecoder(const drivers::ouster::SensorInfo& info, const OusterPorts& ports,
                       OusterCaptureHandlers handlers);
  void offer(std::uint16_t destination_port, std::span<const std::uint8_t> payload, TimeNs stamp_ns);
  /// Delivers a frame still in progress (the capture ended inside it).
  void finish();
  /// Counters so far (assembler statistics included).
  [[nodiscard]] OusterCaptureSummary summary() const;
  [[nodiscard]] std::uint16_t lidar_port() const { return lidar_port_; }
  [[nodiscard]] std::uint16_t imu_port() const { return imu_port_; }
  [[nodiscard]] const drivers::ouster::ScanAssembler& assembler() const { return assembler_; }

 private:
  LidarScan* acquire_scan() override { return &scan_; }
  void publish_scan(LidarScan& scan) override;

  drivers::ouster::SensorInfo info_;
  std::uint16_t lidar_port_;
  std::uint16_t imu_port_;
  OusterCaptureHandlers handlers_;
  LidarScan scan_;
  drivers::ouster::ScanAssembler assembler_;
  OusterCaptureSummary summary_;
  double accel_sum_g_ = 0.0;
};

/// Decodes a whole pcap file: every UDP datagram (fragments reassembled) through OusterCaptureDecoder.
/// Fails when the file cannot be opened as a pcap (missing, not pcap, unsupported link type); a file that
/// ends inside a record decodes up to there and sets read_error (naming the file and the record). Bad
/// packets inside a readable file are counted, not errors.
Result<OusterCaptureSummary> decode_ouster_pcap(const std::filesystem::path& pcap,
                                                const drivers::ouster::SensorInfo& info, const OusterPorts& ports,
                                                const OusterCaptureHandlers& handlers);

/// The summary as one JSON object (the output of `ballast-wire ouster decode`).
std::string summary_json(const OusterCaptureSummary& summary, const drivers::ouster::SensorInfo& info);

/// A person-readable warning for what the summary says went wrong (empty when nothing did): datagrams on
/// the lidar port that are not this sensor's packets, no lidar datagrams at all, incomplete frames.
std::string summary_warnings(const OusterCaptureSummary& summary, const drivers::ouster::SensorInfo& info,
                             std::uint16_t lidar_port);

}  // namespace ballast::wire
