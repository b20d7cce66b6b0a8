#include "fc/unix_can_transport.hpp"

#include <cerrno>
#include <cstring>

#include <sys/socket.h>
#include <sys/un.h>

#include "drivers/io/errno_text.hpp"

namespace ballast::fc {

Result<UnixSocketCanTransport> UnixSocketCanTransport::connect(const std::string& path) {
  const std::string what = "dronecan local socket " + path;
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(address.sun_path)) {
    return Error{what + ": the path must be 1.." + std::to_string(sizeof(address.sun_path) - 1) + " characters"};
  }
  std::memcpy(address.sun_path, path.c_str(), path.size() + 1);
  drivers::io::UniqueFd fd(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return Error{what + ": socket: " + drivers::io::errno_text(errno)};
  // A non-blocking connect on a unix socket completes at once or fails (no EINPROGRESS for AF_UNIX).
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0) {
    return Error{what + ": connect: " + drivers::io::errno_text(errno) + " (is the HIL rig listening there?)"};
  }
  auto ep = make_epoll(fd.get(), what);
  if (!ep) return ep.error();
  return UnixSocketCanTransport(std::move(fd), std::move(ep.value()));
}

}  // namespace ballast::fc
