#pragma once
// libpcap capture files (the format of tcpdump, Wireshark and the Ouster SDK's recordings), read and
// written through libpcap itself (Debian libpcap-dev) so every file a real tool writes is read the way
// that tool's own library reads it.
//
// Link types read: Ethernet (DLT_EN10MB, with or without one 802.1Q tag), Linux cooked capture
// (DLT_LINUX_SLL, what `tcpdump -i any` writes) and raw IPv4 (DLT_RAW). Anything else is refused at
// open() with the link type's name. Files written are Ethernet, microsecond time stamps (pcap 2.4, the
// variant every reader understands).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/result.hpp"
#include "core/time.hpp"

struct pcap;
struct pcap_dumper;

namespace ballast::wire {

/// The link layers UdpExtractor understands.
enum class LinkType : std::uint8_t { kEthernet, kLinuxSll, kRawIpv4 };
[[nodiscard]] const char* to_string(LinkType link);

/// One captured link-layer frame. `bytes` views the reader's buffer until the next call to next().
struct PcapRecord {
  TimeNs stamp_ns = 0;                  ///< capture time, ns since the Unix epoch
  std::span<const std::uint8_t> bytes;  ///< the captured part (caplen)
  std::uint32_t original_bytes = 0;     ///< the frame's length on the wire (len ≥ caplen)
};

class PcapReader {
 public:
  /// Opens a capture file. Errors name the file and say why (not a pcap file, unsupported link type, …).
  static Result<PcapReader> open(const std::filesystem::path& path);
  /// Opens a capture held in memory (tests, fuzzing); `name` stands for the file in messages.
  static Result<PcapReader> open_memory(std::span<const std::uint8_t> bytes, const std::string& name);

  enum class Next : std::uint8_t { kRecord, kEnd, kError };
  /// The next record. kError ends the file: error() then says what and at which record (a truncated
  /// file reads "FILE: record 17: truncated dump file; ...").
  Next next(PcapRecord& out);

  [[nodiscard]] LinkType link_type() const { return link_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  [[nodiscard]] std::uint64_t records() const { return records_; }
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  struct Closer {
    void operator()(pcap* p) const;
  };
  static Result<PcapReader> adopt(std::FILE* file, std::string name, std::shared_ptr<std::vector<std::uint8_t>> memory);
  PcapReader() = default;
  std::unique_ptr<pcap, Closer> handle_;
  std::shared_ptr<std::vector<std::uint8_t>> memory_;  // keeps an fmemopen buffer alive
  LinkType link_ = LinkType::kEthernet;
  std::string name_;
  std::string error_;
  std::uint64_t records_ = 0;
};

/// Writes an Ethernet capture, record by record (pcap_dump), flushed on close() or destruction.
class PcapWriter {
 public:
  static constexpr std::uint32_t kSnapLength = 262'144;  ///< tcpdump's default; larger than any UDP datagram
  static Result<PcapWriter> create(const std::filesystem::path& path);

  /// Appends one Ethernet frame captured at `stamp_ns` (ns since the epoch).
  Status write(TimeNs stamp_ns, std::span<const std::uint8_t> frame);
  /// Flushes and closes the file; errors name it.
  Status close();
  [[nodiscard]] std::uint64_t records() const { return records_; }

 private:
  struct Closer {
    void operator()(pcap* p) const;
    void operator()(pcap_dumper* d) const;
  };
  PcapWriter() = default;
  std::unique_ptr<pcap, Closer> handle_;
  std::unique_ptr<pcap_dumper, Closer> dumper_;
  std::string name_;
  std::uint64_t records_ = 0;
};

}  // namespace ballast::wire
