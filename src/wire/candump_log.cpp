#include "wire/candump_log.hpp"

#include <cstdio>

#include "drivers/autopilot/dronecan_node.hpp"

namespace ballast::wire {
namespace {

namespace can = drivers::dronecan;

int hex_digit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

std::string quoted(std::string_view s) { return "'" + std::string(s.substr(0, 40)) + (s.size() > 40 ? "…'" : "'"); }

/// What the reassembler's counters say went wrong between two snapshots (empty when nothing did).
std::string reassembler_complaint(const can::ReassemblerStats& before, const can::ReassemblerStats& after) {
  if (after.bad_crc > before.bad_crc) return "transfer CRC mismatch: multi-frame transfer dropped";
  if (after.toggle_errors > before.toggle_errors) return "toggle bit out of sequence: frame dropped";
  if (after.missing_start > before.missing_start) return "continuation frame without a start frame: dropped";
  if (after.wrong_transfer_id > before.wrong_transfer_id) return "frame of another transfer id: dropped";
  if (after.interrupted > before.interrupted) return "a new start frame interrupted an unfinished transfer";
  if (after.timeouts > before.timeouts) return "unfinished transfer timed out (2 s): dropped";
  if (after.too_long > before.too_long) return "transfer longer than the reassembly buffer: dropped";
  if (after.no_slot > before.no_slot) return "more concurrent transfers than reassembly slots: dropped";
  if (after.short_first_frame > before.short_first_frame) return "multi-frame start without room for its CRC";
  if (after.empty_frames > before.empty_frames) return "frame without a tail byte (no data)";
  return {};
}

}  // namespace

Result<CandumpKind> parse_candump_line(std::string_view line, CandumpLine& out) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.remove_suffix(1);
  std::size_t i = 0;
  while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
  if (i == line.size()) return CandumpKind::kBlank;
  // (seconds.micros)
  if (line[i] != '(') return Error{"expected '(seconds.microseconds)' at the start, got " + quoted(line.substr(i))};
  const std::size_t close = line.find(')', i);
  if (close == std::string_view::npos) return Error{"time stamp without ')'"};
  const std::string_view stamp = line.substr(i + 1, close - i - 1);
  const std::size_t dot = stamp.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot > 12 || stamp.size() - dot - 1 != 6) {
    return Error{"time stamp " + quoted(stamp) + " is not seconds.microseconds (6 digits after the point)"};
  }
  TimeNs seconds = 0;
  TimeNs micros = 0;
  for (std::size_t k = 0; k < stamp.size(); ++k) {
    if (k == dot) continue;
    if (stamp[k] < '0' || stamp[k] > '9') return Error{"time stamp " + quoted(stamp) + " is not a decimal number"};
    TimeNs& target = k < dot ? seconds : micros;
    target = target * 10 + (stamp[k] - '0');
  }
  out.stamp_ns = seconds * kNsPerS + micros * kNsPerUs;
  // interface
  std::size_t j = close + 1;
  while (j < line.size() && line[j] == ' ') ++j;
  const std::size_t iface_end = line.find(' ', j);
  if (j >= line.size() || iface_end == std::string_view::npos) return Error{"missing interface name or frame"};
  out.interface = std::string(line.substr(j, iface_end - j));
  j = iface_end;
  while (j < line.size() && line[j] == ' ') ++j;
  const std::string_view text = line.substr(j);
  const std::size_t hash = text.find('#');
  if (hash == std::string_view::npos) return Error{"frame " + quoted(text) + " has no '#' between identifier and data"};
  const std::string_view id_text = text.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) {
    return Error{"identifier " + quoted(id_text) + " must have 3 (standard) or 8 (extended) hex digits"};
  }
  std::uint32_t id = 0;
  for (const char c : id_text) {
    const int v = hex_digit(c);
    if (v < 0) return Error{"identifier " + quoted(id_text) + " is not hexadecimal"};
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  out.frame = can_frame{};
  if (id_text.size() == 3) {
    if (id > CAN_SFF_MASK) return Error{"standard identifier " + quoted(id_text) + " exceeds 0x7FF"};
    out.frame.can_id = id;
  } else if ((id & CAN_ERR_FLAG) != 0) {
    out.frame.can_id = (id & (CAN_ERR_MASK | CAN_ERR_FLAG));  // error frame, as candump prints it
  } else {
    if (id > CAN_EFF_MASK) return Error{"extended identifier " + quoted(id_text) + " exceeds 29 bits"};
    out.frame.can_id = id | CAN_EFF_FLAG;
  }
  std::string_view data = text.substr(hash + 1);
  if (!data.empty() && data[0] == '#') return CandumpKind::kCanFd;
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    out.frame.can_id |= CAN_RTR_FLAG;
    out.frame.can_dlc = 0;
    if (data.size() >= 2) {
      const int n = hex_digit(data[1]);
      if (n < 0 || n > 8) return Error{"remote frame length " + quoted(data.substr(1)) + " is not 0…8"};
      out.frame.can_dlc = static_cast<std::uint8_t>(n);
    }
    return CandumpKind::kFrame;
  }
  std::size_t n = 0;
  for (std::size_t k = 0; k < data.size();) {
    if (data[k] == '.') {
      ++k;
      continue;
    }
    if (data[k] == '_') break;  // "_<dlc>": a raw DLC above 8 for an 8-byte frame (candump -8); ignored
    if (k + 1 >= data.size()) return Error{"data " + quoted(data) + " has an odd number of hex digits"};
    const int hi = hex_digit(data[k]);
    const int lo = hex_digit(data[k + 1]);
    if (hi < 0 || lo < 0) return Error{"data " + quoted(data) + " is not hexadecimal"};
    if (n == 8) return Error{"data " + quoted(data) + " is longer than 8 bytes (a CAN FD frame is written '##')"};
    out.frame.data[n++] = static_cast<std::uint8_t>((hi << 4) | lo);
    k += 2;
  }
  out.frame.can_dlc = static_cast<std::uint8_t>(n);
  return CandumpKind::kFrame;
}

std::string format_candump_line(TimeNs stamp_ns, const std::string& interface, const can_frame& frame) {
  char head[64];
  std::snprintf(head, sizeof head, "(%lld.%06lld) ", static_cast<long long>(stamp_ns / kNsPerS),
                static_cast<long long>((stamp_ns % kNsPerS) / kNsPerUs));
  std::string out = head + interface + " ";
  char id[16];
  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    std::snprintf(id, sizeof id, "%08X#", frame.can_id & (CAN_ERR_MASK | CAN_ERR_FLAG));
  } else if ((frame.can_id & CAN_EFF_FLAG) != 0) {
    std::snprintf(id, sizeof id, "%08X#", frame.can_id & CAN_EFF_MASK);
  } else {
    std::snprintf(id, sizeof id, "%03X#", frame.can_id & CAN_SFF_MASK);
  }
  out += id;
  if ((frame.can_id & CAN_RTR_FLAG) != 0) return out + "R";
  for (std::size_t k = 0; k < frame.can_dlc && k < 8; ++k) {
    char b[4];
    std::snprintf(b, sizeof b, "%02X", frame.data[k]);
    out += b;
  }
  return out;
}

DronecanLogStats decode_dronecan_log(std::string_view text,
                                     const std::function<void(const DronecanLogEvent&)>& on_event) {
  DronecanLogStats stats;
  can::Reassembler reassembler(&can::accepted_signature);
  std::size_t line_no = 0;
  std::size_t at = 0;
  CandumpLine parsed;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(at, end - at);
    at = end + 1;
    ++line_no;
    ++stats.lines;
    DronecanLogEvent event;
    event.line = line_no;
    auto kind = parse_candump_line(line, parsed);
    if (!kind.ok()) {
      ++stats.malformed_lines;
      event.kind = DronecanLogEvent::Kind::kError;
      event.message = kind.error().message;
      on_event(event);
      continue;
    }
    if (*kind == CandumpKind::kBlank) {
      --stats.lines;
      continue;
    }
    if (*kind == CandumpKind::kCanFd) {
      ++stats.canfd_lines;
      continue;
    }
    ++stats.frames;
    event.stamp_ns = parsed.stamp_ns;
    event.interface = parsed.interface;
    if ((parsed.frame.can_id & CAN_ERR_FLAG) != 0) {
      ++stats.error_frames;
      event.kind = DronecanLogEvent::Kind::kError;
      char text_id[16];
      std::snprintf(text_id, sizeof text_id, "0x%08X", parsed.frame.can_id & CAN_ERR_MASK);
      event.message = std::string("CAN error frame (class ") + text_id + ", see linux/can/error.h)";
      on_event(event);
      continue;
    }
    if ((parsed.frame.can_id & CAN_EFF_FLAG) == 0) {
      ++stats.standard_frames;  // DroneCAN uses 29-bit identifiers only
      continue;
    }
    const can::ReassemblerStats before = reassembler.stats();
    can::Transfer transfer;
    const bool done = reassembler.accept(parsed.frame, parsed.stamp_ns, transfer);
    const can::ReassemblerStats& after = reassembler.stats();
    event.id = can::decode_id(parsed.frame.can_id & CAN_EFF_MASK);
    if (parsed.frame.can_dlc > 0) event.transfer_id = parsed.frame.data[parsed.frame.can_dlc - 1] & 0x1F;
    if (done) {
      ++stats.transfers;
      event.kind = DronecanLogEvent::Kind::kTransfer;
      event.transfer = transfer;
      on_event(event);
    } else if (after.ignored_types > before.ignored_types) {
      const bool end_of_transfer =
          parsed.frame.can_dlc > 0 && (parsed.frame.data[parsed.frame.can_dlc - 1] & 0x40) != 0;
      if (end_of_transfer) {
        ++stats.unknown_type_transfers;
        event.kind = DronecanLogEvent::Kind::kUnknownType;
        on_event(event);
      }
    } else if (std::string complaint = reassembler_complaint(before, after); !complaint.empty()) {
      event.kind = DronecanLogEvent::Kind::kError;
      event.message = std::move(complaint);
      on_event(event);
    }
  }
  stats.reassembler = reassembler.stats();
  return stats;
}

}  // namespace ballast::wire
