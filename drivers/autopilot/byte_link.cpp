#include "drivers/autopilot/byte_link.hpp"

#include <cstring>

namespace ballast::drivers::autopilot {

Result<UdpByteLink> UdpByteLink::open(const std::string& bind_address, std::uint16_t port,
                                      std::optional<sockaddr_in> remote) {
  // MAVLink datagrams are small (≤ 280 B per frame; PX4 packs several per datagram, < 1500 B).
  auto s = io::UdpSocket::open({bind_address, port, 1 << 20, 1, 2048});
  if (!s) return Error{"mavlink udp: " + s.error().message};
  const bool fixed = remote.has_value();
  return UdpByteLink(std::move(s.value()), remote, fixed);
}

long UdpByteLink::read(std::span<std::uint8_t> out) {
  const auto got = socket_.receive(0);
  if (got.empty()) return 0;
  const io::Datagram& d = got.front();
  if (!fixed_remote_) remote_ = d.source;
  const std::size_t n = d.bytes.size() < out.size() ? d.bytes.size() : out.size();
  std::memcpy(out.data(), d.bytes.data(), n);
  return static_cast<long>(n);
}

bool UdpByteLink::write(std::span<const std::uint8_t> bytes) {
  if (!remote_) {
    ++dropped_no_remote_;
    return false;
  }
  return socket_.send_to(bytes, *remote_);
}

}  // namespace ballast::drivers::autopilot
