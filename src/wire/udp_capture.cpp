#include "wire/udp_capture.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <optional>

#include <arpa/inet.h>

#include "drivers/io/clock.hpp"
#include "drivers/io/udp_socket.hpp"
#include "wire/pcap_file.hpp"
#include "wire/udp_frames.hpp"

namespace ballast::wire {
namespace {

namespace io = drivers::io;

void sleep_until(TimeNs deadline_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerS);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

bool stopped(const std::atomic<bool>* stop) { return stop != nullptr && stop->load(std::memory_order_relaxed); }

Ipv4Address to_address(const in_addr& a) {
  Ipv4Address out{};
  const std::uint32_t host = ntohl(a.s_addr);
  out = {static_cast<std::uint8_t>(host >> 24), static_cast<std::uint8_t>(host >> 16),
         static_cast<std::uint8_t>(host >> 8), static_cast<std::uint8_t>(host)};
  return out;
}

}  // namespace

Result<sockaddr_in> parse_host_port(const std::string& text) {
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    return Error{"'" + text + "' is not HOST:PORT (e.g. 127.0.0.1:7502)"};
  }
  const std::string port_text = text.substr(colon + 1);
  long port = 0;
  for (const char c : port_text) {
    if (c < '0' || c > '9' || port > 65535) return Error{"port '" + port_text + "' is not a number in 1…65535"};
    port = port * 10 + (c - '0');
  }
  if (port < 1 || port > 65535) return Error{"port '" + port_text + "' is not a number in 1…65535"};
  std::string host = text.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  auto address = io::ipv4_address(host, static_cast<std::uint16_t>(port));
  if (!address.ok()) return Error{"host '" + host + "' is not a dotted IPv4 address"};
  return address;
}

Result<RecordStats> record_udp(const RecordOptions& options, const std::filesystem::path& pcap) {
  if (options.ports.empty()) return Error{"record: no port to listen on"};
  std::vector<io::UdpSocket> sockets;
  std::vector<std::uint16_t> bound;
  for (const std::uint16_t port : options.ports) {
    io::UdpConfig config;
    config.bind_address = options.bind_address;
    config.port = port;
    config.batch = 32;
    config.max_datagram_bytes = 65'536;
    auto socket = io::UdpSocket::open(config);
    if (!socket.ok()) return socket.error();
    bound.push_back(socket->local_port());
    sockets.push_back(std::move(socket).value());
  }
  auto local = io::ipv4_address(options.bind_address, 0);
  if (!local.ok()) return local.error();
  auto writer = PcapWriter::create(pcap);
  if (!writer.ok()) return writer.error();
  if (options.on_ready) options.on_ready(bound);

  RecordStats stats;
  const TimeNs start_ns = io::monotonic_now_ns();
  std::uint16_t ip_id = 0;
  const bool limited = options.max_datagrams != 0;
  while (!stopped(options.stop) && (!limited || stats.datagrams < options.max_datagrams)) {
    const TimeNs now = io::monotonic_now_ns();
    if (options.duration_ns > 0 && now - start_ns >= options.duration_ns) break;
    for (std::size_t k = 0; k < sockets.size(); ++k) {
      // Short waits on each socket: the loop notices stop and the deadline within ~10 ms.
      const TimeNs wait_ns = k == 0 ? 10 * kNsPerMs : 0;
      for (const io::Datagram& d : sockets[k].receive(wait_ns)) {
        if (d.truncated) {
          ++stats.truncated;
          continue;
        }
        UdpFrameSpec spec;
        spec.source = to_address(d.source.sin_addr);
        spec.source_port = ntohs(d.source.sin_port);
        spec.destination = to_address(local->sin_addr);
        spec.destination_port = bound[k];
        spec.ip_id = ip_id++;
        for (const auto& frame : build_udp_frames(spec, d.bytes)) {
          if (Status s = writer->write(d.kernel_stamp_ns, frame); !s.ok()) return s.error();
        }
        ++stats.datagrams;
        stats.bytes += d.bytes.size();
        if (limited && stats.datagrams >= options.max_datagrams) break;
      }
      if (limited && stats.datagrams >= options.max_datagrams) break;
    }
  }
  stats.elapsed_ns = io::monotonic_now_ns() - start_ns;
  if (Status s = writer->close(); !s.ok()) return s.error();
  return stats;
}

Result<ReplayStats> replay_pcap(const std::filesystem::path& pcap, const ReplayOptions& options) {
  if (!(options.rate >= 0.0) || !std::isfinite(options.rate)) return Error{"replay: rate must be >= 0"};
  auto sender = io::UdpSocket::open({"0.0.0.0", 0, 1 << 20, 1, 64});
  if (!sender.ok()) return sender.error();
  ReplayStats stats;
  const TimeNs start_ns = io::monotonic_now_ns();
  TimeNs pass_origin_ns = start_ns;  // monotonic time of the current pass's first datagram
  while (!stopped(options.stop)) {
    auto reader = PcapReader::open(pcap);
    if (!reader.ok()) return reader.error();
    UdpExtractor extractor(reader->link_type());
    PcapRecord record;
    UdpDatagram d;
    std::optional<TimeNs> first_stamp;
    TimeNs last_stamp = 0;
    TimeNs gap_sum_ns = 0;
    std::uint64_t gaps = 0;
    PcapReader::Next next;
    while (!stopped(options.stop) && (next = reader->next(record)) == PcapReader::Next::kRecord) {
      if (!extractor.offer(record.stamp_ns, record.bytes, d)) continue;
      const ReplayTarget* target = nullptr;
      for (const auto& t : options.targets) {
        if (t.capture_port == d.destination_port) target = &t;
      }
      if (target == nullptr) {
        ++stats.other_ports;
        continue;
      }
      if (!first_stamp) first_stamp = d.stamp_ns;
      if (d.stamp_ns > last_stamp && last_stamp != 0) {
        gap_sum_ns += d.stamp_ns - last_stamp;
        ++gaps;
      }
      last_stamp = std::max(last_stamp, d.stamp_ns);
      if (options.rate > 0.0) {
        const double offset_ns = static_cast<double>(d.stamp_ns - *first_stamp) / options.rate;
        sleep_until(pass_origin_ns + static_cast<TimeNs>(offset_ns));
      }
      if (sender->send_to(d.payload, target->destination)) {
        ++stats.datagrams_sent;
      } else {
        ++stats.send_errors;
      }
    }
    ++stats.passes;
    if (next == PcapReader::Next::kError) {
      stats.read_error = reader->error();
      break;
    }
    if (first_stamp) stats.capture_span_ns = last_stamp - *first_stamp;
    if (!options.loop || (options.max_loops != 0 && stats.passes >= options.max_loops) || !first_stamp) break;
    // The next pass starts one mean packet gap after this one ended, as if the sensor kept sending.
    const TimeNs gap_ns = gaps == 0 ? 0 : gap_sum_ns / static_cast<TimeNs>(gaps);
    if (options.rate > 0.0) {
      pass_origin_ns += static_cast<TimeNs>(static_cast<double>(stats.capture_span_ns + gap_ns) / options.rate);
    }
  }
  stats.elapsed_ns = io::monotonic_now_ns() - start_ns;
  return stats;
}

}  // namespace ballast::wire
