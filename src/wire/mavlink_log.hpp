#pragma once
// MAVLink logs: QGroundControl / MAVProxy telemetry logs (.tlog: each frame preceded by its receive time,
// a big-endian u64 of microseconds since the Unix epoch) and raw byte streams (.bin: what crossed the
// serial port or UDP socket, nothing added).
//
// Every frame is listed, not only those the driver decodes:
//  - a MAVLink 2 frame of a message the driver knows is checked with the driver's own parser (CRC with
//    CRC_EXTRA) and decoded; a wrong checksum is counted and reported with its offset;
//  - a frame of a message the driver does not know (its CRC_EXTRA is unknown, so the checksum cannot be
//    checked) is reported with its id when the framing around it is consistent (the next record starts
//    where its length says, or the file ends there);
//  - MAVLink 1 frames are reported the same way (id, length; not decoded);
//  - bytes that start no frame are skipped to the next plausible start and counted.
// After a bad frame the reader resynchronises: it trusts the frame's length only when a plausible record
// follows, otherwise it searches on from the next byte, so a corrupted length byte costs one frame.
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "drivers/autopilot/mavlink_codec.hpp"

namespace ballast::wire {

enum class MavlinkLogFormat : std::uint8_t { kTlog, kRaw };

struct MavlinkLogEntry {
  enum class Kind : std::uint8_t {
    kMessage,      ///< a known message, checksum good: `frame` holds it, decoded by the driver
    kBadCrc,       ///< a known message id, checksum wrong (`frame` holds the header fields only)
    kUnknown,      ///< a MAVLink 2 message id the driver does not know; checksum not checkable
    kMavlink1,     ///< a MAVLink 1 frame (not decoded)
    kIncompatible  ///< good checksum, incompat flags the driver does not support: dropped by the driver
  };
  Kind kind = Kind::kMessage;
  std::size_t offset = 0;                ///< of the frame's start byte in the file
  std::optional<std::uint64_t> time_us;  ///< .tlog only
  std::size_t frame_bytes = 0;
  drivers::mavlink::Frame frame;  ///< header fields always; payload for kMessage
};

struct MavlinkLogStats {
  std::uint64_t messages = 0;
  std::uint64_t bad_crc = 0;
  std::uint64_t unknown = 0;
  std::uint64_t mavlink1 = 0;
  std::uint64_t incompatible = 0;
  std::uint64_t garbage_bytes = 0;   ///< skipped between frames
  std::uint64_t truncated_tail = 0;  ///< bytes at the end too short for the frame they start
};

/// Reads a whole log held in memory and calls `on_entry` for each frame, in file order. Never fails:
/// what cannot be read is counted.
MavlinkLogStats read_mavlink_log(std::span<const std::uint8_t> bytes, MavlinkLogFormat format,
                                 const std::function<void(const MavlinkLogEntry&)>& on_entry);

/// Appends one .tlog record (time stamp + frame) to `out`.
void append_tlog_record(std::uint64_t time_us, std::span<const std::uint8_t> frame, std::vector<std::uint8_t>& out);

}  // namespace ballast::wire
