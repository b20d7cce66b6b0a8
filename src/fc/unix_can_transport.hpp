#pragma once
// DroneCAN frames over a named local socket, for a flight computer wired to the HIL rig instead of a CAN
// bus: a SOCK_SEQPACKET unix socket at a path, one `struct can_frame` per datagram — the same framing as
// drivers/autopilot's LocalCanTransport (a socketpair inside one process), here across processes. The
// rig listens at the path; ballast-fc connects. Everything else (epoll wait, error frames, statistics)
// is FdCanTransport's.
#include <string>

#include "core/result.hpp"
#include "drivers/autopilot/can_transport.hpp"

namespace ballast::fc {

class UnixSocketCanTransport final : public drivers::dronecan::FdCanTransport {
 public:
  /// Connects to the SOCK_SEQPACKET listener at `path`. Errors name the path and the reason.
  static Result<UnixSocketCanTransport> connect(const std::string& path);

 private:
  using FdCanTransport::FdCanTransport;
};

}  // namespace ballast::fc
