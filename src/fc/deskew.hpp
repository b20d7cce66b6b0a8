#pragma once
// Motion compensation of a LiDAR sweep. An OS0 sweep lasts 50–100 ms; at 1 m/s and 1 rad/s the robot
// moves 0.1 m and turns 6° meanwhile, so points are moved into the sensor frame at the sweep's last
// column before they are integrated (as the SITL harness does, and LIO pipelines do):
//   - translation from the autopilot's odometry (50 Hz), interpolated linearly;
//   - rotation from the IMU's angular rate (VN-100, 200–800 Hz) integrated from each column's time to
//     the sweep's end, when the IMU history covers the sweep; otherwise from the odometry's attitude
//     (slerp). The IMU resolves the rotation within one odometry period, which matters most: at 2 m
//     range a 1° error is 35 mm, most of a 50 mm voxel.
//
// Column times: the Ouster stamps columns with its own clock; the mapping task maps them onto the
// executive clock through the time the scan was handed over (≈ its last column's arrival):
//   t_host(c) = t_arrival − (t_sensor(last) − t_sensor(c)).
//
// Everything is fixed-size: pushing, querying and deskewing never allocate.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/lidar_scan.hpp"
#include "core/time.hpp"
#include "fc/flight_messages.hpp"

namespace ballast::fc {

/// Recent odometry and gyro samples (rings, oldest overwritten). Stamps must increase per stream; a
/// sample not newer than the last one is dropped and counted.
class MotionHistory {
 public:
  static constexpr std::size_t kOdometryCapacity = 512;  ///< ≈ 10 s at the autopilot's 50 Hz
  static constexpr std::size_t kGyroCapacity = 4096;     ///< ≈ 5 s at 800 Hz, 20 s at 200 Hz

  void push_odometry(const OdometrySample& sample) noexcept;
  void push_gyro(const GyroSample& sample) noexcept;

  [[nodiscard]] bool has_odometry() const noexcept { return odometry_count_ > 0; }
  [[nodiscard]] std::size_t odometry_count() const noexcept { return odometry_count_; }
  [[nodiscard]] std::size_t gyro_count() const noexcept { return gyro_count_; }
  [[nodiscard]] std::uint64_t dropped_out_of_order() const noexcept { return dropped_; }

  /// Body pose at `t_ns`: position linearly interpolated, orientation slerped between the odometry
  /// samples around it; the first/last sample outside their span. Precondition: has_odometry().
  [[nodiscard]] Pose odometry_pose_at(TimeNs t_ns) const noexcept;
  /// True when gyro samples exist from at or before `begin_ns` up to within `max_gap_ns` of `end_ns`.
  [[nodiscard]] bool gyro_covers(TimeNs begin_ns, TimeNs end_ns, TimeNs max_gap_ns) const noexcept;
  /// The body rotation from time `to_ns` back to `from_ns` (from ≤ to) by integrating the angular rate,
  /// each sample held until the next: q_body(from) = q_body(to) · result. Precondition: gyro_covers.
  [[nodiscard]] Eigen::Quaterniond gyro_rotation(TimeNs from_ns, TimeNs to_ns) const noexcept;

 private:
  [[nodiscard]] const OdometrySample& odometry(std::size_t i) const noexcept {  // 0 = oldest
    return odometry_[(odometry_head_ + kOdometryCapacity - odometry_count_ + i) % kOdometryCapacity];
  }
  [[nodiscard]] const GyroSample& gyro(std::size_t i) const noexcept {
    return gyro_[(gyro_head_ + kGyroCapacity - gyro_count_ + i) % kGyroCapacity];
  }

  std::array<OdometrySample, kOdometryCapacity> odometry_{};
  std::size_t odometry_head_ = 0;
  std::size_t odometry_count_ = 0;
  std::array<GyroSample, kGyroCapacity> gyro_{};
  std::size_t gyro_head_ = 0;
  std::size_t gyro_count_ = 0;
  std::uint64_t dropped_ = 0;
};

struct DeskewResult {
  bool ok = false;         ///< false: no odometry yet, the scan cannot be placed
  bool used_gyro = false;  ///< rotation came from the IMU (else from the odometry attitude)
  TimeNs end_ns = 0;       ///< executive time of the last column
  Pose sensor_end_world;   ///< the sensor pose the deskewed points are expressed in
};

/// Writes every point of `scan` (sensor frame at its column's time) into `out_sensor_end` (sized
/// scan.size(); NaN points stay NaN) expressed in the sensor frame at the last valid column, and returns
/// that frame's world pose. `arrival_ns` is the executive time the scan was handed over. Allocation-free.
DeskewResult deskew_scan(const LidarScan& scan, TimeNs arrival_ns, const MotionHistory& history,
                         const Pose& body_to_lidar, std::span<Eigen::Vector3f> out_sensor_end) noexcept;

}  // namespace ballast::fc
