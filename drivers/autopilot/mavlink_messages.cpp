#include "drivers/autopilot/mavlink_messages.hpp"

#include <cstring>

#include "drivers/io/bytes.hpp"

namespace ballast::drivers::mavlink {
namespace {

// Sequential little-endian writer/reader over a payload buffer of the message's full length.
class Out {
 public:
  explicit Out(std::uint8_t* p) : p_(p) {}
  template <class T>
  Out& put(T v) {
    io::store_le<T>(p_, v);
    p_ += sizeof(T);
    return *this;
  }
  template <class T, std::size_t N>
  Out& put(const std::array<T, N>& a) {
    for (const T& v : a) put(v);
    return *this;
  }

 private:
  std::uint8_t* p_;
};

class In {
 public:
  explicit In(const std::uint8_t* p) : p_(p) {}
  template <class T>
  In& get(T& v) {
    v = io::load_le<T>(p_);
    p_ += sizeof(T);
    return *this;
  }
  template <class T, std::size_t N>
  In& get(std::array<T, N>& a) {
    for (T& v : a) get(v);
    return *this;
  }

 private:
  const std::uint8_t* p_;
};

}  // namespace

void Heartbeat::encode(std::uint8_t* out) const {
  Out(out).put(custom_mode).put(type).put(autopilot).put(base_mode).put(system_status).put(mavlink_version);
}
Heartbeat Heartbeat::decode(const std::uint8_t* in) {
  Heartbeat m;
  In(in).get(m.custom_mode).get(m.type).get(m.autopilot).get(m.base_mode).get(m.system_status).get(m.mavlink_version);
  return m;
}

void SysStatus::encode(std::uint8_t* out) const {
  Out(out)
      .put(onboard_control_sensors_present)
      .put(onboard_control_sensors_enabled)
      .put(onboard_control_sensors_health)
      .put(load)
      .put(voltage_battery)
      .put(current_battery)
      .put(drop_rate_comm)
      .put(errors_comm)
      .put(errors_count1)
      .put(errors_count2)
      .put(errors_count3)
      .put(errors_count4)
      .put(battery_remaining)
      .put(onboard_control_sensors_present_extended)
      .put(onboard_control_sensors_enabled_extended)
      .put(onboard_control_sensors_health_extended);
}
SysStatus SysStatus::decode(const std::uint8_t* in) {
  SysStatus m;
  In(in)
      .get(m.onboard_control_sensors_present)
      .get(m.onboard_control_sensors_enabled)
      .get(m.onboard_control_sensors_health)
      .get(m.load)
      .get(m.voltage_battery)
      .get(m.current_battery)
      .get(m.drop_rate_comm)
      .get(m.errors_comm)
      .get(m.errors_count1)
      .get(m.errors_count2)
      .get(m.errors_count3)
      .get(m.errors_count4)
      .get(m.battery_remaining)
      .get(m.onboard_control_sensors_present_extended)
      .get(m.onboard_control_sensors_enabled_extended)
      .get(m.onboard_control_sensors_health_extended);
  return m;
}

void CommandLong::encode(std::uint8_t* out) const {
  Out(out).put(param).put(command).put(target_system).put(target_component).put(confirmation);
}
CommandLong CommandLong::decode(const std::uint8_t* in) {
  CommandLong m;
  In(in).get(m.param).get(m.command).get(m.target_system).get(m.target_component).get(m.confirmation);
  return m;
}

void CommandAck::encode(std::uint8_t* out) const {
  Out(out).put(command).put(result).put(progress).put(result_param2).put(target_system).put(target_component);
}
CommandAck CommandAck::decode(const std::uint8_t* in) {
  CommandAck m;
  In(in).get(m.command).get(m.result).get(m.progress).get(m.result_param2).get(m.target_system).get(m.target_component);
  return m;
}

void SetPositionTargetLocalNed::encode(std::uint8_t* out) const {
  Out(out)
      .put(time_boot_ms)
      .put(x)
      .put(y)
      .put(z)
      .put(vx)
      .put(vy)
      .put(vz)
      .put(afx)
      .put(afy)
      .put(afz)
      .put(yaw)
      .put(yaw_rate)
      .put(type_mask)
      .put(target_system)
      .put(target_component)
      .put(coordinate_frame);
}
SetPositionTargetLocalNed SetPositionTargetLocalNed::decode(const std::uint8_t* in) {
  SetPositionTargetLocalNed m;
  In(in)
      .get(m.time_boot_ms)
      .get(m.x)
      .get(m.y)
      .get(m.z)
      .get(m.vx)
      .get(m.vy)
      .get(m.vz)
      .get(m.afx)
      .get(m.afy)
      .get(m.afz)
      .get(m.yaw)
      .get(m.yaw_rate)
      .get(m.type_mask)
      .get(m.target_system)
      .get(m.target_component)
      .get(m.coordinate_frame);
  return m;
}

void LocalPositionNed::encode(std::uint8_t* out) const {
  Out(out).put(time_boot_ms).put(x).put(y).put(z).put(vx).put(vy).put(vz);
}
LocalPositionNed LocalPositionNed::decode(const std::uint8_t* in) {
  LocalPositionNed m;
  In(in).get(m.time_boot_ms).get(m.x).get(m.y).get(m.z).get(m.vx).get(m.vy).get(m.vz);
  return m;
}

void Attitude::encode(std::uint8_t* out) const {
  Out(out).put(time_boot_ms).put(roll).put(pitch).put(yaw).put(rollspeed).put(pitchspeed).put(yawspeed);
}
Attitude Attitude::decode(const std::uint8_t* in) {
  Attitude m;
  In(in).get(m.time_boot_ms).get(m.roll).get(m.pitch).get(m.yaw).get(m.rollspeed).get(m.pitchspeed).get(m.yawspeed);
  return m;
}

void Odometry::encode(std::uint8_t* out) const {
  Out(out)
      .put(time_usec)
      .put(x)
      .put(y)
      .put(z)
      .put(q)
      .put(vx)
      .put(vy)
      .put(vz)
      .put(rollspeed)
      .put(pitchspeed)
      .put(yawspeed)
      .put(pose_covariance)
      .put(velocity_covariance)
      .put(frame_id)
      .put(child_frame_id)
      .put(reset_counter)
      .put(estimator_type)
      .put(quality);
}
Odometry Odometry::decode(const std::uint8_t* in) {
  Odometry m;
  In(in)
      .get(m.time_usec)
      .get(m.x)
      .get(m.y)
      .get(m.z)
      .get(m.q)
      .get(m.vx)
      .get(m.vy)
      .get(m.vz)
      .get(m.rollspeed)
      .get(m.pitchspeed)
      .get(m.yawspeed)
      .get(m.pose_covariance)
      .get(m.velocity_covariance)
      .get(m.frame_id)
      .get(m.child_frame_id)
      .get(m.reset_counter)
      .get(m.estimator_type)
      .get(m.quality);
  return m;
}

void BatteryStatus::encode(std::uint8_t* out) const {
  Out(out)
      .put(current_consumed)
      .put(energy_consumed)
      .put(temperature)
      .put(voltages)
      .put(current_battery)
      .put(id)
      .put(battery_function)
      .put(type)
      .put(battery_remaining)
      .put(time_remaining)
      .put(charge_state)
      .put(voltages_ext)
      .put(mode)
      .put(fault_bitmask);
}
BatteryStatus BatteryStatus::decode(const std::uint8_t* in) {
  BatteryStatus m;
  In(in)
      .get(m.current_consumed)
      .get(m.energy_consumed)
      .get(m.temperature)
      .get(m.voltages)
      .get(m.current_battery)
      .get(m.id)
      .get(m.battery_function)
      .get(m.type)
      .get(m.battery_remaining)
      .get(m.time_remaining)
      .get(m.charge_state)
      .get(m.voltages_ext)
      .get(m.mode)
      .get(m.fault_bitmask);
  return m;
}

void ExtendedSysState::encode(std::uint8_t* out) const { Out(out).put(vtol_state).put(landed_state); }
ExtendedSysState ExtendedSysState::decode(const std::uint8_t* in) {
  ExtendedSysState m;
  In(in).get(m.vtol_state).get(m.landed_state);
  return m;
}

void StatusText::encode(std::uint8_t* out) const {
  out[0] = severity;
  std::memcpy(out + 1, text.data(), text.size());
  Out(out + 51).put(id).put(chunk_seq);
}
StatusText StatusText::decode(const std::uint8_t* in) {
  StatusText m;
  m.severity = in[0];
  std::memcpy(m.text.data(), in + 1, m.text.size());
  In(in + 51).get(m.id).get(m.chunk_seq);
  return m;
}

bool message_info(std::uint32_t msgid, std::uint8_t& crc_extra, std::uint8_t& length) {
  auto set = [&](std::uint8_t extra, std::uint8_t len) {
    crc_extra = extra;
    length = len;
    return true;
  };
  switch (msgid) {
    case Heartbeat::kId:
      return set(Heartbeat::kCrcExtra, Heartbeat::kLength);
    case SysStatus::kId:
      return set(SysStatus::kCrcExtra, SysStatus::kLength);
    case CommandLong::kId:
      return set(CommandLong::kCrcExtra, CommandLong::kLength);
    case CommandAck::kId:
      return set(CommandAck::kCrcExtra, CommandAck::kLength);
    case SetPositionTargetLocalNed::kId:
      return set(SetPositionTargetLocalNed::kCrcExtra, SetPositionTargetLocalNed::kLength);
    case LocalPositionNed::kId:
      return set(LocalPositionNed::kCrcExtra, LocalPositionNed::kLength);
    case Attitude::kId:
      return set(Attitude::kCrcExtra, Attitude::kLength);
    case Odometry::kId:
      return set(Odometry::kCrcExtra, Odometry::kLength);
    case BatteryStatus::kId:
      return set(BatteryStatus::kCrcExtra, BatteryStatus::kLength);
    case ExtendedSysState::kId:
      return set(ExtendedSysState::kCrcExtra, ExtendedSysState::kLength);
    case StatusText::kId:
      return set(StatusText::kCrcExtra, StatusText::kLength);
    default:
      return false;
  }
}

}  // namespace ballast::drivers::mavlink
