#include "core/frames.hpp"

#include <numbers>

namespace ballast::frames {
namespace {

// The rotation taking ENU coordinates to NED coordinates: rows are the NED axes in ENU.
Eigen::Quaterniond q_ned_enu() {
  Eigen::Matrix3d r;
  r << 0, 1, 0,  //
      1, 0, 0,   //
      0, 0, -1;
  return Eigen::Quaterniond(r);
}

// FRD axes expressed in FLU: a rotation of pi about x.
Eigen::Quaterniond q_flu_frd() {
  Eigen::Matrix3d r;
  r << 1, 0, 0,  //
      0, -1, 0,  //
      0, 0, -1;
  return Eigen::Quaterniond(r);
}

}  // namespace

Eigen::Quaterniond enu_flu_to_ned_frd(const Eigen::Quaterniond& q_enu_flu) {
  return (q_ned_enu() * q_enu_flu * q_flu_frd()).normalized();
}

Eigen::Quaterniond ned_frd_to_enu_flu(const Eigen::Quaterniond& q_ned_frd) {
  // Both fixed rotations are involutions (their own inverses).
  return (q_ned_enu() * q_ned_frd * q_flu_frd()).normalized();
}

double yaw_enu_to_ned(double yaw_enu_rad) { return wrap_angle_rad(std::numbers::pi / 2.0 - yaw_enu_rad); }
double yaw_ned_to_enu(double yaw_ned_rad) { return wrap_angle_rad(std::numbers::pi / 2.0 - yaw_ned_rad); }

Pose pose_enu_to_ned(const Pose& pose_enu_flu) {
  return {enu_to_ned(pose_enu_flu.position), enu_flu_to_ned_frd(pose_enu_flu.orientation)};
}

Pose pose_ned_to_enu(const Pose& pose_ned_frd) {
  return {ned_to_enu(pose_ned_frd.position), ned_frd_to_enu_flu(pose_ned_frd.orientation)};
}

}  // namespace ballast::frames
