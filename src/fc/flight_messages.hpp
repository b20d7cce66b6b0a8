#pragma once
// The fixed-size messages the flight program's tasks pass through rt rings and latest-value slots
// (DESIGN §3: publish/subscribe of fixed-size messages decouples tasks). Plain arrays, not Eigen types:
// rt::LatestValue copies word by word and needs trivially copyable values.
#include <array>
#include <cstdint>
#include <type_traits>

#include <Eigen/Geometry>

#include "core/geometry.hpp"
#include "core/time.hpp"

namespace ballast::fc {

/// The vehicle's pose and velocity as the autopilot estimates it, turned ENU/FLU by the MAVLink driver.
struct OdometrySample {
  TimeNs stamp_ns = 0;  ///< executive clock (CLOCK_MONOTONIC, or virtual in lockstep)
  std::array<double, 3> position_enu_m{};
  std::array<double, 3> velocity_enu_mps{};
  std::array<double, 4> orientation_wxyz{1.0, 0.0, 0.0, 0.0};  ///< body FLU → world ENU

  [[nodiscard]] Pose pose() const {
    return {Eigen::Vector3d(position_enu_m[0], position_enu_m[1], position_enu_m[2]),
            Eigen::Quaterniond(orientation_wxyz[0], orientation_wxyz[1], orientation_wxyz[2], orientation_wxyz[3])};
  }
};

/// One IMU angular-rate sample for deskewing, body frame FLU.
struct GyroSample {
  TimeNs stamp_ns = 0;  ///< executive clock
  std::array<float, 3> rate_flu_radps{};
};

/// What guidance asks the autopilot to hold or track, world frame ENU.
struct SetpointSample {
  TimeNs stamp_ns = 0;
  std::array<double, 3> position_enu_m{};
  std::array<double, 3> velocity_enu_mps{};
  std::array<double, 3> acceleration_enu_mps2{};  ///< feed-forward (the path's, with a corner arc's centripetal)
  double yaw_enu_rad = 0.0;
  double yaw_rate_enu_radps = 0.0;  ///< feed-forward
};

/// The autopilot session's state for the other tasks.
struct AutopilotStatus {
  std::uint8_t phase = 0;  ///< drivers::autopilot::OffboardPhase
  bool link_alive = false;
  bool armed = false;
  bool offboard = false;
};

/// The health task's verdict (DESIGN §8 failsafes). Guidance holds position while any is set.
struct HealthFlags {
  bool lidar_silent = false;
  bool imu_silent = false;
  bool autopilot_link_lost = false;
  [[nodiscard]] bool any() const { return lidar_silent || imu_silent || autopilot_link_lost; }
};

static_assert(std::is_trivially_copyable_v<OdometrySample> && std::is_trivially_copyable_v<GyroSample> &&
              std::is_trivially_copyable_v<SetpointSample> && std::is_trivially_copyable_v<AutopilotStatus> &&
              std::is_trivially_copyable_v<HealthFlags>);

}  // namespace ballast::fc
