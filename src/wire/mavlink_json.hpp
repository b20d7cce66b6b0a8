#pragma once
// MAVLink messages as JSON, for people reading logs: every message the driver knows
// (drivers/autopilot/mavlink_messages.hpp) with its MAVLink name and its fields named as in the MAVLink
// XML (common.xml / minimal.xml), in the units of the wire. Both ways: a decoded payload → JSON object,
// and a JSON object → payload (fields left out keep the driver's defaults; an unknown field, a value of the
// wrong type or out of its type's range is an error naming the field).
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/result.hpp"

namespace ballast::wire {

struct MavlinkMessageCodec {
  const char* name;  ///< MAVLink name, e.g. "HEARTBEAT"
  std::uint32_t id;
  std::uint8_t crc_extra;
  std::uint8_t length;  ///< full payload length, extensions included
  /// The fields of a full-length payload (zero-filled past what was received).
  nlohmann::ordered_json (*to_json)(const std::uint8_t* payload);
  /// A full-length payload from a JSON object of fields.
  Result<std::vector<std::uint8_t>> (*from_json)(const nlohmann::json& fields);
};

/// Every message the driver knows, ordered by id.
std::span<const MavlinkMessageCodec> mavlink_codecs();
/// nullptr when the id (or name, case-insensitive) is not one of them.
const MavlinkMessageCodec* find_mavlink_codec(std::uint32_t id);
const MavlinkMessageCodec* find_mavlink_codec(const std::string& name);
/// "HEARTBEAT, SYS_STATUS, …" for messages.
std::string mavlink_codec_names();

}  // namespace ballast::wire
