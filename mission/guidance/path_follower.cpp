#include "mission/guidance/path_follower.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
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
  if (!std::isfinite(c.corner_blend_m) || c.corner_blend_m < 0.0) return Error{"guidance.corner_blend_m must be >= 0"};
  if (!positive(c.corner_blend_tolerance_m)) return Error{"guidance.corner_blend_tolerance_m must be > 0"};
  if (!positive(c.max_yaw_rate_radps)) return Error{"guidance.max_yaw_rate_radps must be > 0"};
  if (!positive(c.max_lead_m)) return Error{"guidance.max_lead_m must be > 0"};
  if (!std::isfinite(c.max_lag_m) || c.max_lag_m < 0.0) return Error{"guidance.max_lag_m must be >= 0"};
  if (!std::isfinite(c.cross_track_gain_per_s) || c.cross_track_gain_per_s < 0.0) {
    return Error{"guidance.cross_track_gain_per_s must be >= 0"};
  }
  if (!std::isfinite(c.stop_accel_mps2) || c.stop_accel_mps2 < 0.0) {
    return Error{"guidance.stop_accel_mps2 must be >= 0"};
  }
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
  blend_m_.resize(config_.max_waypoints + 1);
  to_stop_m_.resize(config_.max_waypoints + 1);
}

namespace {

// Turn geometry at an interior waypoint: unit directions in and out and the turn angle (false on a null segment).
bool corner_geometry(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                     Eigen::Vector3d& t_in, Eigen::Vector3d& t_out, double& turn_rad) {
  const Eigen::Vector3d in = at - before;
  const Eigen::Vector3d out = after - at;
  if (in.norm() <= 1e-6 || out.norm() <= 1e-6) return false;
  t_in = in.normalized();
  t_out = out.normalized();
  turn_rad = std::acos(std::clamp(t_in.dot(t_out), -1.0, 1.0));
  return true;
}

// A blended corner of turn θ and half-width b: the arc's radius b / tan(θ/2) and its length per unit of the
// polyline it replaces (2b), θ / (2 tan(θ/2)) ≤ 1.
double arc_radius_m(double half_width_m, double turn_rad) { return half_width_m / std::tan(0.5 * turn_rad); }
double arc_speed_scale(double turn_rad) { return 0.5 * turn_rad / std::tan(0.5 * turn_rad); }

// Below this reference speed a corner is not worth its arc (2b of path crawled): it stays a polyline corner.
constexpr double kMinArcSpeedMps = 0.1;

}  // namespace

namespace {

// corner_blend_half_width with the segments' lengths given (PathFollower has them as differences of its arc lengths).
double blend_half_width_of(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                           double length_in_m, double length_out_m, double blend_m, double tolerance_m) {
  Eigen::Vector3d t_in;
  Eigen::Vector3d t_out;
  double turn_rad = 0.0;
  if (!(blend_m > 0.0) || !(tolerance_m > 0.0) || !corner_geometry(before, at, after, t_in, t_out, turn_rad)) {
    return 0.0;
  }
  // Straight on (nothing to blend) or nearly a reversal (the arc's centre runs away; the profile stops there).
  if (turn_rad < 1e-3 || turn_rad > 170.0 * std::numbers::pi / 180.0) return 0.0;
  // The arc's middle lies R (1/cos(θ/2) − 1) = b tan(θ/4) inside the corner point.
  const double within_tolerance = tolerance_m / std::tan(0.25 * turn_rad);
  return std::min({blend_m, 0.5 * length_in_m, 0.5 * length_out_m, within_tolerance});
}

}  // namespace

double corner_blend_half_width(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                               double blend_m, double tolerance_m) {
  return blend_half_width_of(before, at, after, (at - before).norm(), (after - at).norm(), blend_m, tolerance_m);
}

CornerArc corner_arc(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                     double half_width_m) {
  CornerArc arc;
  Eigen::Vector3d t_out;
  corner_geometry(before, at, after, arc.t_in, t_out, arc.turn_rad);
  arc.radius_m = arc_radius_m(half_width_m, arc.turn_rad);
  arc.normal = (t_out - std::cos(arc.turn_rad) * arc.t_in).normalized();
  arc.centre = at - half_width_m * arc.t_in + arc.radius_m * arc.normal;
  return arc;
}

Eigen::Vector3d CornerArc::point(double u) const {
  const double phi = std::clamp(u, 0.0, 1.0) * turn_rad;
  return centre - radius_m * (std::cos(phi) * normal - std::sin(phi) * t_in);
}

double PathFollower::blend_half_width(std::size_t i) const {
  if (!(config_.max_lateral_accel_mps2 > 0.0) || i == 0 || i + 1 >= count_ || path_[i].stop) return 0.0;
  const double tolerance_m =
      path_[i].blend_tolerance_m > 0.0 ? path_[i].blend_tolerance_m : config_.corner_blend_tolerance_m;
  return blend_half_width_of(path_[i - 1].position_enu_m, path_[i].position_enu_m, path_[i + 1].position_enu_m,
                             s_at_[i] - s_at_[i - 1], s_at_[i + 1] - s_at_[i], config_.corner_blend_m, tolerance_m);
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
  if (blend_m_[i] > 0.0) {
    // Flown on the arc: the reference's velocity turns smoothly and its centripetal acceleration is fed forward,
    // so the polyline's cos^k rule does not apply — only v² / R ≤ a. Every limit is the reference's speed in
    // space, on the arc as on the segments (the path parameter runs 1/k faster on the arc, k the arc's length per
    // unit of it): braked to v before the arc, the reference keeps v on it, with no jump in the velocity fed
    // forward. (Braking to v/k and moving k·v on the arc left a step down at the arc's start — 82 % of the speed
    // for a 166° turn — that the vehicle overshot.)
    const double turn_rad = std::acos(std::clamp(in.normalized().dot(out.normalized()), -1.0, 1.0));
    const double in_space = std::sqrt(config_.max_lateral_accel_mps2 * arc_radius_m(blend_m_[i], turn_rad));
    return std::min(limit, config_.arc_speed_in_space ? in_space : in_space / arc_speed_scale(turn_rad));
  }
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
        !std::isfinite(path[i].dwell_s) || !std::isfinite(path[i].blend_tolerance_m)) {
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
  for (std::size_t i = 0; i < count_; ++i) blend_m_[i] = blend_half_width(i);
  for (std::size_t i = 0; i < count_; ++i) {
    v_limit_[i] = speed_limit_at(i);
    if (blend_m_[i] > 0.0 && v_limit_[i] < kMinArcSpeedMps) {
      // An arc this slow would be crawled (a near-reversal inside the tolerance): the corner stays sharp.
      blend_m_[i] = 0.0;
      v_limit_[i] = speed_limit_at(i);
    }
  }
  // Backward pass: every limit reachable by braking at max_accel from the next one. A corner's limit holds on its
  // whole arc, so the braking distance runs from the end of one arc to the start of the next.
  for (std::size_t i = count_ - 1; i-- > 0;) {
    const double d = std::max(0.0, s_at_[i + 1] - s_at_[i] - blend_m_[i] - blend_m_[i + 1]);
    v_limit_[i] =
        std::min(v_limit_[i], std::sqrt(v_limit_[i + 1] * v_limit_[i + 1] + 2.0 * config_.max_accel_mps2 * d));
  }
  // Braking into a stop at stop_accel_mps2 where that is gentler: each limit no more than that braking allows over
  // the path left to the next stop.
  to_stop_m_[count_ - 1] = 0.0;
  for (std::size_t i = count_ - 1; i-- > 0;) {
    to_stop_m_[i] = v_limit_[i] <= 0.0 ? 0.0 : to_stop_m_[i + 1] + (s_at_[i + 1] - s_at_[i]);
    if (gentle_stops()) v_limit_[i] = std::min(v_limit_[i], std::sqrt(2.0 * config_.stop_accel_mps2 * to_stop_m_[i]));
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

Status PathFollower::set_config(const GuidanceConfig& config) {
  if (Status s = validate(config); !s.ok()) return s;
  if (config.max_waypoints != config_.max_waypoints) {
    return Error{"guidance: set_config cannot change max_waypoints (" + std::to_string(config_.max_waypoints) + " -> " +
                 std::to_string(config.max_waypoints) + ")"};
  }
  config_ = config;
  return {};
}

void PathFollower::hold(const Eigen::Vector3d& position_enu_m, double yaw_rad) {
  path_[0] = Waypoint{position_enu_m, yaw_rad, YawMode::kFixed, 0.0, true, 0.0};
  count_ = 1;
  s_at_[0] = 0.0;
  v_limit_[0] = 0.0;
  blend_m_[0] = 0.0;
  segment_ = 0;
  s_m_ = 0.0;
  v_mps_ = 0.0;
  yaw_rad_ = yaw_rad;
  finished_ = true;
}

double PathFollower::reference_time_s(std::span<const Waypoint> path, TimeNs tick_ns, TimeNs limit_ns) {
  if (path.empty()) return 0.0;
  if (!(tick_ns > 0)) return std::numeric_limits<double>::quiet_NaN();
  Pose at = Pose::from_position_yaw(path.front().position_enu_m, path.front().yaw_rad);
  if (!set_path(path, at).ok()) return std::numeric_limits<double>::quiet_NaN();
  last_ns_ = -1;
  TimeNs t_ns = 0;
  while (!finished_ && t_ns < limit_ns) {
    const GuidanceSetpoint sp = update(t_ns, at);
    at = Pose::from_position_yaw(sp.position_enu_m, sp.yaw_rad);
    t_ns += tick_ns;
  }
  hold(at.position, at.yaw_rad());
  last_ns_ = -1;
  return ns_to_seconds(std::min(t_ns, limit_ns));
}

Eigen::Vector3d PathFollower::point_at(double s_m) const {
  if (count_ == 1) return path_[0].position_enu_m;
  std::size_t i = segment_;
  while (i + 2 < count_ && s_at_[i + 1] <= s_m) ++i;
  const double length = s_at_[i + 1] - s_at_[i];
  const double t = length > 1e-9 ? std::clamp((s_m - s_at_[i]) / length, 0.0, 1.0) : 1.0;
  return path_[i].position_enu_m + t * (path_[i + 1].position_enu_m - path_[i].position_enu_m);
}

PathFollower::Reference PathFollower::reference_at(double s_m) const {
  Reference r;
  r.position = point_at(s_m);
  if (count_ < 2) return r;
  const std::size_t i = segment_;
  const Eigen::Vector3d direction = path_[i + 1].position_enu_m - path_[i].position_enu_m;
  if (direction.norm() > 1e-9) r.tangent = direction.normalized();
  // On a corner's arc? The incoming half of the next waypoint's, or the outgoing half of this one's.
  std::size_t corner = 0;
  double u = 0.0;  // 0 at the arc's start, ½ at the corner's middle, 1 at its end
  if (blend_m_[i + 1] > 0.0 && s_m >= s_at_[i + 1] - blend_m_[i + 1]) {
    corner = i + 1;
    u = 0.5 * (s_m - (s_at_[i + 1] - blend_m_[i + 1])) / blend_m_[i + 1];
  } else if (blend_m_[i] > 0.0 && s_m <= s_at_[i] + blend_m_[i]) {
    corner = i;
    u = 0.5 + 0.5 * (s_m - s_at_[i]) / blend_m_[i];
  } else {
    return r;
  }
  // blend_m_ > 0 only where the corner's geometry is sound.
  const CornerArc arc = corner_arc(path_[corner - 1].position_enu_m, path_[corner].position_enu_m,
                                   path_[corner + 1].position_enu_m, blend_m_[corner]);
  const double phi = std::clamp(u, 0.0, 1.0) * arc.turn_rad;
  const Eigen::Vector3d inward = std::cos(phi) * arc.normal - std::sin(phi) * arc.t_in;
  r.position = arc.point(u);
  r.tangent = std::sin(phi) * arc.normal + std::cos(phi) * arc.t_in;
  r.curvature = inward / arc.radius_m;
  r.speed_scale = arc_speed_scale(arc.turn_rad);
  r.corner = corner;
  return r;
}

GuidanceSetpoint PathFollower::update(TimeNs now_ns, const Pose& vehicle_pose_enu) {
  const double dt_s = last_ns_ < 0 ? 0.0 : std::max(0.0, ns_to_seconds(now_ns - last_ns_));
  last_ns_ = now_ns;
  GuidanceSetpoint sp;
  if (count_ == 0) {
    hold(vehicle_pose_enu.position, vehicle_pose_enu.yaw_rad());
  }
  const double yaw_before_rad = yaw_rad_;
  // The yaw setpoint's rate this step, fed forward (the autopilot's yaw loop otherwise lags a turning setpoint).
  const auto yaw_rate = [&]() { return dt_s > 0.0 ? wrap_angle_rad(yaw_rad_ - yaw_before_rad) / dt_s : 0.0; };
  if (count_ == 1) {
    sp.position_enu_m = path_[0].position_enu_m;
    yaw_rad_ = approach_yaw(yaw_rad_, path_[0].yaw_rad, config_.max_yaw_rate_radps * dt_s);
    sp.yaw_rad = yaw_rad_;
    sp.yaw_rate_radps = yaw_rate();
    tracking_error_m_ = (vehicle_pose_enu.position - sp.position_enu_m).norm();
    cross_track_error_m_ = 0.0;
    return sp;
  }

  const std::size_t next = segment_ + 1;
  const Waypoint& target = path_[next];
  const Reference here = reference_at(s_m_);
  const Eigen::Vector3d offset = here.position - vehicle_pose_enu.position;  // from the vehicle to its reference
  const double lag_m = offset.dot(here.tangent);
  tracking_error_m_ = offset.norm();
  cross_track_error_m_ = (offset - lag_m * here.tangent).norm();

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
    sp.yaw_rate_radps = yaw_rate();
    return sp;
  }

  // Advance the reference: accelerate towards the limit, brake for the next limit, wait for the vehicle.
  // A corner's arc is flown at the corner's limit: braking ends where the next arc begins.
  const double s_next = s_at_[next];
  // Into an arc: braked on the distance left at the end of this step (at the last speed), so that the step which
  // reaches the arc does not carry more than the arc's speed into it. (Not into a stop: there it would creep.)
  const double brake_from_m = s_m_ + (config_.arc_speed_in_space && blend_m_[next] > 0.0 ? v_mps_ * dt_s : 0.0);
  const double brake_limit =
      std::sqrt(v_limit_[next] * v_limit_[next] +
                2.0 * config_.max_accel_mps2 * std::max(0.0, s_next - blend_m_[next] - brake_from_m));
  double segment_limit = config_.nominal_speed_mps;
  if (target.max_speed_mps > 0.0) segment_limit = std::min(segment_limit, target.max_speed_mps);
  if (blend_m_[segment_] > 0.0 && s_m_ < s_at_[segment_] + blend_m_[segment_]) {
    segment_limit = std::min(segment_limit, v_limit_[segment_]);
  }
  double v = std::min({v_mps_ + config_.max_accel_mps2 * dt_s, segment_limit, brake_limit});
  if (gentle_stops()) {
    const double to_stop_m = std::max(0.0, s_next + to_stop_m_[next] - s_m_);
    v = std::min(v, std::sqrt(2.0 * config_.stop_accel_mps2 * to_stop_m));
  }
  if (tracking_error_m_ > config_.max_lead_m) v = 0.0;  // wait for the vehicle
  const double accel_mps2 =
      dt_s > 0.0 ? std::clamp((v - v_mps_) / dt_s, -config_.max_accel_mps2, config_.max_accel_mps2) : 0.0;
  v_mps_ = v;
  // v is the speed in space; on an arc the path parameter moves 1/k as fast (arc_speed_in_space; else v is the
  // path parameter's rate and the reference moves k·v in space on an arc).
  const double space_per_s = config_.arc_speed_in_space ? here.speed_scale : 1.0;
  double advance_m = v * dt_s / space_per_s;
  if (config_.max_lag_m > 0.0) {  // path following: no further than max_lag_m ahead of the vehicle
    advance_m = std::clamp((config_.max_lag_m - lag_m) / here.speed_scale, 0.0, advance_m);
  }
  s_m_ = std::min(s_m_ + advance_m, s_next);

  const Reference ref = reference_at(s_m_);
  const Eigen::Vector3d& tangent = ref.tangent;
  if (config_.arc_speed_in_space && ref.corner > 0 && v > v_limit_[ref.corner]) {
    v = v_limit_[ref.corner];  // the step that entered an arc braked on where it estimated to end, not where it did
    v_mps_ = v;
  }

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

  // On an arc the acceleration adds the centripetal v²/R. (`ref` is taken before the step onto the next segment:
  // at the corner point both give the same arc point.)
  const double k = config_.arc_speed_in_space ? 1.0 : ref.speed_scale;
  const double speed = k * v;
  sp.position_enu_m = ref.position;
  sp.velocity_enu_mps = ref.tangent * speed;
  if (config_.cross_track_gain_per_s > 0.0) {
    Eigen::Vector3d across = ref.position - vehicle_pose_enu.position;
    across -= ref.tangent * ref.tangent.dot(across);
    sp.velocity_enu_mps += config_.cross_track_gain_per_s * across;
  }
  sp.acceleration_enu_mps2 = ref.tangent * (k * accel_mps2) + ref.curvature * (speed * speed);
  sp.yaw_rad = yaw_rad_;
  sp.yaw_rate_radps = yaw_rate();
  return sp;
}

}  // namespace ballast::mission
