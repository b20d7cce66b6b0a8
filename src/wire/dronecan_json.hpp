#pragma once
// DroneCAN transfers as JSON: the data types the driver knows (drivers/autopilot/dronecan_messages.hpp),
// fields named as in the DSDL (uavcan.protocol.NodeStatus, uavcan.equipment.power.BatteryInfo,
// uavcan.equipment.esc.Status), in the DSDL's units.
#include <cstdint>
#include <span>

#include <nlohmann/json.hpp>

namespace ballast::wire {

/// The DSDL full name of a message type the driver knows, or nullptr.
const char* dronecan_type_name(std::uint16_t data_type_id);

/// The fields of a transfer's payload; null when the type is not known or the payload does not decode
/// (then `error` says why).
nlohmann::ordered_json dronecan_fields(std::uint16_t data_type_id, std::span<const std::uint8_t> payload,
                                       std::string& error);

}  // namespace ballast::wire
