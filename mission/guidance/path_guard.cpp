#include "mission/guidance/path_guard.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace ballast::mission {

Status validate(const PathGuardConfig& c) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!c.body_half_m.allFinite() || c.body_half_m.minCoeff() <= 0.0) {
    return Error{"path_guard.body_half_m must be > 0 on every axis"};
  }
  if (!std::isfinite(c.allowance_m) || c.allowance_m < 0.0 || c.allowance_m >= c.body_half_m.minCoeff()) {
    return Error{"path_guard.allowance_m must be >= 0 and < the body's smallest half extent, got " +
                 std::to_string(c.allowance_m)};
  }
  if (c.min_points < 1) return Error{"path_guard.min_points must be >= 1"};
  if (!positive(c.latency_s)) return Error{"path_guard.latency_s must be > 0"};
  if (!positive(c.brake_accel_mps2)) return Error{"path_guard.brake_accel_mps2 must be > 0"};
  if (!std::isfinite(c.min_lookahead_m) || c.min_lookahead_m < 0.0) {
    return Error{"path_guard.min_lookahead_m must be >= 0"};
  }
  if (!positive(c.sample_step_m)) return Error{"path_guard.sample_step_m must be > 0"};
  return {};
}

double path_guard_lookahead_m(const PathGuardConfig& c, double speed_mps) {
  const double v = std::isfinite(speed_mps) ? std::max(0.0, speed_mps) : 0.0;
  return std::max(c.min_lookahead_m, c.latency_s * v + v * v / (2.0 * c.brake_accel_mps2));
}

PathGuardVerdict check_path_ahead(const PathGuardConfig& c, std::span<const Waypoint> path, double progress_m,
                                  double speed_mps, double yaw_rad, std::span<const Eigen::Vector3f> points_sensor,
                                  const Pose& world_from_sensor) {
  PathGuardVerdict verdict;
  if (path.empty()) return verdict;
  verdict.lookahead_m = path_guard_lookahead_m(c, speed_mps);
  const double s_begin = std::max(0.0, progress_m);
  const double s_end = s_begin + verdict.lookahead_m;

  // The body positions of the sweep: the path's polyline from s_begin to s_end every sample_step_m (its corner
  // arcs lie inside the polyline's corners, a few centimetres, within the allowance's scale), with the segment
  // ends on the way. Bounded: at most a few dozen.
  constexpr std::size_t kMaxSamples = 64;
  Eigen::Vector3d samples[kMaxSamples];
  double sample_s[kMaxSamples];
  std::size_t n = 0;
  double s_at = 0.0;
  for (std::size_t i = 0; i + 1 < path.size() && n < kMaxSamples; ++i) {
    const Eigen::Vector3d& a = path[i].position_enu_m;
    const Eigen::Vector3d& b = path[i + 1].position_enu_m;
    const double len = (b - a).norm();
    const double s0 = s_at;
    s_at += len;
    if (s_at < s_begin) continue;
    if (s0 > s_end) break;
    const double from = std::max(s_begin, s0);
    const double to = std::min(s_end, s_at);
    for (double s = from;; s += c.sample_step_m) {
      const double sc = std::min(s, to);
      const double u = len > 0.0 ? (sc - s0) / len : 0.0;
      if (n < kMaxSamples) {
        samples[n] = a + u * (b - a);
        sample_s[n] = sc;
        ++n;
      }
      if (sc >= to || n >= kMaxSamples) break;
    }
  }
  if (n == 0) {  // at (or past) the end of the path: the body where it comes to rest
    samples[0] = path.back().position_enu_m;
    sample_s[0] = s_begin;
    n = 1;
  }
  // A sphere around the sweep for the quick rejection of the scan's far returns.
  Eigen::Vector3d lo = samples[0];
  Eigen::Vector3d hi = samples[0];
  for (std::size_t k = 1; k < n; ++k) {
    lo = lo.cwiseMin(samples[k]);
    hi = hi.cwiseMax(samples[k]);
  }
  const Eigen::Vector3d inner = c.body_half_m - Eigen::Vector3d::Constant(c.allowance_m);
  const Eigen::Vector3d middle = 0.5 * (lo + hi);
  const double reach = 0.5 * (hi - lo).norm() + c.body_half_m.norm();
  const double reach2 = reach * reach;
  const double cy = std::cos(yaw_rad);
  const double sy = std::sin(yaw_rad);
  const Eigen::Matrix3d r = world_from_sensor.orientation.toRotationMatrix();
  const Eigen::Vector3d t = world_from_sensor.position;
  for (const Eigen::Vector3f& ps : points_sensor) {
    if (!ps.allFinite()) continue;
    const Eigen::Vector3d p = r * ps.cast<double>() + t;
    if ((p - middle).squaredNorm() > reach2) continue;
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d d = p - samples[k];
      // Into the body frame (yaw only: the body flies level).
      const double bx = cy * d.x() + sy * d.y();
      const double by = -sy * d.x() + cy * d.y();
      if (std::abs(bx) < inner.x() && std::abs(by) < inner.y() && std::abs(d.z()) < inner.z()) {
        if (verdict.points == 0 || sample_s[k] - s_begin < verdict.ahead_m) {
          verdict.ahead_m = sample_s[k] - s_begin;
          verdict.point_m = p;
          verdict.body_m = samples[k];
        }
        ++verdict.points;
        break;
      }
    }
  }
  verdict.blocked = verdict.points >= c.min_points;
  return verdict;
}

}  // namespace ballast::mission
