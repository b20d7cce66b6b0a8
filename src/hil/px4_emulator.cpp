#include "hil/px4_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace ballast::hil {

namespace ml = drivers::mavlink;

Px4Emulator::Px4Emulator(const Px4EmulatorConfig& config, drivers::autopilot::ByteLink& link)
    : config_(config), link_(&link), parser_(*this) {}

template <class T>
void Px4Emulator::send(const T& m) {
  const std::size_t n = ml::encode(m, {seq_++, config_.system_id, config_.component_id}, tx_);
  if (n > 0) (void)link_->write(std::span<const std::uint8_t>(tx_.data(), n));
}

void Px4Emulator::ack(std::uint16_t command, std::uint8_t result) {
  ml::CommandAck a;
  a.command = command;
  a.result = result;
  send(a);
}

void Px4Emulator::status_text(std::uint8_t severity, const char* text) {
  ml::StatusText s;
  s.severity = severity;
  // STATUSTEXT's text is not NUL-terminated when it fills all 50 characters.
  std::memcpy(s.text.data(), text, std::min(std::strlen(text), s.text.size()));
  send(s);
}

void Px4Emulator::step(TimeNs now_ns) {
  now_ns_ = now_ns;
  if (boot_ns_ < 0) boot_ns_ = now_ns;
  for (int i = 0; i < 32; ++i) {
    const long n = link_->read(rx_);
    if (n <= 0) break;
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)));
  }
  // COM_OF_LOSS_T: offboard without setpoints falls back to hold.
  if (offboard() && last_setpoint_ns_ >= 0 && now_ns - last_setpoint_ns_ > config_.offboard_loss_timeout_ns) {
    main_mode_ = ml::kPx4MainModeAuto;
    sub_mode_ = ml::kPx4SubModeAutoLoiter;
    ++losses_;
    status_text(4, "Offboard lost: holding");
  }
  const auto time_boot_ms = static_cast<std::uint32_t>((now_ns - boot_ns_) / kNsPerMs);
  if (now_ns >= next_heartbeat_ns_) {
    ml::Heartbeat hb;
    hb.type = ml::kMavTypeQuadrotor;
    hb.autopilot = ml::kMavAutopilotPx4;
    hb.base_mode = static_cast<std::uint8_t>(ml::kModeFlagCustomModeEnabled | (armed_ ? ml::kModeFlagSafetyArmed : 0));
    hb.custom_mode = ml::px4_custom_mode(main_mode_, sub_mode_);
    hb.system_status = armed_ ? ml::kMavStateActive : ml::kMavStateStandby;
    send(hb);
    next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
  }
  if (now_ns >= next_telemetry_ns_) {
    const Px4VehicleNed& v = vehicle_;
    ml::Attitude att;
    att.time_boot_ms = time_boot_ms;
    // 3-2-1 (yaw, pitch, roll) Euler angles of the NED/FRD attitude, as ATTITUDE carries them.
    const Eigen::Matrix3d r = v.orientation_ned_frd.toRotationMatrix();
    att.roll = static_cast<float>(std::atan2(r(2, 1), r(2, 2)));
    att.pitch = static_cast<float>(std::asin(std::clamp(-r(2, 0), -1.0, 1.0)));
    att.yaw = static_cast<float>(std::atan2(r(1, 0), r(0, 0)));
    att.rollspeed = static_cast<float>(v.angular_velocity_frd_radps.x());
    att.pitchspeed = static_cast<float>(v.angular_velocity_frd_radps.y());
    att.yawspeed = static_cast<float>(v.angular_velocity_frd_radps.z());
    send(att);
    ml::LocalPositionNed lp;
    lp.time_boot_ms = time_boot_ms;
    lp.x = static_cast<float>(v.position_ned_m.x());
    lp.y = static_cast<float>(v.position_ned_m.y());
    lp.z = static_cast<float>(v.position_ned_m.z());
    lp.vx = static_cast<float>(v.velocity_ned_mps.x());
    lp.vy = static_cast<float>(v.velocity_ned_mps.y());
    lp.vz = static_cast<float>(v.velocity_ned_mps.z());
    send(lp);
    ml::Odometry od;
    od.time_usec = static_cast<std::uint64_t>((now_ns - boot_ns_) / kNsPerUs);
    od.x = lp.x;
    od.y = lp.y;
    od.z = lp.z;
    od.q = {static_cast<float>(v.orientation_ned_frd.w()), static_cast<float>(v.orientation_ned_frd.x()),
            static_cast<float>(v.orientation_ned_frd.y()), static_cast<float>(v.orientation_ned_frd.z())};
    const Eigen::Vector3d v_frd = v.orientation_ned_frd.conjugate() * v.velocity_ned_mps;
    od.vx = static_cast<float>(v_frd.x());
    od.vy = static_cast<float>(v_frd.y());
    od.vz = static_cast<float>(v_frd.z());
    od.rollspeed = att.rollspeed;
    od.pitchspeed = att.pitchspeed;
    od.yawspeed = att.yawspeed;
    od.pose_covariance[0] = std::nanf("");
    od.velocity_covariance[0] = std::nanf("");
    od.frame_id = ml::kFrameLocalNed;
    od.child_frame_id = ml::kFrameBodyFrd;
    send(od);
    next_telemetry_ns_ = now_ns + config_.telemetry_period_ns;
  }
  if (now_ns >= next_slow_ns_) {
    ml::BatteryStatus b;
    b.voltages.fill(ml::BatteryStatus::kCellUnused);
    b.voltages[0] = static_cast<std::uint16_t>(std::lround(vehicle_.battery_voltage_v * 1000.0));  // PX4: total in [0]
    b.current_battery = static_cast<std::int16_t>(std::lround(vehicle_.battery_current_a * 100.0));
    b.current_consumed = static_cast<std::int32_t>(std::lround(vehicle_.battery_consumed_mah));
    b.battery_remaining = static_cast<std::int8_t>(vehicle_.battery_remaining_pct);
    b.temperature = 2500;
    send(b);
    ml::SysStatus s;
    s.voltage_battery = b.voltages[0];
    s.current_battery = b.current_battery;
    s.battery_remaining = b.battery_remaining;
    send(s);
    ml::ExtendedSysState e;
    e.landed_state = vehicle_.landed ? 1 : 2;
    send(e);
    next_slow_ns_ = now_ns + config_.slow_period_ns;
  }
}

void Px4Emulator::on_frame(const ml::Frame& f) {
  switch (f.msgid) {
    case ml::SetPositionTargetLocalNed::kId: {
      const auto sp = f.as<ml::SetPositionTargetLocalNed>();
      if (sp.target_system != config_.system_id) return;
      if (last_setpoint_ns_ < 0 || now_ns_ - last_setpoint_ns_ >= config_.offboard_max_gap_ns) {
        stream_start_ns_ = now_ns_;  // a new stream: the old one had a gap
      }
      last_setpoint_ns_ = now_ns_;
      last_setpoint_ = sp;
      ++setpoints_;
      return;
    }
    case ml::CommandLong::kId: {
      const auto c = f.as<ml::CommandLong>();
      if (c.target_system != config_.system_id) return;
      ++commands_;
      if (ignored_ < config_.ignore_first_commands) {
        ++ignored_;
        return;
      }
      handle_command(c);
      return;
    }
    case ml::Odometry::kId:
      last_odometry_ = f.as<ml::Odometry>();
      return;
    default:
      return;
  }
}

void Px4Emulator::handle_command(const ml::CommandLong& c) {
  switch (c.command) {
    case ml::kCmdDoSetMode: {
      const auto main_mode = static_cast<std::uint8_t>(std::lround(c.param[1]));
      if (main_mode == ml::kPx4MainModeOffboard) {
        const bool streaming = stream_start_ns_ >= 0 && now_ns_ - last_setpoint_ns_ < config_.offboard_max_gap_ns &&
                               now_ns_ - stream_start_ns_ >= config_.offboard_min_stream_ns;
        if (!streaming) {
          ++rejections_;
          ack(c.command, ml::kResultTemporarilyRejected);
          return;
        }
      }
      main_mode_ = main_mode;
      sub_mode_ = static_cast<std::uint8_t>(std::lround(c.param[2]));
      ack(c.command, ml::kResultAccepted);
      return;
    }
    case ml::kCmdComponentArmDisarm:
      armed_ = c.param[0] > 0.5F;
      ack(c.command, ml::kResultAccepted);
      return;
    default:
      ack(c.command, ml::kResultUnsupported);
      return;
  }
}

}  // namespace ballast::hil
