#pragma once
// Frame conventions (DESIGN §2): Ballast works in ENU (world) and FLU (body) everywhere; the
// autopilot speaks NED (local) and FRD (body). These functions are the only place the two meet,
// and only the MAVLink driver calls them.
//
//   ENU -> NED : (x, y, z)_ned = (y, x, -z)_enu          (swap the horizontal axes, flip up)
//   FLU -> FRD : (x, y, z)_frd = (x, -y, -z)_flu         (rotate pi about body x)
//   q_ned_frd  = q_ned_enu * q_enu_flu * q_flu_frd
//   yaw_ned    = pi/2 - yaw_enu                          (north-clockwise vs east-counterclockwise)
#include <Eigen/Geometry>

#include "core/geometry.hpp"

namespace ballast::frames {

/// A vector (position, velocity, acceleration) in ENU to NED. The map is its own inverse.
inline Eigen::Vector3d enu_to_ned(const Eigen::Vector3d& v_enu) { return {v_enu.y(), v_enu.x(), -v_enu.z()}; }
inline Eigen::Vector3d ned_to_enu(const Eigen::Vector3d& v_ned) { return {v_ned.y(), v_ned.x(), -v_ned.z()}; }

/// A body vector (angular rate, specific force) in FLU to FRD. Also its own inverse.
inline Eigen::Vector3d flu_to_frd(const Eigen::Vector3d& v_flu) { return {v_flu.x(), -v_flu.y(), -v_flu.z()}; }
inline Eigen::Vector3d frd_to_flu(const Eigen::Vector3d& v_frd) { return {v_frd.x(), -v_frd.y(), -v_frd.z()}; }

/// Orientation of an FLU body in ENU to the orientation of the same body's FRD frame in NED.
Eigen::Quaterniond enu_flu_to_ned_frd(const Eigen::Quaterniond& q_enu_flu);
/// The inverse of enu_flu_to_ned_frd.
Eigen::Quaterniond ned_frd_to_enu_flu(const Eigen::Quaterniond& q_ned_frd);

/// Heading: ENU yaw (from east, counter-clockwise) to NED yaw (from north, clockwise), wrapped.
double yaw_enu_to_ned(double yaw_enu_rad);
double yaw_ned_to_enu(double yaw_ned_rad);

/// A whole pose, ENU/FLU to NED/FRD, and back.
Pose pose_enu_to_ned(const Pose& pose_enu_flu);
Pose pose_ned_to_enu(const Pose& pose_ned_frd);

}  // namespace ballast::frames
