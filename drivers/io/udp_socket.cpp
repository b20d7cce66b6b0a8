#include "drivers/io/udp_socket.hpp"

#include <cerrno>
#include <cstring>
#include <ctime>

#include <arpa/inet.h>
#include <poll.h>
#include <unistd.h>

#include "drivers/io/errno_text.hpp"

namespace ballast::drivers::io {
namespace {

constexpr std::size_t kControlBytes = CMSG_SPACE(sizeof(timespec));

int poll_ms(TimeNs timeout_ns) {
  if (timeout_ns <= 0) return 0;
  const TimeNs ms = (timeout_ns + kNsPerMs - 1) / kNsPerMs;
  return ms > 60'000 ? 60'000 : static_cast<int>(ms);
}

}  // namespace

Result<sockaddr_in> ipv4_address(const std::string& address, std::uint16_t port) {
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(port);
  if (::inet_pton(AF_INET, address.c_str(), &sa.sin_addr) != 1) {
    return Error{"udp: '" + address + "' is not a dotted IPv4 address"};
  }
  return sa;
}

Result<UdpSocket> UdpSocket::open(const UdpConfig& config) {
  const std::string where = "udp " + config.bind_address + ":" + std::to_string(config.port);
  if (config.batch == 0 || config.max_datagram_bytes == 0)
    return Error{where + ": batch and datagram size must be > 0"};
  auto addr = ipv4_address(config.bind_address, config.port);
  if (!addr) return Error{where + ": " + addr.error().message};

  UdpSocket s;
  s.fd_ = UniqueFd(::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  if (!s.fd_.valid()) return Error{where + ": socket: " + errno_text(errno)};
  const int one = 1;
  (void)::setsockopt(s.fd_.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  if (config.receive_buffer_bytes > 0) {
    // SO_RCVBUFFORCE exceeds rmem_max when we have CAP_NET_ADMIN; otherwise fall back to the clamped request.
    if (::setsockopt(s.fd_.get(), SOL_SOCKET, SO_RCVBUFFORCE, &config.receive_buffer_bytes, sizeof(int)) != 0) {
      (void)::setsockopt(s.fd_.get(), SOL_SOCKET, SO_RCVBUF, &config.receive_buffer_bytes, sizeof(int));
    }
  }
  socklen_t len = sizeof(s.granted_rcvbuf_);
  (void)::getsockopt(s.fd_.get(), SOL_SOCKET, SO_RCVBUF, &s.granted_rcvbuf_, &len);
  if (::setsockopt(s.fd_.get(), SOL_SOCKET, SO_TIMESTAMPNS, &one, sizeof(one)) != 0) {
    return Error{where + ": SO_TIMESTAMPNS: " + errno_text(errno)};
  }
  if (::bind(s.fd_.get(), reinterpret_cast<const sockaddr*>(&addr.value()), sizeof(sockaddr_in)) != 0) {
    return Error{where + ": bind: " + errno_text(errno)};
  }

  // Every buffer the receive path touches is allocated here, once.
  s.max_datagram_bytes_ = config.max_datagram_bytes;
  s.storage_.assign(config.batch * config.max_datagram_bytes, 0);
  s.control_.assign(config.batch * kControlBytes, 0);
  s.headers_.assign(config.batch, mmsghdr{});
  s.iovecs_.assign(config.batch, iovec{});
  s.sources_.assign(config.batch, sockaddr_in{});
  s.datagrams_.assign(config.batch, Datagram{});
  return s;
}

std::span<const Datagram> UdpSocket::receive(TimeNs timeout_ns) {
  if (timeout_ns > 0) {
    pollfd p{fd_.get(), POLLIN, 0};
    const int ready = ::poll(&p, 1, poll_ms(timeout_ns));
    if (ready <= 0) return {};
  }
  const std::size_t batch = headers_.size();
  for (std::size_t i = 0; i < batch; ++i) {
    iovecs_[i].iov_base = storage_.data() + i * max_datagram_bytes_;
    iovecs_[i].iov_len = max_datagram_bytes_;
    msghdr& h = headers_[i].msg_hdr;
    h.msg_name = &sources_[i];
    h.msg_namelen = sizeof(sockaddr_in);
    h.msg_iov = &iovecs_[i];
    h.msg_iovlen = 1;
    h.msg_control = control_.data() + i * kControlBytes;
    h.msg_controllen = kControlBytes;
    h.msg_flags = 0;
    headers_[i].msg_len = 0;
  }
  const int n = ::recvmmsg(fd_.get(), headers_.data(), static_cast<unsigned>(batch), MSG_DONTWAIT, nullptr);
  if (n < 0) {
    if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) ++stats_.receive_errors;
    return {};
  }
  const TimeNs fallback_ns = realtime_now_ns();
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    msghdr& h = headers_[k].msg_hdr;
    Datagram& d = datagrams_[k];
    const std::size_t received = headers_[k].msg_len;
    d.truncated = (h.msg_flags & MSG_TRUNC) != 0;
    d.bytes = {storage_.data() + k * max_datagram_bytes_,
               received < max_datagram_bytes_ ? received : max_datagram_bytes_};
    d.source = sources_[k];
    d.kernel_stamp_ns = fallback_ns;
    for (cmsghdr* c = CMSG_FIRSTHDR(&h); c != nullptr; c = CMSG_NXTHDR(&h, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof(ts));
        d.kernel_stamp_ns = timespec_to_ns(ts);
      }
    }
    ++stats_.datagrams;
    stats_.bytes += d.bytes.size();
    if (d.truncated) ++stats_.truncated;
  }
  return {datagrams_.data(), static_cast<std::size_t>(n)};
}

bool UdpSocket::send_to(std::span<const std::uint8_t> bytes, const sockaddr_in& destination) {
  const ssize_t n = ::sendto(fd_.get(), bytes.data(), bytes.size(), MSG_DONTWAIT,
                             reinterpret_cast<const sockaddr*>(&destination), sizeof(destination));
  if (n != static_cast<ssize_t>(bytes.size())) {
    ++stats_.send_errors;
    return false;
  }
  return true;
}

std::uint16_t UdpSocket::local_port() const {
  sockaddr_in sa{};
  socklen_t len = sizeof(sa);
  if (::getsockname(fd_.get(), reinterpret_cast<sockaddr*>(&sa), &len) != 0) return 0;
  return ntohs(sa.sin_port);
}

}  // namespace ballast::drivers::io
