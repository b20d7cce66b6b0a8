#pragma once
// UDP datagrams out of captured link-layer frames, and back into Ethernet frames for a capture file.
//
// Reading (RFC 791 IPv4, RFC 768 UDP, IEEE 802.3 / 802.1Q): Ethernet II, one VLAN tag, Linux SLL or raw IP
// → IPv4 (header checksum verified) → fragments reassembled (RFC 815: 8-byte blocks, the last fragment
// gives the length; 30 s to complete as Linux's ipfrag_time) → UDP. Everything else (ARP, IPv6, TCP, …) is
// skipped and counted by kind, never an error: a capture of a sensor network holds other traffic.
// The UDP checksum is not verified: captures on the sending host carry the pre-offload placeholder.
#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "core/time.hpp"
#include "wire/pcap_file.hpp"

namespace ballast::wire {

using Ipv4Address = std::array<std::uint8_t, 4>;
[[nodiscard]] std::string to_string(const Ipv4Address& address);

struct UdpDatagram {
  TimeNs stamp_ns = 0;  ///< capture time of the frame that completed it
  Ipv4Address source{};
  Ipv4Address destination{};
  std::uint16_t source_port = 0;
  std::uint16_t destination_port = 0;
  std::span<const std::uint8_t> payload;  ///< valid until the next offer()
};

struct UdpExtractStats {
  std::uint64_t frames = 0;
  std::uint64_t truncated_frames = 0;    ///< captured shorter than the IP packet (snap length): dropped
  std::uint64_t not_ipv4 = 0;            ///< ARP, IPv6, LLDP, …: skipped
  std::uint64_t not_udp = 0;             ///< TCP, ICMP, …: skipped
  std::uint64_t bad_ip_header = 0;       ///< version, header length, total length or header checksum wrong
  std::uint64_t bad_udp_header = 0;      ///< UDP length outside the IP payload
  std::uint64_t fragments = 0;           ///< IPv4 fragments seen
  std::uint64_t reassembled = 0;         ///< datagrams completed from fragments
  std::uint64_t fragments_bad = 0;       ///< offset/length inconsistent, overlapping or beyond 65535 B
  std::uint64_t reassembly_expired = 0;  ///< fragment sets never completed (timed out or at the end)
  std::uint64_t datagrams = 0;           ///< UDP datagrams delivered
};

class UdpExtractor {
 public:
  static constexpr TimeNs kReassemblyTimeoutNs = 30 * kNsPerS;
  static constexpr std::size_t kMaxPendingReassemblies = 64;

  explicit UdpExtractor(LinkType link) : link_(link) {}

  /// Offers one captured frame. Returns true and fills `out` when it carries (or completes) a UDP datagram.
  bool offer(TimeNs stamp_ns, std::span<const std::uint8_t> frame, UdpDatagram& out);
  /// End of the capture: fragment sets still open are counted as expired.
  void finish();
  [[nodiscard]] const UdpExtractStats& stats() const { return stats_; }

 private:
  struct Reassembly {
    TimeNs first_ns = 0;
    std::vector<std::uint8_t> data;        // IP payload bytes (after the IP header)
    std::vector<std::uint8_t> have_block;  // one byte per 8-byte block
    std::size_t total = 0;                 // known once the last fragment (MF = 0) arrived
    bool have_last = false;
  };
  bool ipv4(TimeNs stamp_ns, std::span<const std::uint8_t> packet, UdpDatagram& out);
  bool udp(TimeNs stamp_ns, const std::uint8_t* ip_header, std::span<const std::uint8_t> ip_payload, UdpDatagram& out);
  void expire(TimeNs now_ns);

  LinkType link_;
  UdpExtractStats stats_;
  using Key = std::tuple<std::uint32_t, std::uint32_t, std::uint16_t>;  // source, destination, IP id (UDP only)
  std::map<Key, Reassembly> pending_;
  std::vector<std::uint8_t> done_;  // the last reassembled payload (out.payload views it)
};

/// Builds Ethernet II / IPv4 / UDP frames around a payload, as a capture of the sender's wire shows them:
/// unfragmented when it fits `mtu_bytes` (the IP packet size), otherwise split into RFC 791 fragments.
/// IP header checksums are computed; the UDP checksum is 0 ("not computed", allowed over IPv4).
struct UdpFrameSpec {
  Ipv4Address source{127, 0, 0, 1};
  Ipv4Address destination{127, 0, 0, 1};
  std::uint16_t source_port = 0;
  std::uint16_t destination_port = 0;
  std::uint16_t ip_id = 0;
  std::size_t mtu_bytes = 65'535;  ///< ≥ 68 (RFC 791 minimum)
};
/// The frames (one, or the fragments in order) for `payload` (at most 65,507 bytes).
std::vector<std::vector<std::uint8_t>> build_udp_frames(const UdpFrameSpec& spec,
                                                        std::span<const std::uint8_t> payload);

}  // namespace ballast::wire
