#pragma once
// The flight computer's MAVLink session with a PX4 autopilot: heartbeats, the offboard sequence as PX4
// expects it, setpoints out, vehicle state in. This is the one place where Ballast's ENU/FLU meets the
// autopilot's NED/FRD (core/frames.hpp); everything this class takes or gives is ENU/FLU.
//
// Offboard sequence (PX4 user guide "Offboard Mode"; PX4 refuses OFFBOARD unless setpoints already
// stream faster than 2 Hz, and leaves it when they stop for COM_OF_LOSS_T):
//   1. heartbeats at 1 Hz from the start; wait for the autopilot's heartbeat;
//   2. stream SET_POSITION_TARGET_LOCAL_NED at setpoint_period (default 20 Hz) for ≥ offboard_warmup (1.5 s);
//   3. COMMAND_LONG MAV_CMD_DO_SET_MODE (custom mode, PX4 main mode OFFBOARD); wait for COMMAND_ACK,
//      resend on timeout or temporary rejection with confirmation+1, up to command_attempts;
//   4. COMMAND_LONG MAV_CMD_COMPONENT_ARM_DISARM (1); same ACK handling;
//   5. active: keep streaming; the heartbeat shows armed + OFFBOARD.
// step() is one bounded, non-blocking iteration of the task: read the link, parse, send what is due.
// After construction nothing allocates.
#include <array>
#include <cstdint>
#include <optional>

#include <Eigen/Geometry>

#include "core/geometry.hpp"
#include "core/time.hpp"
#include "drivers/autopilot/byte_link.hpp"
#include "drivers/autopilot/mavlink_codec.hpp"

namespace ballast::drivers::autopilot {

struct SessionConfig {
  std::uint8_t system_id = 1;       ///< ours: PX4's default companion computer shares the vehicle's system id
  std::uint8_t component_id = 191;  ///< MAV_COMP_ID_ONBOARD_COMPUTER
  std::uint8_t target_system = 1;
  std::uint8_t target_component = 1;  ///< MAV_COMP_ID_AUTOPILOT1
  TimeNs heartbeat_period_ns = kNsPerS;
  TimeNs setpoint_period_ns = 50 * kNsPerMs;    ///< 20 Hz; must be < 500 ms (PX4 wants > 2 Hz)
  TimeNs offboard_warmup_ns = 1500 * kNsPerMs;  ///< PX4 wants ≥ 1 s of setpoints before the switch
  TimeNs command_timeout_ns = 500 * kNsPerMs;
  int command_attempts = 5;
  TimeNs link_timeout_ns = 3 * kNsPerS;  ///< autopilot heartbeat older than this: link lost
  bool send_odometry = false;            ///< external pose to the autopilot's estimator (EKF2 vision fusion)
  TimeNs odometry_period_ns = 20 * kNsPerMs;
};

enum class OffboardPhase : std::uint8_t {
  kIdle,  ///< streaming heartbeats (and setpoints once set); offboard not requested
  kWaitingForAutopilot,
  kWarmingUp,  ///< setpoints streaming, waiting out offboard_warmup
  kRequestingOffboard,
  kArming,
  kActive,
  kFailed,  ///< see failure()
};
const char* to_string(OffboardPhase phase);

/// A position setpoint in the world frame.
struct PositionSetpointEnu {
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  double yaw_enu_rad = 0.0;
  std::optional<Eigen::Vector3d> velocity_enu_mps;       ///< feed-forward when set
  std::optional<Eigen::Vector3d> acceleration_enu_mps2;  ///< feed-forward when set (afx/afy/afz)
  std::optional<double> yaw_rate_enu_radps;              ///< feed-forward when set (yaw_rate)
};

struct BatteryState {
  TimeNs stamp_ns = 0;
  double voltage_v = 0.0;     ///< NaN unknown
  double current_a = 0.0;     ///< NaN unknown
  int remaining_pct = -1;     ///< −1 unknown
  double consumed_mah = 0.0;  ///< NaN unknown
};

/// What the autopilot reports, in ENU/FLU.
struct VehicleState {
  TimeNs heartbeat_ns = 0;  ///< last autopilot heartbeat (session clock); 0 = never
  bool armed = false;
  bool offboard = false;
  std::uint32_t custom_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t landed_state = 0;
  TimeNs position_ns = 0;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();
  TimeNs attitude_ns = 0;
  Eigen::Quaterniond orientation_enu_flu = Eigen::Quaterniond::Identity();
  Eigen::Vector3d angular_velocity_flu_radps = Eigen::Vector3d::Zero();
  BatteryState battery;
  std::uint64_t status_texts = 0;
  std::uint8_t last_status_severity = 0;
  std::array<char, 51> last_status_text{};  ///< NUL-terminated
};

struct SessionStats {
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t setpoints_sent = 0;
  std::uint64_t odometry_sent = 0;
  std::uint64_t commands_sent = 0;
  std::uint64_t acks_received = 0;
  std::uint64_t write_failures = 0;
  std::uint64_t read_errors = 0;
  std::uint64_t frames_from_others = 0;  ///< not the target system/component: ignored
};

class AutopilotSession final : private mavlink::FrameHandler {
 public:
  AutopilotSession(const SessionConfig& config, ByteLink& link);

  /// The setpoint to stream from now on (ENU/FLU → NED/FRD here).
  void set_setpoint(const PositionSetpointEnu& setpoint);
  /// The external pose estimate to send as ODOMETRY (when config.send_odometry).
  void set_external_pose(const Pose& pose_enu_flu, const Twist& twist, TimeNs stamp_ns);
  /// Starts the offboard sequence (needs a setpoint). Calling it again after kFailed restarts it.
  void request_offboard();

  /// One step at session time `now_ns` (monotonic; virtual in tests).
  void step(TimeNs now_ns);

  [[nodiscard]] OffboardPhase phase() const { return phase_; }
  /// Why the sequence failed (static text; empty unless kFailed).
  [[nodiscard]] const char* failure() const { return failure_; }
  [[nodiscard]] const VehicleState& vehicle() const { return vehicle_; }
  [[nodiscard]] bool link_alive(TimeNs now_ns) const {
    return vehicle_.heartbeat_ns != 0 && now_ns - vehicle_.heartbeat_ns <= config_.link_timeout_ns;
  }
  [[nodiscard]] const SessionStats& stats() const { return stats_; }
  [[nodiscard]] const mavlink::ParserStats& parser_stats() const { return parser_.stats(); }
  /// The last ACK result for `command` (−1 if none yet).
  [[nodiscard]] int last_ack_result() const { return last_ack_result_; }

 private:
  void on_frame(const mavlink::Frame& frame) override;
  template <class T>
  void send(const T& message);
  void send_command(std::uint16_t command, float param1, float param2, float param3);
  void advance(TimeNs now_ns);
  void fail(const char* why) {
    phase_ = OffboardPhase::kFailed;
    failure_ = why;
  }

  SessionConfig config_;
  ByteLink* link_;
  mavlink::Parser parser_;
  std::array<std::uint8_t, mavlink::kMaxFrameBytes> tx_{};
  std::array<std::uint8_t, 2048> rx_{};
  std::uint8_t seq_ = 0;
  TimeNs now_ns_ = 0;
  TimeNs boot_ns_ = -1;

  OffboardPhase phase_ = OffboardPhase::kIdle;
  const char* failure_ = "";
  bool have_setpoint_ = false;
  mavlink::SetPositionTargetLocalNed setpoint_ned_;
  bool have_pose_ = false;
  mavlink::Odometry odometry_ned_;
  TimeNs next_heartbeat_ns_ = 0;
  TimeNs next_setpoint_ns_ = 0;
  TimeNs next_odometry_ns_ = 0;
  TimeNs warmup_start_ns_ = 0;

  // The command in flight.
  std::uint16_t pending_command_ = 0;
  std::array<float, 3> pending_params_{};
  int attempts_ = 0;
  TimeNs command_deadline_ns_ = 0;
  bool ack_arrived_ = false;
  std::uint8_t ack_result_ = 0;
  int last_ack_result_ = -1;

  VehicleState vehicle_;
  SessionStats stats_;
};

}  // namespace ballast::drivers::autopilot
