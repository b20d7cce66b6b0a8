#include "fc/deskew.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ballast::fc {
namespace {

// exp of a rotation vector (rad): the quaternion of a turn by |v| about v/|v|.
Eigen::Quaterniond exp_rotation(const Eigen::Vector3d& v) {
  const double angle = v.norm();
  if (angle < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, v / angle));
}

}  // namespace

void MotionHistory::push_odometry(const OdometrySample& sample) noexcept {
  if (odometry_count_ > 0 && sample.stamp_ns <= odometry(odometry_count_ - 1).stamp_ns) {
    ++dropped_;
    return;
  }
  odometry_[odometry_head_] = sample;
  odometry_head_ = (odometry_head_ + 1) % kOdometryCapacity;
  odometry_count_ = std::min(odometry_count_ + 1, kOdometryCapacity);
}

void MotionHistory::push_gyro(const GyroSample& sample) noexcept {
  if (gyro_count_ > 0 && sample.stamp_ns <= gyro(gyro_count_ - 1).stamp_ns) {
    ++dropped_;
    return;
  }
  gyro_[gyro_head_] = sample;
  gyro_head_ = (gyro_head_ + 1) % kGyroCapacity;
  gyro_count_ = std::min(gyro_count_ + 1, kGyroCapacity);
}

Pose MotionHistory::odometry_pose_at(TimeNs t_ns) const noexcept {
  if (t_ns <= odometry(0).stamp_ns) return odometry(0).pose();
  if (t_ns >= odometry(odometry_count_ - 1).stamp_ns) return odometry(odometry_count_ - 1).pose();
  // Binary search for the first sample after t.
  std::size_t lo = 0;
  std::size_t hi = odometry_count_ - 1;  // odometry(lo) <= t < odometry(hi)
  while (hi - lo > 1) {
    const std::size_t mid = lo + (hi - lo) / 2;
    if (odometry(mid).stamp_ns <= t_ns) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  const OdometrySample& a = odometry(lo);
  const OdometrySample& b = odometry(hi);
  const double u = static_cast<double>(t_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  const Pose pa = a.pose();
  const Pose pb = b.pose();
  return {pa.position + u * (pb.position - pa.position), pa.orientation.slerp(u, pb.orientation).normalized()};
}

bool MotionHistory::gyro_covers(TimeNs begin_ns, TimeNs end_ns, TimeNs max_gap_ns) const noexcept {
  return gyro_count_ >= 2 && gyro(0).stamp_ns <= begin_ns && gyro(gyro_count_ - 1).stamp_ns >= end_ns - max_gap_ns;
}

Eigen::Quaterniond MotionHistory::gyro_rotation(TimeNs from_ns, TimeNs to_ns) const noexcept {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  if (gyro_count_ == 0 || to_ns <= from_ns) return q;
  // The piece holding `to`: the last sample at or before it.
  std::size_t k = gyro_count_ - 1;
  while (k > 0 && gyro(k).stamp_ns > to_ns) --k;
  TimeNs t = to_ns;
  // Walk back piece by piece: q(t − dt) = q(t) · exp(−ω dt), ω in the body frame.
  for (;;) {
    const GyroSample& g = gyro(k);
    const TimeNs piece_start = std::max(g.stamp_ns, from_ns);
    if (t > piece_start) {
      const double dt_s = 1e-9 * static_cast<double>(t - piece_start);
      const Eigen::Vector3d w(g.rate_flu_radps[0], g.rate_flu_radps[1], g.rate_flu_radps[2]);
      q = q * exp_rotation(-w * dt_s);
      t = piece_start;
    }
    if (t <= from_ns || k == 0) break;
    --k;
  }
  return q.normalized();
}

DeskewResult deskew_scan(const LidarScan& scan, TimeNs arrival_ns, const MotionHistory& history,
                         const Pose& body_to_lidar, std::span<Eigen::Vector3f> out_sensor_end) noexcept {
  DeskewResult result;
  if (!history.has_odometry() || out_sensor_end.size() < scan.size()) return result;
  // Sensor time of the first and last valid columns.
  TimeNs first_sensor_ns = std::numeric_limits<TimeNs>::max();
  TimeNs last_sensor_ns = std::numeric_limits<TimeNs>::min();
  for (std::size_t c = 0; c < scan.columns; ++c) {
    if (scan.column_valid[c] == 0) continue;
    first_sensor_ns = std::min(first_sensor_ns, scan.column_stamp_ns[c]);
    last_sensor_ns = std::max(last_sensor_ns, scan.column_stamp_ns[c]);
  }
  if (first_sensor_ns > last_sensor_ns) {  // no valid column: nothing to move
    first_sensor_ns = last_sensor_ns = 0;
  }
  const auto host_time = [&](TimeNs sensor_ns) { return arrival_ns - (last_sensor_ns - sensor_ns); };
  const TimeNs end_ns = arrival_ns;
  const TimeNs begin_ns = host_time(first_sensor_ns);
  // An IMU sample at least every 20 ms near the end (the slowest VN-100 output this program configures
  // is 800/16 = 50 Hz).
  result.used_gyro = history.gyro_covers(begin_ns, end_ns, 20 * kNsPerMs);
  const Pose body_end = history.odometry_pose_at(end_ns);
  const Pose sensor_end = body_end.compose(body_to_lidar);
  const Pose end_inverse = sensor_end.inverse();

  for (std::size_t c = 0; c < scan.columns; ++c) {
    Eigen::Matrix3f r = Eigen::Matrix3f::Identity();
    Eigen::Vector3f t = Eigen::Vector3f::Zero();
    if (scan.column_valid[c] != 0) {
      const TimeNs tc = host_time(scan.column_stamp_ns[c]);
      Pose body_c = history.odometry_pose_at(tc);
      if (result.used_gyro)
        body_c.orientation = (body_end.orientation * history.gyro_rotation(tc, end_ns)).normalized();
      const Pose relative = end_inverse.compose(body_c.compose(body_to_lidar));
      r = relative.orientation.toRotationMatrix().cast<float>();
      t = relative.position.cast<float>();
    }
    for (std::size_t ring = 0; ring < scan.rings; ++ring) {
      const std::size_t i = scan.index(ring, c);
      const Eigen::Vector3f& p = scan.points_sensor[i];
      out_sensor_end[i] = p.allFinite() ? Eigen::Vector3f(r * p + t) : p;
    }
  }
  result.ok = true;
  result.end_ns = end_ns;
  result.sensor_end_world = sensor_end;
  return result;
}

}  // namespace ballast::fc
