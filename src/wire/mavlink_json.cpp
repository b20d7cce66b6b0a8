#include "wire/mavlink_json.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <type_traits>

#include "drivers/autopilot/mavlink_messages.hpp"

namespace ballast::wire {
namespace {

namespace mav = drivers::mavlink;
using nlohmann::json;
using nlohmann::ordered_json;

// ---- the fields of each message, in the order of the MAVLink XML ---------------------------------------
// visit(m, f) calls f("name", member) for every field; M is the message type, const or not.

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::Heartbeat>
void visit(M& m, F&& f) {
  f("type", m.type);
  f("autopilot", m.autopilot);
  f("base_mode", m.base_mode);
  f("custom_mode", m.custom_mode);
  f("system_status", m.system_status);
  f("mavlink_version", m.mavlink_version);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::SysStatus>
void visit(M& m, F&& f) {
  f("onboard_control_sensors_present", m.onboard_control_sensors_present);
  f("onboard_control_sensors_enabled", m.onboard_control_sensors_enabled);
  f("onboard_control_sensors_health", m.onboard_control_sensors_health);
  f("load", m.load);
  f("voltage_battery", m.voltage_battery);
  f("current_battery", m.current_battery);
  f("battery_remaining", m.battery_remaining);
  f("drop_rate_comm", m.drop_rate_comm);
  f("errors_comm", m.errors_comm);
  f("errors_count1", m.errors_count1);
  f("errors_count2", m.errors_count2);
  f("errors_count3", m.errors_count3);
  f("errors_count4", m.errors_count4);
  f("onboard_control_sensors_present_extended", m.onboard_control_sensors_present_extended);
  f("onboard_control_sensors_enabled_extended", m.onboard_control_sensors_enabled_extended);
  f("onboard_control_sensors_health_extended", m.onboard_control_sensors_health_extended);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::CommandLong>
void visit(M& m, F&& f) {
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("command", m.command);
  f("confirmation", m.confirmation);
  f("param1", m.param[0]);
  f("param2", m.param[1]);
  f("param3", m.param[2]);
  f("param4", m.param[3]);
  f("param5", m.param[4]);
  f("param6", m.param[5]);
  f("param7", m.param[6]);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::CommandAck>
void visit(M& m, F&& f) {
  f("command", m.command);
  f("result", m.result);
  f("progress", m.progress);
  f("result_param2", m.result_param2);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::SetPositionTargetLocalNed>
void visit(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("target_system", m.target_system);
  f("target_component", m.target_component);
  f("coordinate_frame", m.coordinate_frame);
  f("type_mask", m.type_mask);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("afx", m.afx);
  f("afy", m.afy);
  f("afz", m.afz);
  f("yaw", m.yaw);
  f("yaw_rate", m.yaw_rate);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::LocalPositionNed>
void visit(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::Attitude>
void visit(M& m, F&& f) {
  f("time_boot_ms", m.time_boot_ms);
  f("roll", m.roll);
  f("pitch", m.pitch);
  f("yaw", m.yaw);
  f("rollspeed", m.rollspeed);
  f("pitchspeed", m.pitchspeed);
  f("yawspeed", m.yawspeed);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::Odometry>
void visit(M& m, F&& f) {
  f("time_usec", m.time_usec);
  f("frame_id", m.frame_id);
  f("child_frame_id", m.child_frame_id);
  f("x", m.x);
  f("y", m.y);
  f("z", m.z);
  f("q", m.q);
  f("vx", m.vx);
  f("vy", m.vy);
  f("vz", m.vz);
  f("rollspeed", m.rollspeed);
  f("pitchspeed", m.pitchspeed);
  f("yawspeed", m.yawspeed);
  f("pose_covariance", m.pose_covariance);
  f("velocity_covariance", m.velocity_covariance);
  f("reset_counter", m.reset_counter);
  f("estimator_type", m.estimator_type);
  f("quality", m.quality);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::BatteryStatus>
void visit(M& m, F&& f) {
  f("id", m.id);
  f("battery_function", m.battery_function);
  f("type", m.type);
  f("temperature", m.temperature);
  f("voltages", m.voltages);
  f("current_battery", m.current_battery);
  f("current_consumed", m.current_consumed);
  f("energy_consumed", m.energy_consumed);
  f("battery_remaining", m.battery_remaining);
  f("time_remaining", m.time_remaining);
  f("charge_state", m.charge_state);
  f("voltages_ext", m.voltages_ext);
  f("mode", m.mode);
  f("fault_bitmask", m.fault_bitmask);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::ExtendedSysState>
void visit(M& m, F&& f) {
  f("vtol_state", m.vtol_state);
  f("landed_state", m.landed_state);
}

template <class M, class F>
requires std::is_same_v<std::remove_const_t<M>, mav::StatusText>
void visit(M& m, F&& f) {
  f("severity", m.severity);
  f("text", m.text);
  f("id", m.id);
  f("chunk_seq", m.chunk_seq);
}

// ---- JSON <-> field ------------------------------------------------------------------------------------

/// A float as the shortest decimal that reads back as the same float (0.02, not 0.019999999552965164).
double shortest(float v) {
  char text[32];
  const auto end = std::to_chars(text, text + sizeof text, v).ptr;
  *end = '\0';
  return std::strtod(text, nullptr);
}

template <class T>
json field_json(const T& v) {
  if constexpr (std::is_floating_point_v<T>) {
    if (!std::isfinite(v)) return json(std::isnan(v) ? "NaN" : (v > 0 ? "inf" : "-inf"));
    if constexpr (std::is_same_v<T, float>) return json(shortest(v));
    return json(static_cast<double>(v));
  } else {
    return json(v);
  }
}
template <std::size_t N>
json field_json(const std::array<char, N>& text) {
  const auto end = std::find(text.begin(), text.end(), '\0');
  return json(std::string(text.begin(), end));
}
template <class T, std::size_t N>
json field_json(const std::array<T, N>& a) {
  json out = json::array();
  for (const T& v : a) out.push_back(field_json(v));
  return out;
}

/// Reads one JSON value into a field; an error message (without the field name) on failure.
template <class T>
std::string field_from(const json& j, T& out) {
  if constexpr (std::is_floating_point_v<T>) {
    if (j.is_number()) {
      out = static_cast<T>(j.get<double>());
      return {};
    }
    if (j.is_string()) {
      const std::string s = j.get<std::string>();
      if (s == "NaN" || s == "nan")
        out = std::numeric_limits<T>::quiet_NaN();
      else if (s == "inf")
        out = std::numeric_limits<T>::infinity();
      else if (s == "-inf")
        out = -std::numeric_limits<T>::infinity();
      else
        return "expected a number, \"NaN\", \"inf\" or \"-inf\", got \"" + s + "\"";
      return {};
    }
    return std::string("expected a number, got ") + j.type_name();
  } else {
    if (!j.is_number_integer()) return std::string("expected an integer, got ") + j.dump();
    if (j.is_number_unsigned()) {
      const auto v = j.get<std::uint64_t>();
      if (v > static_cast<std::uint64_t>(std::numeric_limits<T>::max())) {
        return "out of range for its type (max " + std::to_string(+std::numeric_limits<T>::max()) + "), got " +
               std::to_string(v);
      }
      out = static_cast<T>(v);
      return {};
    }
    const auto v = j.get<std::int64_t>();
    if (v < static_cast<std::int64_t>(std::numeric_limits<T>::min()) ||
        (v > 0 && static_cast<std::uint64_t>(v) > static_cast<std::uint64_t>(std::numeric_limits<T>::max()))) {
      return "out of range for its type (" + std::to_string(+std::numeric_limits<T>::min()) + " … " +
             std::to_string(+std::numeric_limits<T>::max()) + "), got " + std::to_string(v);
    }
    out = static_cast<T>(v);
    return {};
  }
}
template <std::size_t N>
std::string field_from(const json& j, std::array<char, N>& text) {
  if (!j.is_string()) return std::string("expected a string, got ") + j.type_name();
  const std::string s = j.get<std::string>();
  if (s.size() > N) return "longer than " + std::to_string(N) + " characters";
  text.fill('\0');
  std::copy(s.begin(), s.end(), text.begin());
  return {};
}
template <class T, std::size_t N>
std::string field_from(const json& j, std::array<T, N>& a) {
  if (!j.is_array() || j.size() != N) return "expected an array of " + std::to_string(N) + " values";
  for (std::size_t i = 0; i < N; ++i) {
    std::string e = field_from(j[i], a[i]);
    if (!e.empty()) return "[" + std::to_string(i) + "]: " + e;
  }
  return {};
}

template <class M>
ordered_json message_to_json(const std::uint8_t* payload) {
  const M m = M::decode(payload);
  ordered_json out = ordered_json::object();
  visit(m, [&](const char* name, const auto& v) { out[name] = field_json(v); });
  return out;
}

template <class M>
Result<std::vector<std::uint8_t>> message_from_json(const json& fields) {
  if (!fields.is_object()) return Error{std::string("expected a JSON object of fields, got ") + fields.type_name()};
  M m;
  std::string error;
  std::vector<std::string> names;
  visit(m, [&](const char* name, auto& v) {
    names.emplace_back(name);
    if (!error.empty() || !fields.contains(name)) return;
    const std::string e = field_from(fields[name], v);
    if (!e.empty()) error = std::string("field '") + name + "': " + e;
  });
  if (!error.empty()) return Error{error};
  for (const auto& [key, value] : fields.items()) {
    if (std::find(names.begin(), names.end(), key) == names.end()) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      return Error{"no field '" + key + "' (fields: " + list + ")"};
    }
  }
  std::vector<std::uint8_t> payload(M::kLength, 0);
  m.encode(payload.data());
  return payload;
}

template <class M>
constexpr MavlinkMessageCodec codec(const char* name) {
  return {name, M::kId, M::kCrcExtra, M::kLength, &message_to_json<M>, &message_from_json<M>};
}

constexpr std::array kCodecs = {
    codec<mav::Heartbeat>("HEARTBEAT"),
    codec<mav::SysStatus>("SYS_STATUS"),
    codec<mav::Attitude>("ATTITUDE"),
    codec<mav::LocalPositionNed>("LOCAL_POSITION_NED"),
    codec<mav::CommandLong>("COMMAND_LONG"),
    codec<mav::CommandAck>("COMMAND_ACK"),
    codec<mav::SetPositionTargetLocalNed>("SET_POSITION_TARGET_LOCAL_NED"),
    codec<mav::BatteryStatus>("BATTERY_STATUS"),
    codec<mav::ExtendedSysState>("EXTENDED_SYS_STATE"),
    codec<mav::StatusText>("STATUSTEXT"),
    codec<mav::Odometry>("ODOMETRY"),
};

}  // namespace

std::span<const MavlinkMessageCodec> mavlink_codecs() { return kCodecs; }

const MavlinkMessageCodec* find_mavlink_codec(std::uint32_t id) {
  for (const auto& c : kCodecs) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const MavlinkMessageCodec* find_mavlink_codec(const std::string& name) {
  std::string upper = name;
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char ch) { return std::toupper(ch); });
  for (const auto& c : kCodecs) {
    if (upper == c.name) return &c;
  }
  return nullptr;
}

std::string mavlink_codec_names() {
  std::string out;
  for (const auto& c : kCodecs) out += (out.empty() ? "" : ", ") + std::string(c.name);
  return out;
}

}  // namespace ballast::wire
