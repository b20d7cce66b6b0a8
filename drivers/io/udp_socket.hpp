#pragma once
// A UDP socket for the sensor and autopilot links: IPv4, non-blocking, an enlarged SO_RCVBUF (the
// OS0-64 sends 640–2560 datagrams per second and a scheduling hiccup must not overflow the default
// 208 KiB buffer), kernel receive timestamps (SO_TIMESTAMPNS) and batched reception with recvmmsg
// into buffers allocated once at open.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <netinet/in.h>
#include <sys/socket.h>

#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/io/clock.hpp"
#include "drivers/io/unique_fd.hpp"

namespace ballast::drivers::io {

struct UdpConfig {
  std::string bind_address = "0.0.0.0";  ///< dotted IPv4; 127.0.0.1 in tests
  std::uint16_t port = 0;                ///< 0 = let the kernel choose (read it back with local_port())
  int receive_buffer_bytes = 8 << 20;    ///< SO_RCVBUF request; the kernel may clamp it (rmem_max)
  std::size_t batch = 32;                ///< datagrams per recvmmsg call
  std::size_t max_datagram_bytes = 65'536;
};

/// One received datagram: a view into the socket's pooled buffers, valid until the next receive call.
struct Datagram {
  std::span<const std::uint8_t> bytes;
  TimeNs kernel_stamp_ns = 0;  ///< CLOCK_REALTIME at reception (SO_TIMESTAMPNS); host clock if absent
  sockaddr_in source{};
  bool truncated = false;  ///< longer than max_datagram_bytes (MSG_TRUNC); bytes holds the first part
};

struct UdpStats {
  std::uint64_t datagrams = 0;
  std::uint64_t bytes = 0;
  std::uint64_t truncated = 0;
  std::uint64_t receive_errors = 0;
  std::uint64_t send_errors = 0;
};

class UdpSocket {
 public:
  /// Binds per `config` and allocates every receive buffer. Errors name the address and the reason.
  static Result<UdpSocket> open(const UdpConfig& config);

  /// Waits up to `timeout_ns` (0 = do not wait) for datagrams, receives up to `batch` of them with one
  /// recvmmsg and returns views of them. Never allocates; never blocks past the timeout.
  std::span<const Datagram> receive(TimeNs timeout_ns);

  /// Sends one datagram to `destination`. Returns false (and counts) on failure; never blocks.
  bool send_to(std::span<const std::uint8_t> bytes, const sockaddr_in& destination);

  [[nodiscard]] std::uint16_t local_port() const;
  [[nodiscard]] int fd() const { return fd_.get(); }
  /// What the kernel granted for SO_RCVBUF (Linux reports twice the usable size).
  [[nodiscard]] int receive_buffer_bytes() const { return granted_rcvbuf_; }
  [[nodiscard]] const UdpStats& stats() const { return stats_; }

  UdpSocket(UdpSocket&&) noexcept = default;
  UdpSocket& operator=(UdpSocket&&) noexcept = default;

 private:
  UdpSocket() = default;
  UniqueFd fd_;
  std::size_t max_datagram_bytes_ = 0;
  int granted_rcvbuf_ = 0;
  std::vector<std::uint8_t> storage_;  // batch × max_datagram_bytes
  std::vector<std::uint8_t> control_;  // batch × control space for one timestamp
  std::vector<mmsghdr> headers_;
  std::vector<iovec> iovecs_;
  std::vector<sockaddr_in> sources_;
  std::vector<Datagram> datagrams_;
  UdpStats stats_;
};

/// Parses "a.b.c.d" and a port into a sockaddr_in.
Result<sockaddr_in> ipv4_address(const std::string& address, std::uint16_t port);

}  // namespace ballast::drivers::io
