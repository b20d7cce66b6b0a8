#include "mission/guidance/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace ballast::mission {
namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Rate-limited approach of `current` to `target` on the circle.
double approach_yaw(double current_rad, double target_rad, double max_step_rad) {
  const double error = wrap_angle_rad(target_rad - current_rad);
  return wrap_angle_rad(current_rad + std::clamp(error, -max_step_rad, max_step_rad));
}

}  // namespace

Status validate(const GuidanceConfig& c) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.nominal_speed_mps)) return Error{"guidance.nominal_speed_mps must be > 0"};
  if (!positive(c.max_accel_mps2)) return Error{"guidance.max_accel_mps2 must be > 0"};
  if (!std::isfinite(c.corner_sharpness) || c.corner_sharpness < 0.0) {
    return Error{"guidance.corner_sharpness must be >= 0"};
  }
  if (!std::isfinite(c.max_lateral_accel_mps2) || c.max_lateral_accel_mps2 < 0.0) {
    return Error{"guidance.max_lateral_accel_mps2 must be >= 0"};
  }
  if (!positive(c.max_yaw_rate_radps)) return Error{"guidance.max_yaw_rate_radps must be > 0"};
  if (!positive(c.max_lead_m)) return Error{"guidance.max_lead_m must be > 0"};
  if (!positive(c.arrival_tolerance_m)) return Error{"guidance.arrival_tolerance_m must be > 0"};
  if (!positive(c.yaw_tolerance_rad)) return Error{"guidance.yaw_tolerance_rad must be > 0"};
  if (c.max_waypoints < 2) return Error{"guidance.max_waypoints must be >= 2"};
  return {};
}

PathFollower::PathFollower(const GuidanceConfig& config) : config_(config) {
  // One more than the capacity: set_path prepends the vehicle's position.
  path_.resize(config_.max_waypoints + 1);
  s_at_.resize(config_.max_waypoints + 1);
  v_limit_.resize(config_.max_waypoints + 1);
}

double PathFollower::speed_limit_at(std::size_t i) const {
  const Waypoint& w = path_[i];
  if (i == 0) return 0.0;  // starts from rest (the reference accelerates)
  if (i + 1 >= count_ || w.stop) return 0.0;
  double limit =
      w.max_speed_mps > 0.0 ? std::min(w.max_speed_mps, config_.nominal_speed_mps) : config_.nominal_speed_mps;
  const double next_limit = path_[i + 1].max_speed_mps;
  if (next_limit > 0.0) limit = std::min(limit, next_limit);
  // Corner with turn angle θ between the incoming and outgoing segments: v = v_limit · max(0, cos θ)^k.
  // k = 4 gives 78 % at 20°, 25 % at 45° and a full stop at 90° or more: the position controller's
  // integrator (drag compensation) carries the vehicle past a corner taken fast, and in a tank the next
  // obstacle is often a few decimetres away.
  const Eigen::Vector3d in = w.position_enu_m - path_[i - 1].position_enu_m;
  const Eigen::Vector3d out = path_[i + 1].position_enu_m - w.position_enu_m;
  if (in.norm() > 1e-6 && out.norm() > 1e-6) {
    const double cos_turn_signed = std::clamp(in.normalized().dot(out.normalized()), -1.0, 1.0);
    const double cos_turn = std::max(0.0, cos_turn_signed);
    limit *= std::pow(cos_turn, config_.corner_sharpness);
    const double half_turn = 0.5 * std::acos(cos_turn_signed);
    if (config_.max_lateral_accel_mps2 > 0.0 && half_turn > 1e-6) {
      const double radius_m = 0.5 * std::min(in.norm(), out.norm()) / std::tan(std::min(half_turn, 1.5));
      limit = std::min(limit, std::sqrt(config_.max_lateral_accel_mps2 * radius_m));
    }
  }
  return limit;
}

Status PathFollower::set_path(std::span<const Waypoint> path, const Pose& vehicle_pose_enu) {
  if (path.size() > config_.max_waypoints) {
    return Error{"guidance: path of " + std::to_string(path.size()) + " waypoints exceeds max_waypoints " +
                 std::to_string(config_.max_waypoints)};
  }
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (!finite(path[i].position_enu_m) || !std::isfinite(path[i].yaw_rad) || !std::isfinite(path[i].max_speed_mps) ||
        !std::isfinite(path[i].dwell_s)) {
      return Error{"guidance: waypoint " + std::to_string(i) + " is not finite"};
    }
  }
  if (path.empty()) {
    hold(vehicle_pose_enu.position, vehicle_pose_enu.yaw_rad());
    return {};
  }
  // The reference starts at the vehicle, so the first leg is flown like the others.
  path_[0] = Waypoint{vehicle_pose_enu.position, vehicle_pose_enu.yaw_rad(), YawMode::kAlongPath, 0.0, false, 0.0};
  std::copy(path.begin(), path.end(), path_.begin() + 1);
  count_ = path.size() + 1;
  s_at_[0] = 0.0;
  for (std::size_t i = 1; i < count_; ++i) {
    s_at_[i] = s_at_[i - 1] + (path_[i].position_enu_m - path_[i - 1].position_enu_m).norm();
  }
  for (std::size_t i = 0; i < count_; ++i) v_limit_[i] = speed_limit_at(i);
  // Backward pass: every limit reachable by braking at max_accel from the next one.
  for (std::size_t i = count_ - 1; i-- > 0;) {
    const double d = s_at_[i + 1] - s_at_[i];
    v_limit_[i] =
        std::min(v_limit_[i], std::sqrt(v_limit_[i + 1] * v_limit_[i + 1] + 2.0 * config_.max_accel_mps2 * d));
  }
  v_limit_[0] = 0.0;
  segment_ = 0;
  s_m_ = 0.0;
  v_mps_ = 0.0;
  yaw_rad_ = vehicle_pose_enu.yaw_rad();
  at_stop_ = false;
  dwell_until_ns_ = -1;
  finished_ = false;
  return {};
}

void PathFollower::hold(const Eigen::Vector3d& position_enu_m, double yaw_rad) {
  path_[0] = Waypoint{position_enu_m, yaw_rad, YawMode::kFixed, 0.0, true, 0.0};
  count_ = 1;
  s_at_[0] = 0.0;
  v_limit_[0] = 0.0;
  segment_ = 0;
  s_m_ = 0.0;
  v_mps_ = 0.0;
  yaw_rad_ = yaw_rad;
  finished_ = true;
}

Eigen::Vector3d PathFollower::point_at(double s_m) const {
  if (count_ == 1) return path_[0].position_enu_m;
  std::size_t i = segment_;
  while (i + 2 < count_ && s_at_[i + 1] <= s_m) ++i;
  const double length = s_at_[i + 1] - s_at_[i];
  const double t = length > 1e-9 ? std::clamp((s_m - s_at_[i]) / length, 0.0, 1.0) : 1.0;
  return path_[i].position_enu_m + t * (path_[i + 1].position_enu_m - path_[i].position_enu_m);
}

GuidanceSetpoint PathFollower::update(TimeNs now_ns, const Pose& vehicle_pose_enu) {
  const double dt_s = last_ns_ < 0 ? 0.0 : std::max(0.0, ns_to_seconds(now_ns - last_ns_));
  last_ns_ = now_ns;
  GuidanceSetpoint sp;
  if (count_ == 0) {
    hold(vehicle_pose_enu.position, vehicle_pose_enu.yaw_rad());
  }
  if (count_ == 1) {
    sp.position_enu_m = path_[0].position_enu_m;
    yaw_rad_ = approach_yaw(yaw_rad_, path_[0].yaw_rad, config_.max_yaw_rate_radps * dt_s);
    sp.yaw_rad = yaw_rad_;
    tracking_error_m_ = (vehicle_pose_enu.position - sp.position_enu_m).norm();
    return sp;
  }

  const std::size_t next = segment_ + 1;
  const Waypoint& target = path_[next];
  const Eigen::Vector3d reference = point_at(s_m_);
  tracking_error_m_ = (vehicle_pose_enu.position - reference).norm();

  if (at_stop_) {
    // At a stop (or the end): hold, turn to the yaw, dwell, then go on.
    const double yaw_goal = target.yaw_mode == YawMode::kFixed ? target.yaw_rad : yaw_rad_;
    yaw_rad_ = approach_yaw(yaw_rad_, yaw_goal, config_.max_yaw_rate_radps * dt_s);
    const bool position_ok = (vehicle_pose_enu.position - target.position_enu_m).norm() <= config_.arrival_tolerance_m;
    const bool yaw_ok = std::abs(wrap_angle_rad(vehicle_pose_enu.yaw_rad() - yaw_goal)) <= config_.yaw_tolerance_rad;
    if (position_ok && yaw_ok) {
      if (dwell_until_ns_ < 0) dwell_until_ns_ = now_ns + seconds_to_ns(target.dwell_s);
      if (now_ns >= dwell_until_ns_) {
        at_stop_ = false;
        dwell_until_ns_ = -1;
        if (next + 1 >= count_) {
          finished_ = true;
        } else {
          segment_ = next;
        }
      }
    }
    sp.position_enu_m = target.position_enu_m;
    sp.yaw_rad = yaw_rad_;
    return sp;
  }

  // Advance the reference: accelerate towards the limit, brake for the next limit, wait for the vehicle.
  const double s_next = s_at_[next];
  const double brake_limit =
      std::sqrt(v_limit_[next] * v_limit_[next] + 2.0 * config_.max_accel_mps2 * std::max(0.0, s_next - s_m_));
  double segment_limit = config_.nominal_speed_mps;
  if (target.max_speed_mps > 0.0) segment_limit = std::min(segment_limit, target.max_speed_mps);
  double v = std::min({v_mps_ + config_.max_accel_mps2 * dt_s, segment_limit, brake_limit});
  if (tracking_error_m_ > config_.max_lead_m) v = 0.0;  // wait for the vehicle
  const double accel_mps2 =
      dt_s > 0.0 ? std::clamp((v - v_mps_) / dt_s, -config_.max_accel_mps2, config_.max_accel_mps2) : 0.0;
  v_mps_ = v;
  s_m_ = std::min(s_m_ + v * dt_s, s_next);

  const Eigen::Vector3d direction = path_[next].position_enu_m - path_[segment_].position_enu_m;
  const double length = direction.norm();
  const Eigen::Vector3d tangent = length > 1e-9 ? Eigen::Vector3d(direction / length) : Eigen::Vector3d::Zero();

  // Yaw: along the horizontal direction of travel, or towards the waypoint's fixed yaw.
  double yaw_goal = yaw_rad_;
  if (target.yaw_mode == YawMode::kFixed) {
    yaw_goal = target.yaw_rad;
  } else if (std::hypot(tangent.x(), tangent.y()) > 0.3) {
    yaw_goal = std::atan2(tangent.y(), tangent.x());
  }
  yaw_rad_ = approach_yaw(yaw_rad_, yaw_goal, config_.max_yaw_rate_radps * dt_s);

  if (s_m_ >= s_next - 1e-9) {
    const bool must_stop = target.stop || next + 1 >= count_ || v_limit_[next] <= 0.0;
    if (must_stop) {
      at_stop_ = true;
    } else {
      segment_ = next;  // fly through
    }
  }

  sp.position_enu_m = point_at(s_m_);
  sp.velocity_enu_mps = tangent * v;
  sp.acceleration_enu_mps2 = tangent * accel_mps2;
  sp.yaw_rad = yaw_rad_;
  return sp;
}

}  // namespace ballast::mission
