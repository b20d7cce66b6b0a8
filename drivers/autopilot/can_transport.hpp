#pragma once
// CAN frame transports for the DroneCAN node. Both move whole `struct can_frame`s, non-blocking, and
// are waited on with epoll:
//   SocketCanTransport — a raw SocketCAN socket (PF_CAN/CAN_RAW) bound to an interface (can0, vcan0):
//     CAN_RAW_FILTER (extended frames only), CAN_RAW_ERR_FILTER (bus-off, controller, protocol errors,
//     counted and reported), SO_TIMESTAMPING software receive timestamps, ENOBUFS on a full TX queue
//     reported as back-pressure, never as a failure. Optional link bring-up (bitrate, up) through
//     libsocketcan is left to the system integrator (systemd-networkd / ip link) — see docs/interfaces.md.
//   LocalCanTransport — a frame-preserving socketpair(AF_UNIX, SOCK_SEQPACKET): each datagram is one
//     can_frame. For kernels without CAN (this CI's: socket(PF_CAN) fails with EAFNOSUPPORT) and for the
//     in-process HIL bus. connect() joins a bus served at a filesystem path (`ballast-sim serve --can
//     local:PATH` listens there and relays every frame to every connected node), one can_frame per datagram.
#include <cstdint>
#include <string>

#include <linux/can.h>

#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/io/unique_fd.hpp"

namespace ballast::drivers::dronecan {

enum class SendResult : std::uint8_t { kSent, kBackPressure, kFailed };
enum class ReceiveResult : std::uint8_t { kFrame, kNone, kFailed };

struct CanTransportStats {
  std::uint64_t sent = 0;
  std::uint64_t back_pressure = 0;  ///< ENOBUFS / EAGAIN: TX queue full, frame not sent
  std::uint64_t send_errors = 0;
  std::uint64_t received = 0;
  std::uint64_t receive_errors = 0;
  std::uint64_t error_frames = 0;  ///< CAN_ERR_FLAG frames from the controller
  std::uint64_t bus_off = 0;       ///< CAN_ERR_BUSOFF seen
  std::uint64_t malformed = 0;     ///< datagram that is not one can_frame
  bool bus_off_now = false;        ///< set by a bus-off error frame, cleared by CAN_ERR_RESTARTED
};

class CanTransport {
 public:
  virtual ~CanTransport() = default;
  virtual SendResult send(const can_frame& frame) = 0;
  /// Waits up to `timeout_ns` (0 = poll) for one data frame. Error frames are counted and consumed.
  virtual ReceiveResult receive(can_frame& frame, TimeNs& stamp_ns, TimeNs timeout_ns) = 0;
  [[nodiscard]] virtual const CanTransportStats& stats() const = 0;
};

/// Shared machinery for descriptor-based transports: epoll wait, recvmsg with timestamp, error frames.
class FdCanTransport : public CanTransport {
 public:
  SendResult send(const can_frame& frame) override;
  ReceiveResult receive(can_frame& frame, TimeNs& stamp_ns, TimeNs timeout_ns) override;
  [[nodiscard]] const CanTransportStats& stats() const override { return stats_; }
  [[nodiscard]] int fd() const { return fd_.get(); }

 protected:
  FdCanTransport(io::UniqueFd fd, io::UniqueFd epoll) : fd_(std::move(fd)), epoll_(std::move(epoll)) {}
  static Result<io::UniqueFd> make_epoll(int fd, const std::string& what);
  io::UniqueFd fd_;
  io::UniqueFd epoll_;
  CanTransportStats stats_;
};

class SocketCanTransport final : public FdCanTransport {
 public:
  /// Opens a raw CAN socket on `interface`. When the kernel has no CAN support the error says so
  /// (EAFNOSUPPORT) and names the fix (modprobe can-raw / vcan).
  static Result<SocketCanTransport> open(const std::string& interface);
  /// True when this kernel can create PF_CAN sockets at all.
  static bool kernel_supports_can();

 private:
  using FdCanTransport::FdCanTransport;
};

class LocalCanTransport final : public FdCanTransport {
 public:
  struct Pair;
  /// Two connected ends of one local bus segment (what one sends, the other receives).
  static Result<Pair> make_pair();
  /// Connects to a local bus listening at `path` (a SOCK_SEQPACKET unix socket). Errors name the path.
  static Result<LocalCanTransport> connect(const std::string& path);

 private:
  using FdCanTransport::FdCanTransport;
};

struct LocalCanTransport::Pair {
  LocalCanTransport a;
  LocalCanTransport b;
};

}  // namespace ballast::drivers::dronecan
