#include "drivers/ouster/ouster_driver.hpp"

#include <poll.h>

namespace ballast::drivers::ouster {

Result<std::unique_ptr<OusterDriver>> OusterDriver::open(const SensorInfo& info, const OusterDriverConfig& config,
                                                         ScanSink& scans, ImuPacketSink* imu) {
  // One LEGACY 128-beam packet is 16 × (16 + 128·12 + 4) = 24,896 B; allow the largest profile.
  const PacketLayout layout = PacketLayout::for_sensor(info);
  io::UdpConfig lidar_cfg{config.bind_address, config.lidar_port.value_or(info.udp_port_lidar),
                          config.receive_buffer_bytes, config.batch, layout.packet_bytes + 1};
  auto lidar = io::UdpSocket::open(lidar_cfg);
  if (!lidar) return Error{"ouster lidar: " + lidar.error().message};
  std::optional<io::UdpSocket> imu_socket;
  if (config.receive_imu) {
    io::UdpConfig imu_cfg{config.bind_address, config.imu_port.value_or(info.udp_port_imu), 1 << 20, config.batch,
                          kImuPacketBytes + 1};
    auto s = io::UdpSocket::open(imu_cfg);
    if (!s) return Error{"ouster imu: " + s.error().message};
    imu_socket.emplace(std::move(s.value()));
  }
  return std::unique_ptr<OusterDriver>(
      new OusterDriver(info, scans, imu, std::move(lidar.value()), std::move(imu_socket), config.silence_flush_ns));
}

OusterDriver::OusterDriver(const SensorInfo& info, ScanSink& scans, ImuPacketSink* imu, io::UdpSocket lidar,
                           std::optional<io::UdpSocket> imu_socket, TimeNs silence_flush_ns)
    : info_(info),
      assembler_(info, scans),
      imu_sink_(imu),
      lidar_(std::move(lidar)),
      imu_(std::move(imu_socket)),
      silence_flush_ns_(silence_flush_ns) {}

std::size_t OusterDriver::poll(TimeNs timeout_ns) {
  pollfd fds[2] = {{lidar_.fd(), POLLIN, 0}, {imu_ ? imu_->fd() : -1, POLLIN, 0}};
  const int ms = timeout_ns <= 0 ? 0 : static_cast<int>((timeout_ns + kNsPerMs - 1) / kNsPerMs);
  (void)::poll(fds, imu_ ? 2 : 1, ms);
  std::size_t handled = 0;
  for (int round = 0; round < 64; ++round) {  // bounded drain: at most 64 × batch datagrams per step
    const auto batch = lidar_.receive(0);
    if (batch.empty()) break;
    for (const io::Datagram& d : batch) {
      ++stats_.lidar_datagrams;
      if (d.truncated) ++stats_.truncated;
      stats_.last_lidar_receive_ns = d.kernel_stamp_ns;
      (void)assembler_.add_packet(d.bytes);
      ++handled;
    }
    last_packet_monotonic_ns_ = io::monotonic_now_ns();
  }
  if (imu_) {
    for (int round = 0; round < 8; ++round) {
      const auto batch = imu_->receive(0);
      if (batch.empty()) break;
      for (const io::Datagram& d : batch) {
        ++stats_.imu_datagrams;
        ++handled;
        OusterImuSample sample;
        if (d.truncated || !parse_imu_packet(d.bytes, info_, sample)) {
          ++stats_.imu_rejected;
          continue;
        }
        sample.receive_ns = d.kernel_stamp_ns;
        if (imu_sink_ != nullptr) imu_sink_->push_imu(sample);
      }
    }
  }
  if (handled == 0 && last_packet_monotonic_ns_ != 0 &&
      io::monotonic_now_ns() - last_packet_monotonic_ns_ > silence_flush_ns_) {
    assembler_.flush();
    last_packet_monotonic_ns_ = 0;
  }
  return handled;
}

}  // namespace ballast::drivers::ouster
