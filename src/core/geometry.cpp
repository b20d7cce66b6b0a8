#include "core/geometry.hpp"

#include <cmath>
#include <numbers>

namespace ballast {

double Pose::yaw_rad() const {
  // Yaw of the body x axis projected on the world xy-plane (well defined unless pointing straight up).
  const Eigen::Vector3d x_axis = orientation * Eigen::Vector3d::UnitX();
  return std::atan2(x_axis.y(), x_axis.x());
}

Pose Pose::from_position_yaw(const Eigen::Vector3d& position, double yaw_rad) {
  return {position, Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()))};
}

double wrap_angle_rad(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::fmod(angle_rad, kTwoPi);
  if (wrapped <= -std::numbers::pi) wrapped += kTwoPi;
  if (wrapped > std::numbers::pi) wrapped -= kTwoPi;
  return wrapped;
}

}  // namespace ballast
