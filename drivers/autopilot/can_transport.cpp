#include "drivers/autopilot/can_transport.hpp"

#include <cerrno>
#include <cstring>

#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <sys/epoll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/un.h>

#include "drivers/io/clock.hpp"
#include "drivers/io/errno_text.hpp"

namespace ballast::drivers::dronecan {

Result<io::UniqueFd> FdCanTransport::make_epoll(int fd, const std::string& what) {
  io::UniqueFd ep(::epoll_create1(EPOLL_CLOEXEC));
  if (!ep.valid()) return Error{what + ": epoll_create1: " + io::errno_text(errno)};
  epoll_event ev{};
  ev.events = EPOLLIN;
  ev.data.fd = fd;
  if (::epoll_ctl(ep.get(), EPOLL_CTL_ADD, fd, &ev) != 0) return Error{what + ": epoll_ctl: " + io::errno_text(errno)};
  return ep;
}

SendResult FdCanTransport::send(const can_frame& frame) {
  const ssize_t n = ::send(fd_.get(), &frame, sizeof(frame), MSG_DONTWAIT);
  if (n == static_cast<ssize_t>(sizeof(frame))) {
    ++stats_.sent;
    return SendResult::kSent;
  }
  if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EWOULDBLOCK)) {
    ++stats_.back_pressure;  // the TX queue is full: the caller retries later or drops by priority
    return SendResult::kBackPressure;
  }
  ++stats_.send_errors;
  return SendResult::kFailed;
}

ReceiveResult FdCanTransport::receive(can_frame& frame, TimeNs& stamp_ns, TimeNs timeout_ns) {
  for (int attempt = 0; attempt < 64; ++attempt) {  // bounded: error frames are consumed in between
    if (timeout_ns > 0 && attempt == 0) {
      epoll_event ev{};
      const int ms = static_cast<int>((timeout_ns + kNsPerMs - 1) / kNsPerMs);
      if (::epoll_wait(epoll_.get(), &ev, 1, ms) <= 0) return ReceiveResult::kNone;
    }
    iovec iov{&frame, sizeof(frame)};
    alignas(cmsghdr) std::uint8_t control[CMSG_SPACE(3 * sizeof(timespec))] = {};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof(control);
    const ssize_t n = ::recvmsg(fd_.get(), &msg, MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return ReceiveResult::kNone;
      ++stats_.receive_errors;
      return ReceiveResult::kFailed;
    }
    if (n != static_cast<ssize_t>(sizeof(can_frame)) || (msg.msg_flags & MSG_TRUNC) != 0) {
      ++stats_.malformed;
      continue;
    }
    stamp_ns = io::realtime_now_ns();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_TIMESTAMPING) {
        timespec ts[3];
        std::memcpy(ts, CMSG_DATA(c), sizeof(ts));
        if (ts[0].tv_sec != 0 || ts[0].tv_nsec != 0) stamp_ns = io::timespec_to_ns(ts[0]);  // software stamp
      }
    }
    if ((frame.can_id & CAN_ERR_FLAG) != 0) {
      ++stats_.error_frames;
      if ((frame.can_id & CAN_ERR_BUSOFF) != 0) {
        ++stats_.bus_off;
        stats_.bus_off_now = true;
      }
      if ((frame.can_id & CAN_ERR_RESTARTED) != 0) stats_.bus_off_now = false;
      continue;
    }
    ++stats_.received;
    return ReceiveResult::kFrame;
  }
  return ReceiveResult::kNone;
}

bool SocketCanTransport::kernel_supports_can() {
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return false;
  ::close(fd);
  return true;
}

Result<SocketCanTransport> SocketCanTransport::open(const std::string& interface) {
  const std::string what = "socketcan " + interface;
  io::UniqueFd fd(::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW));
  if (!fd.valid()) {
    const int err = errno;
    if (err == EAFNOSUPPORT) {
      return Error{what + ": this kernel has no CAN support (socket(PF_CAN): " + io::errno_text(err) +
                   "); load it with 'modprobe can-raw' (and 'modprobe vcan; ip link add dev vcan0 type vcan; "
                   "ip link set up vcan0' for a virtual bus), or use the local transport"};
    }
    return Error{what + ": socket(PF_CAN): " + io::errno_text(err)};
  }
  if (interface.size() >= IFNAMSIZ) return Error{what + ": interface name too long"};
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface.c_str(), interface.size());
  if (::ioctl(fd.get(), SIOCGIFINDEX, &ifr) != 0) {
    return Error{what + ": no such interface (" + io::errno_text(errno) + ")"};
  }
  // DroneCAN uses extended (29-bit) data frames only.
  const can_filter filter{CAN_EFF_FLAG, CAN_EFF_FLAG | CAN_RTR_FLAG};
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_FILTER, &filter, sizeof(filter)) != 0) {
    return Error{what + ": CAN_RAW_FILTER: " + io::errno_text(errno)};
  }
  const can_err_mask_t errors =
      CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (::setsockopt(fd.get(), SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &errors, sizeof(errors)) != 0) {
    return Error{what + ": CAN_RAW_ERR_FILTER: " + io::errno_text(errno)};
  }
  const int stamping = SOF_TIMESTAMPING_RX_SOFTWARE | SOF_TIMESTAMPING_SOFTWARE;
  (void)::setsockopt(fd.get(), SOL_SOCKET, SO_TIMESTAMPING, &stamping, sizeof(stamping));  // best effort
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return Error{what + ": bind: " + io::errno_text(errno)};
  }
  auto ep = make_epoll(fd.get(), what);
  if (!ep) return ep.error();
  return SocketCanTransport(std::move(fd), std::move(ep.value()));
}

Result<LocalCanTransport::Pair> LocalCanTransport::make_pair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0) {
    return Error{"local can: socketpair: " + io::errno_text(errno)};
  }
  io::UniqueFd a(fds[0]);
  io::UniqueFd b(fds[1]);
  auto ea = make_epoll(a.get(), "local can");
  if (!ea) return ea.error();
  auto eb = make_epoll(b.get(), "local can");
  if (!eb) return eb.error();
  return Pair{LocalCanTransport(std::move(a), std::move(ea.value())),
              LocalCanTransport(std::move(b), std::move(eb.value()))};
}

Result<LocalCanTransport> LocalCanTransport::connect(const std::string& path) {
  const std::string what = "local can " + path;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) {
    return Error{what + ": the path must be 1 to " + std::to_string(sizeof(addr.sun_path) - 1) + " bytes"};
  }
  std::memcpy(addr.sun_path, path.c_str(), path.size());
  io::UniqueFd fd(::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!fd.valid()) return Error{what + ": socket: " + io::errno_text(errno)};
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return Error{what + ": connect: " + io::errno_text(errno) + " (is a bus served there?)"};
  }
  auto ep = make_epoll(fd.get(), what);
  if (!ep) return ep.error();
  return LocalCanTransport(std::move(fd), std::move(ep.value()));
}

}  // namespace ballast::drivers::dronecan
