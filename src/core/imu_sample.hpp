#pragma once
// One inertial sample as the VN-100 driver delivers it and the simulator produces it. Body frame FLU.
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/time.hpp"

namespace ballast {

struct ImuSample {
  TimeNs stamp_ns = 0;                                                      ///< host receive time (or sensor time)
  std::uint64_t sensor_time_ns = 0;                                         ///< the sensor's TimeStartup, if present
  Eigen::Vector3d accel_flu_mps2 = Eigen::Vector3d::Zero();                 ///< specific force
  Eigen::Vector3d gyro_flu_radps = Eigen::Vector3d::Zero();                 ///< angular rate
  Eigen::Quaterniond orientation_enu_flu = Eigen::Quaterniond::Identity();  ///< when the sensor estimates it
  bool has_orientation = false;
};

}  // namespace ballast
