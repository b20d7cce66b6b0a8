#include "wire/dronecan_json.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <string>

#include "drivers/autopilot/dronecan_messages.hpp"

namespace ballast::wire {
namespace {

namespace can = drivers::dronecan;

/// float16 fields arrive widened to float: print the shortest decimal that reads back as that float (the
/// binary16 value itself, e.g. 15.8984375 for a 15.9 V reading), not its double expansion.
nlohmann::ordered_json half(float v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "NaN" : (v > 0 ? "inf" : "-inf");
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  *end = '\0';
  return std::strtod(text, nullptr);
}

}  // namespace

const char* dronecan_type_name(std::uint16_t data_type_id) {
  switch (data_type_id) {
    case can::NodeStatus::kId:
      return "uavcan.protocol.NodeStatus";
    case can::BatteryInfo::kId:
      return "uavcan.equipment.power.BatteryInfo";
    case can::EscStatus::kId:
      return "uavcan.equipment.esc.Status";
    default:
      return nullptr;
  }
}

nlohmann::ordered_json dronecan_fields(std::uint16_t data_type_id, std::span<const std::uint8_t> payload,
                                       std::string& error) {
  nlohmann::ordered_json j;
  switch (data_type_id) {
    case can::NodeStatus::kId: {
      can::NodeStatus m;
      if (!can::NodeStatus::decode(payload, m)) break;
      j["uptime_sec"] = m.uptime_sec;
      j["health"] = m.health;
      j["mode"] = m.mode;
      j["sub_mode"] = m.sub_mode;
      j["vendor_specific_status_code"] = m.vendor_specific_status_code;
      return j;
    }
    case can::BatteryInfo::kId: {
      can::BatteryInfo m;
      if (!can::BatteryInfo::decode(payload, m)) break;
      j["temperature"] = half(m.temperature_k);
      j["voltage"] = half(m.voltage_v);
      j["current"] = half(m.current_a);
      j["average_power_10sec"] = half(m.average_power_10sec_w);
      j["remaining_capacity_wh"] = half(m.remaining_capacity_wh);
      j["full_charge_capacity_wh"] = half(m.full_charge_capacity_wh);
      j["hours_to_full_charge"] = half(m.hours_to_full_charge);
      j["status_flags"] = m.status_flags;
      j["state_of_health_pct"] = m.state_of_health_pct;
      j["state_of_charge_pct"] = m.state_of_charge_pct;
      j["state_of_charge_pct_stdev"] = m.state_of_charge_pct_stdev;
      j["battery_id"] = m.battery_id;
      j["model_instance_id"] = m.model_instance_id;
      j["model_name"] =
          std::string(m.model_name.data(), std::min<std::size_t>(m.model_name_length, m.model_name.size()));
      return j;
    }
    case can::EscStatus::kId: {
      can::EscStatus m;
      if (!can::EscStatus::decode(payload, m)) break;
      j["error_count"] = m.error_count;
      j["voltage"] = half(m.voltage_v);
      j["current"] = half(m.current_a);
      j["temperature"] = half(m.temperature_k);
      j["rpm"] = m.rpm;
      j["power_rating_pct"] = m.power_rating_pct;
      j["esc_index"] = m.esc_index;
      return j;
    }
    default:
      error = "type " + std::to_string(data_type_id) + " is not one the driver decodes";
      return nullptr;
  }
  error = std::string(dronecan_type_name(data_type_id)) + ": payload of " + std::to_string(payload.size()) +
          " bytes does not decode";
  return nullptr;
}

}  // namespace ballast::wire
