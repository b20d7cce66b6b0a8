#include "wire/udp_frames.hpp"

#include <algorithm>

#include "drivers/io/bytes.hpp"

namespace ballast::wire {
namespace {

using drivers::io::load_be_u16;
using drivers::io::store_be_u16;

constexpr std::uint16_t kEtherTypeIpv4 = 0x0800;
constexpr std::uint16_t kEtherTypeVlan = 0x8100;
constexpr std::uint8_t kProtocolUdp = 17;
constexpr std::size_t kUdpHeaderBytes = 8;
constexpr std::size_t kIpHeaderBytes = 20;
constexpr std::size_t kEthernetHeaderBytes = 14;

std::uint32_t be32(const std::uint8_t* p) {
  return (static_cast<std::uint32_t>(p[0]) << 24) | (static_cast<std::uint32_t>(p[1]) << 16) |
         (static_cast<std::uint32_t>(p[2]) << 8) | p[3];
}

/// RFC 1071 ones'-complement sum of 16-bit words.
std::uint16_t ones_complement_sum(const std::uint8_t* p, std::size_t n) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i + 1 < n; i += 2) sum += load_be_u16(p + i);
  if ((n & 1U) != 0) sum += static_cast<std::uint32_t>(p[n - 1]) << 8;
  while ((sum >> 16) != 0) sum = (sum & 0xFFFF) + (sum >> 16);
  return static_cast<std::uint16_t>(sum);
}

}  // namespace

std::string to_string(const Ipv4Address& a) {
  return std::to_string(a[0]) + "." + std::to_string(a[1]) + "." + std::to_string(a[2]) + "." + std::to_string(a[3]);
}

bool UdpExtractor::offer(TimeNs stamp_ns, std::span<const std::uint8_t> frame, UdpDatagram& out) {
  ++stats_.frames;
  expire(stamp_ns);
  std::size_t ip_offset = 0;
  switch (link_) {
    case LinkType::kEthernet: {
      if (frame.size() < kEthernetHeaderBytes) {
        ++stats_.truncated_frames;
        return false;
      }
      std::uint16_t type = load_be_u16(frame.data() + 12);
      ip_offset = kEthernetHeaderBytes;
      if (type == kEtherTypeVlan) {
        if (frame.size() < kEthernetHeaderBytes + 4) {
          ++stats_.truncated_frames;
          return false;
        }
        type = load_be_u16(frame.data() + 16);
        ip_offset += 4;
      }
      if (type != kEtherTypeIpv4) {
        ++stats_.not_ipv4;
        return false;
      }
      break;
    }
    case LinkType::kLinuxSll:
      // 16-byte cooked header: packet type, ARPHRD, address length, address[8], protocol (RFC-less; libpcap docs).
      if (frame.size() < 16) {
        ++stats_.truncated_frames;
        return false;
      }
      if (load_be_u16(frame.data() + 14) != kEtherTypeIpv4) {
        ++stats_.not_ipv4;
        return false;
      }
      ip_offset = 16;
      break;
    case LinkType::kRawIpv4:
      if (frame.empty() || (frame[0] >> 4) != 4) {
        ++stats_.not_ipv4;
        return false;
      }
      break;
  }
  return ipv4(stamp_ns, frame.subspan(ip_offset), out);
}

bool UdpExtractor::ipv4(TimeNs stamp_ns, std::span<const std::uint8_t> packet, UdpDatagram& out) {
  if (packet.size() < kIpHeaderBytes) {
    ++stats_.truncated_frames;
    return false;
  }
  const std::uint8_t* ip = packet.data();
  const std::size_t header_bytes = static_cast<std::size_t>(ip[0] & 0x0F) * 4;
  const std::size_t total_bytes = load_be_u16(ip + 2);
  if ((ip[0] >> 4) != 4 || header_bytes < kIpHeaderBytes || total_bytes < header_bytes) {
    ++stats_.bad_ip_header;
    return false;
  }
  if (packet.size() < total_bytes || packet.size() < header_bytes) {
    ++stats_.truncated_frames;  // the capture's snap length cut the packet
    return false;
  }
  if (ones_complement_sum(ip, header_bytes) != 0xFFFF) {
    ++stats_.bad_ip_header;
    return false;
  }
  if (ip[9] != kProtocolUdp) {
    ++stats_.not_udp;
    return false;
  }
  const std::span<const std::uint8_t> payload = packet.subspan(header_bytes, total_bytes - header_bytes);
  const std::uint16_t flags_offset = load_be_u16(ip + 6);
  const bool more_fragments = (flags_offset & 0x2000U) != 0;
  const std::size_t offset_bytes = static_cast<std::size_t>(flags_offset & 0x1FFFU) * 8;
  if (!more_fragments && offset_bytes == 0) return udp(stamp_ns, ip, payload, out);

  ++stats_.fragments;
  if ((more_fragments && (payload.size() % 8 != 0 || payload.empty())) || offset_bytes + payload.size() > 65'515) {
    ++stats_.fragments_bad;
    return false;
  }
  const Key key{be32(ip + 12), be32(ip + 16), load_be_u16(ip + 4)};
  auto it = pending_.find(key);
  if (it == pending_.end()) {
    if (pending_.size() >= kMaxPendingReassemblies) {
      // Drop the oldest set: a capture full of unmatched fragments must not grow without bound.
      auto oldest = std::min_element(pending_.begin(), pending_.end(), [](const auto& a, const auto& b) {
        return a.second.first_ns < b.second.first_ns;
      });
      pending_.erase(oldest);
      ++stats_.reassembly_expired;
    }
    it = pending_.emplace(key, Reassembly{}).first;
    it->second.first_ns = stamp_ns;
  }
  Reassembly& r = it->second;
  const std::size_t end = offset_bytes + payload.size();
  // A second last fragment, a last fragment ending before data already held, or data past the end: corrupt.
  if ((r.have_last && end > r.total) || (!more_fragments && (r.have_last || end < r.data.size()))) {
    ++stats_.fragments_bad;
    pending_.erase(it);
    return false;
  }
  if (r.data.size() < end) {
    r.data.resize(end, 0);
    r.have_block.resize((end + 7) / 8, 0);
  }
  const std::size_t first_block = offset_bytes / 8;
  const std::size_t blocks = (payload.size() + 7) / 8;
  for (std::size_t b = first_block; b < first_block + blocks; ++b) {
    if (r.have_block[b] != 0) {
      // RFC 5722 treats overlaps as an attack on IPv6; for a capture, take it as a corrupt set.
      ++stats_.fragments_bad;
      pending_.erase(it);
      return false;
    }
    r.have_block[b] = 1;
  }
  std::copy(payload.begin(), payload.end(), r.data.begin() + static_cast<std::ptrdiff_t>(offset_bytes));
  if (!more_fragments) {
    r.have_last = true;
    r.total = end;
  }
  if (!r.have_last || r.data.size() != r.total ||
      !std::all_of(r.have_block.begin(), r.have_block.end(), [](std::uint8_t h) { return h != 0; })) {
    return false;
  }
  done_ = std::move(r.data);
  pending_.erase(it);
  ++stats_.reassembled;
  return udp(stamp_ns, ip, done_, out);
}

bool UdpExtractor::udp(TimeNs stamp_ns, const std::uint8_t* ip, std::span<const std::uint8_t> payload,
                       UdpDatagram& out) {
  if (payload.size() < kUdpHeaderBytes) {
    ++stats_.bad_udp_header;
    return false;
  }
  const std::size_t udp_bytes = load_be_u16(payload.data() + 4);
  if (udp_bytes < kUdpHeaderBytes || udp_bytes > payload.size()) {
    ++stats_.bad_udp_header;
    return false;
  }
  out.stamp_ns = stamp_ns;
  std::copy(ip + 12, ip + 16, out.source.begin());
  std::copy(ip + 16, ip + 20, out.destination.begin());
  out.source_port = load_be_u16(payload.data());
  out.destination_port = load_be_u16(payload.data() + 2);
  out.payload = payload.subspan(kUdpHeaderBytes, udp_bytes - kUdpHeaderBytes);
  ++stats_.datagrams;
  return true;
}

void UdpExtractor::expire(TimeNs now_ns) {
  for (auto it = pending_.begin(); it != pending_.end();) {
    if (now_ns - it->second.first_ns > kReassemblyTimeoutNs) {
      ++stats_.reassembly_expired;
      it = pending_.erase(it);
    } else {
      ++it;
    }
  }
}

void UdpExtractor::finish() {
  stats_.reassembly_expired += pending_.size();
  pending_.clear();
}

std::vector<std::vector<std::uint8_t>> build_udp_frames(const UdpFrameSpec& spec,
                                                        std::span<const std::uint8_t> payload) {
  std::vector<std::vector<std::uint8_t>> frames;
  const std::size_t udp_bytes = kUdpHeaderBytes + payload.size();
  if (udp_bytes + kIpHeaderBytes > 65'535 || spec.mtu_bytes < 68) return frames;
  std::vector<std::uint8_t> udp(udp_bytes);
  store_be_u16(udp.data(), spec.source_port);
  store_be_u16(udp.data() + 2, spec.destination_port);
  store_be_u16(udp.data() + 4, static_cast<std::uint16_t>(udp_bytes));
  store_be_u16(udp.data() + 6, 0);
  std::copy(payload.begin(), payload.end(), udp.begin() + kUdpHeaderBytes);

  const std::size_t mtu = std::min<std::size_t>(spec.mtu_bytes, 65'535);
  const std::size_t max_fragment = (mtu - kIpHeaderBytes) / 8 * 8;
  for (std::size_t offset = 0; offset < udp_bytes;) {
    const bool fits = udp_bytes - offset <= mtu - kIpHeaderBytes;
    const std::size_t n = fits ? udp_bytes - offset : max_fragment;
    std::array<std::uint8_t, kEthernetHeaderBytes + kIpHeaderBytes> h{};
    // 02:00:00:00:00:02 ← 02:00:00:00:00:01: locally administered MACs (the capture never saw the real ones).
    h[0] = 0x02;
    h[5] = 0x02;
    h[6] = 0x02;
    h[11] = 0x01;
    store_be_u16(h.data() + 12, kEtherTypeIpv4);
    std::uint8_t* ip = h.data() + kEthernetHeaderBytes;
    ip[0] = 0x45;
    store_be_u16(ip + 2, static_cast<std::uint16_t>(kIpHeaderBytes + n));
    store_be_u16(ip + 4, spec.ip_id);
    const bool more = offset + n < udp_bytes;
    // Unfragmented datagrams carry DF, as Linux sends them with path-MTU discovery.
    const std::uint16_t flags = (offset == 0 && !more) ? 0x4000 : (more ? 0x2000 : 0);
    store_be_u16(ip + 6, static_cast<std::uint16_t>(flags | (offset / 8)));
    ip[8] = 64;
    ip[9] = kProtocolUdp;
    std::copy(spec.source.begin(), spec.source.end(), ip + 12);
    std::copy(spec.destination.begin(), spec.destination.end(), ip + 16);
    store_be_u16(ip + 10, static_cast<std::uint16_t>(~ones_complement_sum(ip, kIpHeaderBytes)));
    std::vector<std::uint8_t> f(h.begin(), h.end());
    f.insert(f.end(), udp.begin() + static_cast<std::ptrdiff_t>(offset),
             udp.begin() + static_cast<std::ptrdiff_t>(offset + n));
    frames.push_back(std::move(f));
    offset += n;
  }
  return frames;
}

}  // namespace ballast::wire
