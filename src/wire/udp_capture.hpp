#pragma once
// Recording UDP traffic into a pcap file and replaying a pcap file's UDP datagrams onto the network, so a
// recorded sensor can feed ballast-fc or the HIL rig (ouster-cli's `record` / `replay`, for Ballast).
//
// record: binds plain UDP sockets (no root, no libpcap live capture needed) and writes each datagram as the
//   Ethernet/IPv4/UDP frame that carried it (source address and port as received, destination the bound
//   address and port), time-stamped with the kernel's receive time (SO_TIMESTAMPNS).
// replay: sends the datagrams of a capture (fragments reassembled) to new destinations, one per original
//   destination port, keeping the capture's timing scaled by `rate` (clock_nanosleep on absolute
//   CLOCK_MONOTONIC deadlines, so the timing does not drift over a long file).
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include <netinet/in.h>

#include "core/result.hpp"
#include "core/time.hpp"

namespace ballast::wire {

struct RecordOptions {
  std::string bind_address = "0.0.0.0";
  std::vector<std::uint16_t> ports;  ///< 0 = the kernel picks (tests); read them in on_ready
  TimeNs duration_ns = 0;            ///< 0 = until `stop` (or max_datagrams)
  std::uint64_t max_datagrams = 0;   ///< 0 = no limit
  const std::atomic<bool>* stop = nullptr;
  /// Called once every socket is bound, with the ports actually bound (same order as `ports`).
  std::function<void(std::span<const std::uint16_t> ports)> on_ready;
};

struct RecordStats {
  std::uint64_t datagrams = 0;
  std::uint64_t bytes = 0;
  std::uint64_t truncated = 0;  ///< larger than 65,507 bytes: cannot happen over IPv4, counted if it does
  TimeNs elapsed_ns = 0;
};

/// Records until the duration passes, max_datagrams arrived or *stop becomes true.
Result<RecordStats> record_udp(const RecordOptions& options, const std::filesystem::path& pcap);

struct ReplayTarget {
  std::uint16_t capture_port = 0;  ///< datagrams sent to this port in the capture …
  sockaddr_in destination{};       ///< … go here
};

struct ReplayOptions {
  std::vector<ReplayTarget> targets;
  double rate = 1.0;            ///< 1 = the capture's own timing, 2 = twice as fast; 0 = as fast as possible
  bool loop = false;            ///< start again at the end (until `stop`, or max_loops)
  std::uint64_t max_loops = 0;  ///< with loop: 0 = no limit
  const std::atomic<bool>* stop = nullptr;
};

struct ReplayStats {
  std::uint64_t datagrams_sent = 0;
  std::uint64_t other_ports = 0;  ///< datagrams to ports without a target: not sent
  std::uint64_t send_errors = 0;
  std::uint64_t passes = 0;  ///< times through the file
  TimeNs elapsed_ns = 0;
  TimeNs capture_span_ns = 0;  ///< first to last datagram in the file
  std::string read_error;      ///< the file stopped being readable part-way (what came before was sent)
};

/// Replays a capture. Fails only when the file cannot be opened as a pcap or no socket can be opened.
Result<ReplayStats> replay_pcap(const std::filesystem::path& pcap, const ReplayOptions& options);

/// "HOST:PORT" (dotted IPv4) → address; errors say which part is wrong.
Result<sockaddr_in> parse_host_port(const std::string& text);

}  // namespace ballast::wire
