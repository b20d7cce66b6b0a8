#pragma once
// can-utils log files (`candump -L`, also what `canplayer` replays): one frame per line,
//   (1436509052.249713) can0 1F334455#1122334455667788
// time stamp in seconds with microseconds, interface name, identifier in hex (3 digits: 11-bit standard,
// 8 digits: 29-bit extended), '#', data bytes in hex (0–8 for classic CAN; `R` for a remote frame).
// CAN FD lines (`##`) and error frames (identifier with CAN_ERR_FLAG) are recognised and counted.
// Source: can-utils lib.c (parse_canframe, sprint_canframe) and the candump man page.
//
// DroneCAN on top: the frames go through the driver's Reassembler (drivers/autopilot/dronecan_codec.hpp),
// so a log decodes the way the flight computer's node would receive it.
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

#include <linux/can.h>

#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/autopilot/dronecan_codec.hpp"

namespace ballast::wire {

struct CandumpLine {
  TimeNs stamp_ns = 0;
  std::string interface;
  can_frame frame{};  ///< can_id with CAN_EFF_FLAG / CAN_RTR_FLAG / CAN_ERR_FLAG as the line says
};

enum class CandumpKind : std::uint8_t { kFrame, kCanFd, kBlank };

/// Parses one line (without its newline). Errors say what is wrong with the line ("identifier '12G' is not
/// hexadecimal"); the caller adds the file and line number.
Result<CandumpKind> parse_candump_line(std::string_view line, CandumpLine& out);

/// The line `candump -L` prints for `frame` (the inverse of parse_candump_line for classic frames).
std::string format_candump_line(TimeNs stamp_ns, const std::string& interface, const can_frame& frame);

struct DronecanLogStats {
  std::uint64_t lines = 0;
  std::uint64_t frames = 0;
  std::uint64_t malformed_lines = 0;
  std::uint64_t canfd_lines = 0;  ///< skipped: DroneCAN here runs on classic CAN
  std::uint64_t error_frames = 0;
  std::uint64_t standard_frames = 0;                ///< 11-bit identifiers: not DroneCAN
  std::uint64_t transfers = 0;                      ///< of known types, CRC good
  std::uint64_t unknown_type_transfers = 0;         ///< ended transfers of a type the driver does not know
  drivers::dronecan::ReassemblerStats reassembler;  ///< the driver's counters: bad_crc, toggle errors, …
};

/// What the decoder reports, in log order.
struct DronecanLogEvent {
  enum class Kind : std::uint8_t {
    kTransfer,     ///< a reassembled transfer of a known type (`transfer` valid)
    kUnknownType,  ///< the last frame of a transfer of a type not known (id fields in `id`)
    kError,        ///< a malformed line or a transfer the reassembler refused (`message` says why)
  };
  Kind kind = Kind::kTransfer;
  std::size_t line = 0;  ///< 1-based
  TimeNs stamp_ns = 0;
  std::string interface;
  drivers::dronecan::CanId id;
  std::uint8_t transfer_id = 0;
  drivers::dronecan::Transfer transfer;  ///< payload valid during the callback only
  std::string message;
};

/// Decodes a whole log text. Never fails: malformed lines and refused transfers are events and counters.
DronecanLogStats decode_dronecan_log(std::string_view text,
                                     const std::function<void(const DronecanLogEvent&)>& on_event);

}  // namespace ballast::wire
