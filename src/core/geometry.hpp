#pragma once
// Poses and twists on Eigen. World frame ENU, body frame FLU (ROS REP 103/105).
#include <Eigen/Geometry>

#include "core/time.hpp"

namespace ballast {

/// A rigid-body pose: the body frame expressed in the parent frame.
/// `orientation` is a unit quaternion rotating body vectors into the parent frame.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  /// Maps a point given in the body frame to the parent frame.
  [[nodiscard]] Eigen::Vector3d transform(const Eigen::Vector3d& point_body) const {
    return position + orientation * point_body;
  }
  /// The pose of `child` (given relative to this pose) in this pose's parent frame.
  [[nodiscard]] Pose compose(const Pose& child) const {
    return {transform(child.position), (orientation * child.orientation).normalized()};
  }
  /// The inverse transform: parent expressed in body.
  [[nodiscard]] Pose inverse() const {
    const Eigen::Quaterniond q_inv = orientation.conjugate();
    return {-(q_inv * position), q_inv};
  }
  [[nodiscard]] Eigen::Isometry3d isometry() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation.toRotationMatrix();
    t.translation() = position;
    return t;
  }
  /// Heading about the parent z axis, radians in (-pi, pi]; 0 = body x along world x (east).
  [[nodiscard]] double yaw_rad() const;

  static Pose from_position_yaw(const Eigen::Vector3d& position, double yaw_rad);
};

/// Linear and angular velocity. `linear` is in the parent frame, `angular` in the body frame.
struct Twist {
  Eigen::Vector3d linear = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular = Eigen::Vector3d::Zero();
};

struct StampedPose {
  TimeNs stamp_ns = 0;
  Pose pose;
};

/// Wraps an angle to (-pi, pi].
double wrap_angle_rad(double angle_rad);

}  // namespace ballast
