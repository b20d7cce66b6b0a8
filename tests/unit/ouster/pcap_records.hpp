#pragma once
// A minimal libpcap-file reader for the tests: enough to pull UDP payloads out of the real Ouster
// captures in shared/data (global header 24 B, per record 16 B, Ethernet II 14 B + IPv4 + UDP 8 B).
// Issue 11 adds the full tool; this reader only has to feed real packets to the parser.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace ballast::test {

struct UdpRecord {
  std::uint16_t destination_port = 0;
  std::vector<std::uint8_t> payload;
};

/// Every IPv4/UDP payload in the capture, in file order. Empty when the file cannot be read.
inline std::vector<UdpRecord> read_pcap_udp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  const std::vector<std::uint8_t> d((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<UdpRecord> out;
  if (d.size() < 24 || !(d[0] == 0xD4 && d[1] == 0xC3 && d[2] == 0xB2 && d[3] == 0xA1)) return out;  // LE, µs
  auto u32 = [&](std::size_t at) {
    return static_cast<std::uint32_t>(d[at] | (d[at + 1] << 8) | (d[at + 2] << 16)) |
           (static_cast<std::uint32_t>(d[at + 3]) << 24);
  };
  std::size_t off = 24;
  while (off + 16 <= d.size()) {
    const std::size_t incl = u32(off + 8);
    off += 16;
    if (off + incl > d.size()) break;
    const std::uint8_t* p = d.data() + off;
    off += incl;
    if (incl < 14 + 20 + 8 || p[12] != 0x08 || p[13] != 0x00) continue;  // IPv4 only
    const std::size_t ihl = static_cast<std::size_t>(p[14] & 0x0F) * 4;
    if (p[14 + 9] != 17 || incl < 14 + ihl + 8) continue;  // UDP only
    const std::uint8_t* udp = p + 14 + ihl;
    const std::size_t udp_len = static_cast<std::size_t>((udp[4] << 8) | udp[5]);
    if (udp_len < 8 || 14 + ihl + udp_len > incl) continue;
    UdpRecord r;
    r.destination_port = static_cast<std::uint16_t>((udp[2] << 8) | udp[3]);
    r.payload.assign(udp + 8, udp + udp_len);
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace ballast::test
