#pragma once
// A PX4-like autopilot on a MAVLink link, for the HIL rig and the loopback tests. It behaves as PX4's
// commander and mavlink modules do for an offboard companion computer:
//   - HEARTBEAT at 1 Hz (MAV_TYPE_QUADROTOR, MAV_AUTOPILOT_PX4, custom mode with the PX4 main mode);
//   - accepts SET_POSITION_TARGET_LOCAL_NED and tracks the stream's rate;
//   - MAV_CMD_DO_SET_MODE to OFFBOARD is accepted only after setpoints have streamed for ≥ 1 s with no
//     gap ≥ 0.5 s (> 2 Hz), else TEMPORARILY_REJECTED; MAV_CMD_COMPONENT_ARM_DISARM arms/disarms;
//   - in OFFBOARD, a setpoint gap longer than offboard_loss_timeout (COM_OF_LOSS_T) falls back to
//     AUTO.LOITER (hold) with a STATUSTEXT;
//   - reports the vehicle state the simulator supplies: ATTITUDE, LOCAL_POSITION_NED and ODOMETRY at the
//     telemetry rate, BATTERY_STATUS, SYS_STATUS and EXTENDED_SYS_STATE at 1 Hz.
// Vehicle dynamics are the simulator's business: set_vehicle() each step.
#include <cstdint>
#include <optional>

#include <Eigen/Geometry>

#include "core/time.hpp"
#include "drivers/autopilot/byte_link.hpp"
#include "drivers/autopilot/mavlink_codec.hpp"

namespace ballast::hil {

/// Vehicle truth in the autopilot's frames (NED world, FRD body), as PX4 would estimate it.
struct Px4VehicleNed {
  Eigen::Vector3d position_ned_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_ned_mps = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation_ned_frd = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity_frd_radps = Eigen::Vector3d::Zero();
  double battery_voltage_v = 16.2;
  double battery_current_a = 12.5;
  int battery_remaining_pct = 87;
  double battery_consumed_mah = 640.0;
  bool landed = true;
};

struct Px4EmulatorConfig {
  std::uint8_t system_id = 1;
  std::uint8_t component_id = 1;
  TimeNs heartbeat_period_ns = kNsPerS;
  TimeNs telemetry_period_ns = 20 * kNsPerMs;  ///< 50 Hz attitude / position / odometry
  TimeNs slow_period_ns = kNsPerS;             ///< battery, sys status, extended sys state
  TimeNs offboard_min_stream_ns = kNsPerS;
  TimeNs offboard_max_gap_ns = 500 * kNsPerMs;
  TimeNs offboard_loss_timeout_ns = 500 * kNsPerMs;
  int ignore_first_commands = 0;  ///< drop this many COMMAND_LONGs unanswered (tests the retries)
};

class Px4Emulator final : private drivers::mavlink::FrameHandler {
 public:
  Px4Emulator(const Px4EmulatorConfig& config, drivers::autopilot::ByteLink& link);

  void set_vehicle(const Px4VehicleNed& vehicle) { vehicle_ = vehicle; }
  /// One step at time `now_ns`: read commands and setpoints, send what is due.
  void step(TimeNs now_ns);

  [[nodiscard]] bool armed() const { return armed_; }
  [[nodiscard]] bool offboard() const { return main_mode_ == drivers::mavlink::kPx4MainModeOffboard; }
  [[nodiscard]] std::uint8_t main_mode() const { return main_mode_; }
  [[nodiscard]] std::uint64_t setpoints_received() const { return setpoints_; }
  [[nodiscard]] std::uint64_t commands_received() const { return commands_; }
  [[nodiscard]] std::uint64_t offboard_rejections() const { return rejections_; }
  [[nodiscard]] std::uint64_t offboard_losses() const { return losses_; }
  [[nodiscard]] const std::optional<drivers::mavlink::SetPositionTargetLocalNed>& last_setpoint() const {
    return last_setpoint_;
  }
  [[nodiscard]] const std::optional<drivers::mavlink::Odometry>& last_external_odometry() const {
    return last_odometry_;
  }
  [[nodiscard]] const drivers::mavlink::ParserStats& parser_stats() const { return parser_.stats(); }

 private:
  void on_frame(const drivers::mavlink::Frame& frame) override;
  void handle_command(const drivers::mavlink::CommandLong& c);
  void ack(std::uint16_t command, std::uint8_t result);
  void status_text(std::uint8_t severity, const char* text);
  template <class T>
  void send(const T& m);

  Px4EmulatorConfig config_;
  drivers::autopilot::ByteLink* link_;
  drivers::mavlink::Parser parser_;
  std::array<std::uint8_t, drivers::mavlink::kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, 2048> rx_{};
  std::uint8_t seq_ = 0;
  TimeNs now_ns_ = 0;
  TimeNs boot_ns_ = -1;
  Px4VehicleNed vehicle_;

  bool armed_ = false;
  std::uint8_t main_mode_ = drivers::mavlink::kPx4MainModeAuto;  // AUTO.LOITER until told otherwise
  std::uint8_t sub_mode_ = drivers::mavlink::kPx4SubModeAutoLoiter;
  TimeNs stream_start_ns_ = -1;
  TimeNs last_setpoint_ns_ = -1;
  std::uint64_t setpoints_ = 0;
  std::uint64_t commands_ = 0;
  std::uint64_t rejections_ = 0;
  std::uint64_t losses_ = 0;
  int ignored_ = 0;
  std::optional<drivers::mavlink::SetPositionTargetLocalNed> last_setpoint_;
  std::optional<drivers::mavlink::Odometry> last_odometry_;
  TimeNs next_heartbeat_ns_ = 0;
  TimeNs next_telemetry_ns_ = 0;
  TimeNs next_slow_ns_ = 0;
};

}  // namespace ballast::hil
