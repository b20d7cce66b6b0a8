#pragma once
// The multirotor and the models that ride on it (IMU, battery). The controller follows PX4's
// multicopter cascade (mc_pos_control: position P -> velocity PID -> acceleration -> thrust vector
// with a tilt limit; the attitude loop is modelled as a first-order response of the thrust axis and
// a rate-limited yaw). The plant is a point mass with thrust along the body z axis, linear drag and a
// coloured random disturbance (seeded), integrated semi-implicitly at the physics rate.
// Everything is allocation-free and deterministic.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/geometry.hpp"
#include "core/imu_sample.hpp"
#include "core/time.hpp"
#include "sim/rng.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

inline constexpr double kGravityMps2 = 9.80665;

/// What the flight program sends the autopilot (cf. SET_POSITION_TARGET_LOCAL_NED, in ENU).
struct Setpoint {
  enum class Mode : std::uint8_t { kPosition, kVelocity };
  Mode mode = Mode::kPosition;
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();  ///< feed-forward (position mode) or target
  /// Feed-forward acceleration (SET_POSITION_TARGET_LOCAL_NED afx/afy/afz), added to the velocity loop's
  /// output as PX4's mc_pos_control does with its trajectory's acceleration.
  Eigen::Vector3d acceleration_enu_mps2 = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  /// Feed-forward yaw rate (SET_POSITION_TARGET_LOCAL_NED yaw_rate, ENU), added to the yaw loop's P term as PX4's
  /// attitude controller adds its setpoint's yawspeed.
  double yaw_rate_radps = 0;
};

struct VehicleState {
  Pose pose;  ///< body FLU in world ENU
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_enu_mps2 = Eigen::Vector3d::Zero();  ///< kinematic acceleration
  Eigen::Vector3d angular_velocity_flu_radps = Eigen::Vector3d::Zero();
  double thrust_mps2 = kGravityMps2;  ///< specific thrust along body z
};

class Multirotor {
 public:
  Multirotor(const VehicleSpec& spec, const Pose& start, std::uint64_t seed);

  void set_setpoint(const Setpoint& setpoint) { setpoint_ = setpoint; }
  [[nodiscard]] const Setpoint& setpoint() const { return setpoint_; }
  /// Advances controller and plant by `dt_s`.
  void step(double dt_s);
  [[nodiscard]] const VehicleState& state() const { return state_; }
  /// After a contact: put the body at `position_enu_m` (free of the world) and remove the part of
  /// its velocity that points into the contact (`normal_enu` points from the world to the robot):
  /// the collision-tolerant frame rests against the structure and can slide or back off. The
  /// velocity integrators are reset so they do not wind up against the wall.
  void resolve_contact(const Eigen::Vector3d& position_enu_m, const Eigen::Vector3d& normal_enu);
  [[nodiscard]] const VehicleSpec& spec() const { return spec_; }

 private:
  VehicleSpec spec_;
  VehicleState state_;
  Setpoint setpoint_;
  Eigen::Vector3d velocity_integral_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d disturbance_mps2_ = Eigen::Vector3d::Zero();
  double yaw_rad_ = 0;
  Rng rng_;
};

/// VN-100-like IMU: white noise from the noise densities at the output rate plus a random-walk bias.
class ImuModel {
 public:
  ImuModel(const ImuSpec& spec, std::uint64_t seed);
  [[nodiscard]] TimeNs period_ns() const { return period_ns_; }
  /// One sample at `stamp_ns` of a body with kinematic acceleration `accel_enu_mps2`, orientation
  /// `q_world_body` and angular rate `omega_flu_radps`. Advances the bias walk by one period.
  ImuSample sample(TimeNs stamp_ns, const Eigen::Vector3d& accel_enu_mps2, const Eigen::Quaterniond& q_world_body,
                   const Eigen::Vector3d& omega_flu_radps);

 private:
  ImuSpec spec_;
  TimeNs period_ns_;
  Eigen::Vector3d accel_bias_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro_bias_ = Eigen::Vector3d::Zero();
  Rng rng_;
};

/// 4S LiPo drained by hover power plus a speed term; voltage falls linearly with charge from
/// 4.2 V to 3.5 V per cell (a usable-range approximation of the discharge curve).
class BatteryModel {
 public:
  explicit BatteryModel(const BatterySpec& spec) : spec_(spec) {}
  void step(double dt_s, double speed_mps);
  [[nodiscard]] double remaining_fraction() const { return remaining_fraction_; }
  [[nodiscard]] double voltage_v() const;
  [[nodiscard]] double current_a() const { return current_a_; }
  [[nodiscard]] double power_w() const { return power_w_; }
  [[nodiscard]] bool at_reserve() const { return remaining_fraction_ <= spec_.reserve_fraction; }
  /// Hover endurance from full, s (capacity · nominal voltage / hover power).
  [[nodiscard]] double hover_endurance_s() const;
  /// A full battery in place of this one (a swap between sorties).
  void swap() {
    remaining_fraction_ = 1.0;
    current_a_ = 0.0;
    power_w_ = 0.0;
  }
  [[nodiscard]] const BatterySpec& spec() const { return spec_; }

 private:
  BatterySpec spec_;
  double remaining_fraction_ = 1.0;
  double current_a_ = 0;
  double power_w_ = 0;
};

}  // namespace ballast::sim
