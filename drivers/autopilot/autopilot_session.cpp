#include "drivers/autopilot/autopilot_session.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "core/frames.hpp"

namespace ballast::drivers::autopilot {

namespace ml = mavlink;

namespace {
// MAVLink carries float; Ballast computes in double. Explicit, so no silent promotion.
Eigen::Vector3d vec(float x, float y, float z) {
  return {static_cast<double>(x), static_cast<double>(y), static_cast<double>(z)};
}
double d(float x) { return static_cast<double>(x); }
}  // namespace

const char* to_string(OffboardPhase phase) {
  switch (phase) {
    case OffboardPhase::kIdle:
      return "idle";
    case OffboardPhase::kWaitingForAutopilot:
      return "waiting for autopilot";
    case OffboardPhase::kWarmingUp:
      return "streaming setpoints";
    case OffboardPhase::kRequestingOffboard:
      return "requesting offboard";
    case OffboardPhase::kArming:
      return "arming";
    case OffboardPhase::kActive:
      return "active";
    case OffboardPhase::kFailed:
      return "failed";
  }
  return "?";
}

AutopilotSession::AutopilotSession(const SessionConfig& config, ByteLink& link)
    : config_(config), link_(&link), parser_(*this) {
  // PX4 drops out of offboard below 2 Hz; a slower configured stream could never work.
  if (config_.setpoint_period_ns >= 500 * kNsPerMs) config_.setpoint_period_ns = 100 * kNsPerMs;
  odometry_ned_.pose_covariance.fill(0.0F);
  odometry_ned_.pose_covariance[0] = std::numeric_limits<float>::quiet_NaN();  // unknown covariance
  odometry_ned_.velocity_covariance.fill(0.0F);
  odometry_ned_.velocity_covariance[0] = std::numeric_limits<float>::quiet_NaN();
  odometry_ned_.estimator_type = ml::kEstimatorTypeLidar;
}

void AutopilotSession::set_setpoint(const PositionSetpointEnu& sp) {
  const Eigen::Vector3d p_ned = frames::enu_to_ned(sp.position_enu_m);
  setpoint_ned_.x = static_cast<float>(p_ned.x());
  setpoint_ned_.y = static_cast<float>(p_ned.y());
  setpoint_ned_.z = static_cast<float>(p_ned.z());
  setpoint_ned_.yaw = static_cast<float>(frames::yaw_enu_to_ned(sp.yaw_enu_rad));
  std::uint16_t mask = 0;
  // An optional ENU vector into three NED fields, or zeros and its ignore bit.
  const auto put_ned = [&mask](const std::optional<Eigen::Vector3d>& enu, float& x, float& y, float& z,
                               std::uint16_t ignore_bit) {
    const Eigen::Vector3d ned = enu ? frames::enu_to_ned(*enu) : Eigen::Vector3d::Zero();
    x = static_cast<float>(ned.x());
    y = static_cast<float>(ned.y());
    z = static_cast<float>(ned.z());
    if (!enu) mask |= ignore_bit;
  };
  put_ned(sp.acceleration_enu_mps2, setpoint_ned_.afx, setpoint_ned_.afy, setpoint_ned_.afz, ml::kIgnoreAcceleration);
  put_ned(sp.velocity_enu_mps, setpoint_ned_.vx, setpoint_ned_.vy, setpoint_ned_.vz, ml::kIgnoreVelocity);
  if (sp.yaw_rate_enu_radps) {
    setpoint_ned_.yaw_rate = static_cast<float>(-*sp.yaw_rate_enu_radps);  // NED yaw turns the other way
  } else {
    setpoint_ned_.yaw_rate = 0.0F;
    mask |= ml::kIgnoreYawRate;
  }
  setpoint_ned_.type_mask = mask;
  setpoint_ned_.target_system = config_.target_system;
  setpoint_ned_.target_component = config_.target_component;
  setpoint_ned_.coordinate_frame = ml::kFrameLocalNed;
  have_setpoint_ = true;
}

void AutopilotSession::set_external_pose(const Pose& pose_enu_flu, const Twist& twist, TimeNs stamp_ns) {
  const Pose ned = frames::pose_enu_to_ned(pose_enu_flu);
  odometry_ned_.time_usec = static_cast<std::uint64_t>(stamp_ns / kNsPerUs);
  odometry_ned_.x = static_cast<float>(ned.position.x());
  odometry_ned_.y = static_cast<float>(ned.position.y());
  odometry_ned_.z = static_cast<float>(ned.position.z());
  odometry_ned_.q = {static_cast<float>(ned.orientation.w()), static_cast<float>(ned.orientation.x()),
                     static_cast<float>(ned.orientation.y()), static_cast<float>(ned.orientation.z())};
  // ODOMETRY velocity is in child_frame_id (MAV_FRAME_BODY_FRD); Twist::linear is in the parent (ENU).
  const Eigen::Vector3d v_frd = ned.orientation.conjugate() * frames::enu_to_ned(twist.linear);
  const Eigen::Vector3d w_frd = frames::flu_to_frd(twist.angular);
  odometry_ned_.vx = static_cast<float>(v_frd.x());
  odometry_ned_.vy = static_cast<float>(v_frd.y());
  odometry_ned_.vz = static_cast<float>(v_frd.z());
  odometry_ned_.rollspeed = static_cast<float>(w_frd.x());
  odometry_ned_.pitchspeed = static_cast<float>(w_frd.y());
  odometry_ned_.yawspeed = static_cast<float>(w_frd.z());
  odometry_ned_.frame_id = ml::kFrameLocalNed;
  odometry_ned_.child_frame_id = ml::kFrameBodyFrd;
  have_pose_ = true;
}

void AutopilotSession::request_offboard() {
  phase_ = OffboardPhase::kWaitingForAutopilot;
  failure_ = "";
}

template <class T>
void AutopilotSession::send(const T& message) {
  const std::size_t n = ml::encode(message, {seq_++, config_.system_id, config_.component_id}, tx_);
  if (n == 0 || !link_->write(std::span<const std::uint8_t>(tx_.data(), n))) ++stats_.write_failures;
}

void AutopilotSession::send_command(std::uint16_t command, float param1, float param2, float param3) {
  ml::CommandLong c;
  c.command = command;
  c.param = {param1, param2, param3, 0.0F, 0.0F, 0.0F, 0.0F};
  c.target_system = config_.target_system;
  c.target_component = config_.target_component;
  c.confirmation = static_cast<std::uint8_t>(attempts_);  // 0 first, +1 per retransmission (MAVLink command protocol)
  send(c);
  ++stats_.commands_sent;
  ++attempts_;
  pending_command_ = command;
  pending_params_ = {param1, param2, param3};
  command_deadline_ns_ = now_ns_ + config_.command_timeout_ns;
  ack_arrived_ = false;
}

void AutopilotSession::step(TimeNs now_ns) {
  now_ns_ = now_ns;
  if (boot_ns_ < 0) boot_ns_ = now_ns;
  for (int i = 0; i < 32; ++i) {  // bounded read
    const long n = link_->read(rx_);
    if (n < 0) ++stats_.read_errors;
    if (n <= 0) break;
    parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)));
  }
  if (now_ns >= next_heartbeat_ns_) {
    ml::Heartbeat hb;
    hb.type = ml::kMavTypeOnboardController;
    hb.autopilot = ml::kMavAutopilotInvalid;
    hb.system_status = ml::kMavStateActive;
    send(hb);
    ++stats_.heartbeats_sent;
    next_heartbeat_ns_ = now_ns + config_.heartbeat_period_ns;
  }
  if (have_setpoint_ && now_ns >= next_setpoint_ns_) {
    setpoint_ned_.time_boot_ms = static_cast<std::uint32_t>((now_ns - boot_ns_) / kNsPerMs);
    send(setpoint_ned_);
    ++stats_.setpoints_sent;
    next_setpoint_ns_ = now_ns + config_.setpoint_period_ns;
  }
  if (config_.send_odometry && have_pose_ && now_ns >= next_odometry_ns_) {
    send(odometry_ned_);
    ++stats_.odometry_sent;
    next_odometry_ns_ = now_ns + config_.odometry_period_ns;
  }
  advance(now_ns);
}

void AutopilotSession::advance(TimeNs now_ns) {
  switch (phase_) {
    case OffboardPhase::kIdle:
    case OffboardPhase::kFailed:
    case OffboardPhase::kActive:
      return;
    case OffboardPhase::kWaitingForAutopilot:
      if (!have_setpoint_) return;  // nothing to stream yet
      if (link_alive(now_ns)) {
        phase_ = OffboardPhase::kWarmingUp;
        warmup_start_ns_ = now_ns;
      }
      return;
    case OffboardPhase::kWarmingUp:
      if (!link_alive(now_ns)) {
        phase_ = OffboardPhase::kWaitingForAutopilot;
        return;
      }
      if (now_ns - warmup_start_ns_ >= config_.offboard_warmup_ns) {
        phase_ = OffboardPhase::kRequestingOffboard;
        attempts_ = 0;
        send_command(ml::kCmdDoSetMode, static_cast<float>(ml::kModeFlagCustomModeEnabled),
                     static_cast<float>(ml::kPx4MainModeOffboard), 0.0F);
      }
      return;
    case OffboardPhase::kRequestingOffboard:
    case OffboardPhase::kArming: {
      if (ack_arrived_) {
        ack_arrived_ = false;
        if (ack_result_ == ml::kResultAccepted) {
          if (phase_ == OffboardPhase::kRequestingOffboard) {
            phase_ = OffboardPhase::kArming;
            attempts_ = 0;
            send_command(ml::kCmdComponentArmDisarm, 1.0F, 0.0F, 0.0F);
          } else {
            phase_ = OffboardPhase::kActive;
          }
          return;
        }
        if (ack_result_ == ml::kResultInProgress) {
          command_deadline_ns_ = now_ns + config_.command_timeout_ns;  // keep waiting for the final ACK
          return;
        }
        if (ack_result_ != ml::kResultTemporarilyRejected) {
          fail(phase_ == OffboardPhase::kRequestingOffboard ? "autopilot refused OFFBOARD mode"
                                                            : "autopilot refused to arm");
          return;
        }
        // Temporarily rejected (PX4: setpoints not streaming long enough yet): retry after a timeout.
        command_deadline_ns_ = now_ns + config_.command_timeout_ns;
      }
      if (now_ns >= command_deadline_ns_) {
        if (attempts_ >= config_.command_attempts) {
          fail(phase_ == OffboardPhase::kRequestingOffboard ? "no accepting ACK for OFFBOARD mode after all attempts"
                                                            : "no accepting ACK for arming after all attempts");
          return;
        }
        send_command(pending_command_, pending_params_[0], pending_params_[1], pending_params_[2]);
      }
      return;
    }
  }
}

void AutopilotSession::on_frame(const ml::Frame& f) {
  if (f.sysid != config_.target_system || f.compid != config_.target_component) {
    ++stats_.frames_from_others;
    return;
  }
  switch (f.msgid) {
    case ml::Heartbeat::kId: {
      const auto hb = f.as<ml::Heartbeat>();
      if (hb.autopilot == ml::kMavAutopilotInvalid) return;  // not a flight controller
      vehicle_.heartbeat_ns = now_ns_;
      vehicle_.armed = (hb.base_mode & ml::kModeFlagSafetyArmed) != 0;
      vehicle_.custom_mode = hb.custom_mode;
      vehicle_.offboard = (hb.base_mode & ml::kModeFlagCustomModeEnabled) != 0 &&
                          ((hb.custom_mode >> 16) & 0xFF) == ml::kPx4MainModeOffboard;
      vehicle_.system_status = hb.system_status;
      return;
    }
    case ml::CommandAck::kId: {
      const auto ack = f.as<ml::CommandAck>();
      ++stats_.acks_received;
      if (ack.command == pending_command_) {
        ack_arrived_ = true;
        ack_result_ = ack.result;
        last_ack_result_ = ack.result;
      }
      return;
    }
    case ml::LocalPositionNed::kId: {
      const auto m = f.as<ml::LocalPositionNed>();
      vehicle_.position_ns = now_ns_;
      vehicle_.position_enu_m = frames::ned_to_enu(vec(m.x, m.y, m.z));
      vehicle_.velocity_enu_mps = frames::ned_to_enu(vec(m.vx, m.vy, m.vz));
      return;
    }
    case ml::Attitude::kId: {
      const auto m = f.as<ml::Attitude>();
      const Eigen::Quaterniond q_ned_frd = Eigen::AngleAxisd(d(m.yaw), Eigen::Vector3d::UnitZ()) *
                                           Eigen::AngleAxisd(d(m.pitch), Eigen::Vector3d::UnitY()) *
                                           Eigen::AngleAxisd(d(m.roll), Eigen::Vector3d::UnitX());
      vehicle_.attitude_ns = now_ns_;
      vehicle_.orientation_enu_flu = frames::ned_frd_to_enu_flu(q_ned_frd);
      vehicle_.angular_velocity_flu_radps = frames::frd_to_flu(vec(m.rollspeed, m.pitchspeed, m.yawspeed));
      return;
    }
    case ml::Odometry::kId: {
      const auto m = f.as<ml::Odometry>();
      if (m.frame_id != ml::kFrameLocalNed) return;  // only the local NED estimate is understood
      const Eigen::Quaterniond q_ned_frd = Eigen::Quaterniond(d(m.q[0]), d(m.q[1]), d(m.q[2]), d(m.q[3])).normalized();
      vehicle_.position_ns = now_ns_;
      vehicle_.attitude_ns = now_ns_;
      vehicle_.position_enu_m = frames::ned_to_enu(vec(m.x, m.y, m.z));
      vehicle_.orientation_enu_flu = frames::ned_frd_to_enu_flu(q_ned_frd);
      if (m.child_frame_id == ml::kFrameBodyFrd) {
        vehicle_.velocity_enu_mps = frames::ned_to_enu(q_ned_frd * vec(m.vx, m.vy, m.vz));
      }
      vehicle_.angular_velocity_flu_radps = frames::frd_to_flu(vec(m.rollspeed, m.pitchspeed, m.yawspeed));
      return;
    }
    case ml::BatteryStatus::kId: {
      const auto m = f.as<ml::BatteryStatus>();
      double mv = 0.0;
      bool any = false;
      for (std::uint16_t cell : m.voltages) {
        if (cell == ml::BatteryStatus::kCellUnused) continue;
        mv += cell;
        any = true;
      }
      BatteryState& b = vehicle_.battery;
      b.stamp_ns = now_ns_;
      b.voltage_v = any ? mv * 1e-3 : std::numeric_limits<double>::quiet_NaN();
      b.current_a = m.current_battery < 0 ? std::numeric_limits<double>::quiet_NaN() : m.current_battery * 1e-2;
      b.remaining_pct = m.battery_remaining;
      b.consumed_mah = m.current_consumed < 0 ? std::numeric_limits<double>::quiet_NaN() : m.current_consumed;
      return;
    }
    case ml::SysStatus::kId: {
      const auto m = f.as<ml::SysStatus>();
      if (vehicle_.battery.stamp_ns != 0) return;  // BATTERY_STATUS is the richer source once seen
      if (m.voltage_battery != std::numeric_limits<std::uint16_t>::max()) {
        vehicle_.battery.voltage_v = m.voltage_battery * 1e-3;
      }
      vehicle_.battery.remaining_pct = m.battery_remaining;
      return;
    }
    case ml::ExtendedSysState::kId:
      vehicle_.landed_state = f.as<ml::ExtendedSysState>().landed_state;
      return;
    case ml::StatusText::kId: {
      const auto m = f.as<ml::StatusText>();
      ++vehicle_.status_texts;
      vehicle_.last_status_severity = m.severity;
      std::memcpy(vehicle_.last_status_text.data(), m.text.data(), m.text.size());
      vehicle_.last_status_text[50] = '\0';
      return;
    }
    default:
      return;
  }
}

}  // namespace ballast::drivers::autopilot
