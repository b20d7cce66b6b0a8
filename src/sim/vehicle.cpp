#include "sim/vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace ballast::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

void limit_norm_xy(Eigen::Vector3d& v, double max_norm) {
  const double n = v.head<2>().norm();
  if (n > max_norm && n > 0) v.head<2>() *= max_norm / n;
}

// Rotation whose z axis is `body_z` and whose x axis points along `yaw_rad` as well as it can
// (PX4 ControlMath::bodyzToAttitude).
Eigen::Matrix3d attitude_from_z_and_yaw(const Eigen::Vector3d& body_z, double yaw_rad) {
  const Eigen::Vector3d x_course(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  Eigen::Vector3d body_y = body_z.cross(x_course);
  if (body_y.squaredNorm() < 1e-12) body_y = Eigen::Vector3d::UnitY();
  body_y.normalize();
  const Eigen::Vector3d body_x = body_y.cross(body_z);
  Eigen::Matrix3d r;
  r.col(0) = body_x;
  r.col(1) = body_y;
  r.col(2) = body_z;
  return r;
}

}  // namespace

Multirotor::Multirotor(const VehicleSpec& spec, const Pose& start, std::uint64_t seed) : spec_(spec), rng_(seed) {
  state_.pose = start;
  yaw_rad_ = start.yaw_rad();
  state_.pose.orientation = Eigen::Quaterniond(attitude_from_z_and_yaw(Eigen::Vector3d::UnitZ(), yaw_rad_));
  setpoint_.position_enu_m = start.position;
  setpoint_.yaw_rad = yaw_rad_;
}

void Multirotor::resolve_contact(const Eigen::Vector3d& position_enu_m, const Eigen::Vector3d& normal_enu) {
  state_.pose.position = position_enu_m;
  const double into = state_.velocity_enu_mps.dot(normal_enu);
  if (into < 0) state_.velocity_enu_mps -= into * normal_enu;
  state_.accel_enu_mps2.setZero();
  velocity_integral_.setZero();
}

void Multirotor::step(double dt_s) {
  const VehicleSpec& v = spec_;
  // ---- position loop (P) ----
  Eigen::Vector3d vel_sp = setpoint_.velocity_enu_mps;
  if (setpoint_.mode == Setpoint::Mode::kPosition) {
    const Eigen::Vector3d e = setpoint_.position_enu_m - state_.pose.position;
    vel_sp += Eigen::Vector3d(v.position_gain_xy * e.x(), v.position_gain_xy * e.y(), v.position_gain_z * e.z());
  }
  limit_norm_xy(vel_sp, v.max_speed_xy_mps);
  vel_sp.z() = std::clamp(vel_sp.z(), -v.max_speed_down_mps, v.max_speed_up_mps);

  // ---- velocity loop (PID, derivative on the measured acceleration as PX4 does) ----
  const Eigen::Vector3d e_v = vel_sp - state_.velocity_enu_mps;
  const Eigen::Vector3d kp(v.velocity_p_xy, v.velocity_p_xy, v.velocity_p_z);
  const Eigen::Vector3d ki(v.velocity_i_xy, v.velocity_i_xy, v.velocity_i_z);
  const Eigen::Vector3d kd(v.velocity_d_xy, v.velocity_d_xy, v.velocity_d_z);
  Eigen::Vector3d acc_sp = setpoint_.acceleration_enu_mps2 + kp.cwiseProduct(e_v) +
                           ki.cwiseProduct(velocity_integral_) - kd.cwiseProduct(state_.accel_enu_mps2);
  const Eigen::Vector3d acc_unlimited = acc_sp;
  limit_norm_xy(acc_sp, v.max_accel_xy_mps2);
  acc_sp.z() = std::clamp(acc_sp.z(), -v.max_accel_z_mps2, v.max_accel_z_mps2);
  // Anti-windup: integrate only while the output is not saturated (or the error unwinds it).
  const bool sat_xy = (acc_unlimited.head<2>() - acc_sp.head<2>()).norm() > 1e-9;
  const bool sat_z = std::abs(acc_unlimited.z() - acc_sp.z()) > 1e-9;
  if (!sat_xy) velocity_integral_.head<2>() += e_v.head<2>() * dt_s;
  if (!sat_z || e_v.z() * acc_sp.z() < 0) velocity_integral_.z() += e_v.z() * dt_s;

  // ---- acceleration -> thrust vector with tilt limit (vertical first, as PX4) ----
  Eigen::Vector3d f = acc_sp + Eigen::Vector3d(0, 0, kGravityMps2);
  f.z() = std::max(f.z(), 0.2 * kGravityMps2);
  const double max_h = f.z() * std::tan(v.max_tilt_deg * kDegToRad);
  limit_norm_xy(f, max_h);
  const Eigen::Vector3d z_des = f.normalized();
  const double thrust_sp = f.norm();

  // ---- attitude: first-order thrust axis, rate-limited yaw ----
  const Eigen::Matrix3d r_old = state_.pose.orientation.toRotationMatrix();
  const double a_att = 1.0 - std::exp(-dt_s / v.attitude_time_constant_s);
  const Eigen::Vector3d body_z = (r_old.col(2) + a_att * (z_des - r_old.col(2))).normalized();
  const double max_rate = v.max_yaw_rate_deg_s * kDegToRad;
  const double yaw_rate = std::clamp(
      v.yaw_gain * wrap_angle_rad(setpoint_.yaw_rad - yaw_rad_) + setpoint_.yaw_rate_radps, -max_rate, max_rate);
  yaw_rad_ = wrap_angle_rad(yaw_rad_ + yaw_rate * dt_s);
  const Eigen::Matrix3d r_new = attitude_from_z_and_yaw(body_z, yaw_rad_);
  const Eigen::AngleAxisd delta(r_old.transpose() * r_new);
  state_.angular_velocity_flu_radps = delta.axis() * (delta.angle() / dt_s);
  state_.pose.orientation = Eigen::Quaterniond(r_new).normalized();

  // ---- thrust lag, disturbance, plant ----
  state_.thrust_mps2 += (1.0 - std::exp(-dt_s / v.thrust_time_constant_s)) * (thrust_sp - state_.thrust_mps2);
  if (v.disturbance_accel_sigma_mps2 > 0) {
    // Ornstein-Uhlenbeck with stationary σ: air recirculating in a closed tank.
    const double tau = v.disturbance_time_constant_s;
    const double k = v.disturbance_accel_sigma_mps2 * std::sqrt(2.0 * dt_s / tau);
    for (int i = 0; i < 3; ++i) disturbance_mps2_[i] += -disturbance_mps2_[i] * dt_s / tau + k * rng_.normal();
  }
  const Eigen::Vector3d accel = state_.thrust_mps2 * body_z + Eigen::Vector3d(0, 0, -kGravityMps2) -
                                v.drag_per_s * state_.velocity_enu_mps + disturbance_mps2_;
  state_.accel_enu_mps2 = accel;
  state_.velocity_enu_mps += accel * dt_s;
  state_.pose.position += state_.velocity_enu_mps * dt_s;
}

ImuModel::ImuModel(const ImuSpec& spec, std::uint64_t seed)
    : spec_(spec), period_ns_(period_ns_from_hz(spec.rate_hz)), rng_(seed) {}

ImuSample ImuModel::sample(TimeNs stamp_ns, const Eigen::Vector3d& accel_enu_mps2,
                           const Eigen::Quaterniond& q_world_body, const Eigen::Vector3d& omega_flu_radps) {
  const double dt = ns_to_seconds(period_ns_);
  const double accel_sigma = spec_.accel_noise_density * std::sqrt(spec_.rate_hz);
  const double gyro_sigma = spec_.gyro_noise_density * std::sqrt(spec_.rate_hz);
  for (int i = 0; i < 3; ++i) {
    accel_bias_[i] += spec_.accel_bias_walk * std::sqrt(dt) * rng_.normal();
    gyro_bias_[i] += spec_.gyro_bias_walk * std::sqrt(dt) * rng_.normal();
  }
  ImuSample s;
  s.stamp_ns = stamp_ns;
  s.sensor_time_ns = static_cast<std::uint64_t>(stamp_ns);
  // Specific force: what an accelerometer measures, f = R^T (a - g) with g = (0, 0, -9.81).
  const Eigen::Vector3d f_world = accel_enu_mps2 + Eigen::Vector3d(0, 0, kGravityMps2);
  s.accel_flu_mps2 = q_world_body.conjugate() * f_world + accel_bias_;
  s.gyro_flu_radps = omega_flu_radps + gyro_bias_;
  for (int i = 0; i < 3; ++i) {
    s.accel_flu_mps2[i] += accel_sigma * rng_.normal();
    s.gyro_flu_radps[i] += gyro_sigma * rng_.normal();
  }
  s.orientation_enu_flu = q_world_body;
  s.has_orientation = true;
  return s;
}

void BatteryModel::step(double dt_s, double speed_mps) {
  power_w_ = spec_.hover_power_w + spec_.speed_power_w_per_mps2 * speed_mps * speed_mps;
  current_a_ = power_w_ / voltage_v();
  const double capacity_as = spec_.capacity_mah * 3.6;  // mAh -> A·s
  remaining_fraction_ = std::max(0.0, remaining_fraction_ - current_a_ * dt_s / capacity_as);
}

double BatteryModel::voltage_v() const { return spec_.cells * (3.5 + 0.7 * remaining_fraction_); }

double BatteryModel::hover_endurance_s() const {
  const double nominal_v = 3.7 * spec_.cells;
  return spec_.capacity_mah * 1e-3 * nominal_v * 3600.0 / spec_.hover_power_w;
}

}  // namespace ballast::sim
