#include "wire/pcap_file.hpp"

#include <cerrno>
#include <cstring>

#include <pcap/pcap.h>

namespace ballast::wire {

const char* to_string(LinkType link) {
  switch (link) {
    case LinkType::kEthernet:
      return "Ethernet";
    case LinkType::kLinuxSll:
      return "Linux cooked capture (SLL)";
    case LinkType::kRawIpv4:
      return "raw IP";
  }
  return "?";
}

void PcapReader::Closer::operator()(pcap* p) const { pcap_close(p); }
void PcapWriter::Closer::operator()(pcap* p) const { pcap_close(p); }
void PcapWriter::Closer::operator()(pcap_dumper* d) const { pcap_dump_close(d); }

Result<PcapReader> PcapReader::open(const std::filesystem::path& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return Error{path.string() + ": cannot open (" + std::strerror(errno) + ")"};
  return adopt(file, path.string(), nullptr);
}

Result<PcapReader> PcapReader::open_memory(std::span<const std::uint8_t> bytes, const std::string& name) {
  auto memory = std::make_shared<std::vector<std::uint8_t>>(bytes.begin(), bytes.end());
  if (memory->empty()) return Error{name + ": empty file (no pcap global header)"};
  std::FILE* file = fmemopen(memory->data(), memory->size(), "rb");
  if (file == nullptr) return Error{name + ": cannot open in memory (" + std::strerror(errno) + ")"};
  return adopt(file, name, std::move(memory));
}

Result<PcapReader> PcapReader::adopt(std::FILE* file, std::string name,
                                     std::shared_ptr<std::vector<std::uint8_t>> memory) {
  char errbuf[PCAP_ERRBUF_SIZE] = {};
  // Nanosecond precision: libpcap scales microsecond files up, so stamps are ns either way.
  pcap* handle = pcap_fopen_offline_with_tstamp_precision(file, PCAP_TSTAMP_PRECISION_NANO, errbuf);
  if (handle == nullptr) {
    std::fclose(file);
    return Error{name + ": not a readable pcap capture (" + errbuf + ")"};
  }
  PcapReader reader;
  reader.handle_.reset(handle);  // owns `file` from here (pcap_close closes it)
  reader.memory_ = std::move(memory);
  reader.name_ = std::move(name);
  const int dlt = pcap_datalink(handle);
  switch (dlt) {
    case DLT_EN10MB:
      reader.link_ = LinkType::kEthernet;
      break;
    case DLT_LINUX_SLL:
      reader.link_ = LinkType::kLinuxSll;
      break;
    case DLT_RAW:
      reader.link_ = LinkType::kRawIpv4;
      break;
    default: {
      const char* dlt_name = pcap_datalink_val_to_name(dlt);
      const char* description = pcap_datalink_val_to_description(dlt);
      return Error{reader.name_ + ": link type " + std::to_string(dlt) + " (" + (dlt_name ? dlt_name : "unnamed") +
                   (description ? std::string(": ") + description : std::string()) +
                   ") is not supported; Ethernet (EN10MB), Linux cooked (LINUX_SLL) and raw IP captures are"};
    }
  }
  return reader;
}

PcapReader::Next PcapReader::next(PcapRecord& out) {
  if (!error_.empty()) return Next::kError;
  pcap_pkthdr* header = nullptr;
  const u_char* data = nullptr;
  const int rc = pcap_next_ex(handle_.get(), &header, &data);
  if (rc == PCAP_ERROR_BREAK) return Next::kEnd;
  if (rc != 1) {
    error_ = name_ + ": record " + std::to_string(records_ + 1) + ": " + pcap_geterr(handle_.get());
    return Next::kError;
  }
  ++records_;
  out.stamp_ns = static_cast<TimeNs>(header->ts.tv_sec) * kNsPerS + static_cast<TimeNs>(header->ts.tv_usec);
  out.bytes = std::span<const std::uint8_t>(data, header->caplen);
  out.original_bytes = header->len;
  return Next::kRecord;
}

Result<PcapWriter> PcapWriter::create(const std::filesystem::path& path) {
  PcapWriter writer;
  writer.name_ = path.string();
  writer.handle_.reset(
      pcap_open_dead_with_tstamp_precision(DLT_EN10MB, static_cast<int>(kSnapLength), PCAP_TSTAMP_PRECISION_MICRO));
  if (!writer.handle_) return Error{writer.name_ + ": libpcap could not create a capture handle"};
  pcap_dumper* dumper = pcap_dump_open(writer.handle_.get(), path.c_str());
  if (dumper == nullptr) return Error{writer.name_ + ": cannot create (" + pcap_geterr(writer.handle_.get()) + ")"};
  writer.dumper_.reset(dumper);
  return writer;
}

Status PcapWriter::write(TimeNs stamp_ns, std::span<const std::uint8_t> frame) {
  if (!dumper_) return Error{name_ + ": already closed"};
  if (frame.size() > kSnapLength) return Error{name_ + ": frame of " + std::to_string(frame.size()) + " bytes"};
  pcap_pkthdr header{};
  header.ts.tv_sec = static_cast<time_t>(stamp_ns / kNsPerS);
  header.ts.tv_usec = static_cast<suseconds_t>((stamp_ns % kNsPerS) / kNsPerUs);
  header.caplen = static_cast<bpf_u_int32>(frame.size());
  header.len = header.caplen;
  pcap_dump(reinterpret_cast<u_char*>(dumper_.get()), &header, frame.data());
  if (std::ferror(pcap_dump_file(dumper_.get())) != 0) return Error{name_ + ": write error"};
  ++records_;
  return {};
}

Status PcapWriter::close() {
  if (!dumper_) return {};
  const bool flushed = pcap_dump_flush(dumper_.get()) == 0;
  dumper_.reset();
  if (!flushed) return Error{name_ + ": could not flush the capture to disk"};
  return {};
}

}  // namespace ballast::wire
