#pragma once
// The autopilot link as a byte pipe, so the MAVLink session runs the same over the TELEM UART
// (termios) and over UDP (PX4 SITL, the HIL rig). Both are non-blocking.
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include <netinet/in.h>

#include "core/result.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/io/udp_socket.hpp"

namespace ballast::drivers::autopilot {

class ByteLink {
 public:
  virtual ~ByteLink() = default;
  /// Reads what is available without waiting: bytes read, 0 when none, negative errno on failure.
  virtual long read(std::span<std::uint8_t> out) = 0;
  /// Sends all of `bytes` (one datagram on UDP). Returns false when the link refused them.
  virtual bool write(std::span<const std::uint8_t> bytes) = 0;
  /// The descriptor to poll/epoll for readability.
  [[nodiscard]] virtual int fd() const = 0;
};

/// MAVLink over UDP. With no remote configured it answers whoever sent the last datagram (how PX4
/// SITL and the emulator pair up: the first heartbeat tells each side where the other is).
class UdpByteLink final : public ByteLink {
 public:
  static Result<UdpByteLink> open(const std::string& bind_address, std::uint16_t port,
                                  std::optional<sockaddr_in> remote = std::nullopt);
  long read(std::span<std::uint8_t> out) override;
  bool write(std::span<const std::uint8_t> bytes) override;
  [[nodiscard]] int fd() const override { return socket_.fd(); }
  [[nodiscard]] std::uint16_t local_port() const { return socket_.local_port(); }
  [[nodiscard]] bool has_remote() const { return remote_.has_value(); }
  [[nodiscard]] std::uint64_t dropped_no_remote() const { return dropped_no_remote_; }

 private:
  UdpByteLink(io::UdpSocket socket, std::optional<sockaddr_in> remote, bool fixed)
      : socket_(std::move(socket)), remote_(remote), fixed_remote_(fixed) {}
  io::UdpSocket socket_;
  std::optional<sockaddr_in> remote_;
  bool fixed_remote_ = false;
  std::uint64_t dropped_no_remote_ = 0;
};

/// MAVLink over a serial port (the autopilot's TELEM port, or a pty).
class SerialByteLink final : public ByteLink {
 public:
  explicit SerialByteLink(io::SerialPort port) : port_(std::move(port)) {}
  long read(std::span<std::uint8_t> out) override { return port_.read_some(out, 0); }
  bool write(std::span<const std::uint8_t> bytes) override { return port_.write_all(bytes, 20 * kNsPerMs).ok(); }
  [[nodiscard]] int fd() const override { return port_.fd(); }

 private:
  io::SerialPort port_;
};

}  // namespace ballast::drivers::autopilot
