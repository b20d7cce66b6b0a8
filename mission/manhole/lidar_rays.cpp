#include "mission/manhole/lidar_rays.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <Eigen/Geometry>

namespace ballast::mission {

namespace {

constexpr double kEncoderTicksPerRevolution = 90112.0;  // Ouster firmware user manual, "encoder_count"

Error intrinsics_error(const std::string& what) { return Error{"Ouster beam intrinsics: " + what}; }

}  // namespace

Result<LidarRayTable> LidarRayTable::from_ouster(const OusterBeamIntrinsics& intrinsics) {
  const std::size_t rings = intrinsics.beam_altitude_deg.size();
  if (rings == 0 || rings > 256) {
    return intrinsics_error("beam_altitude_angles has " + std::to_string(rings) + " entries; expected 1…256");
  }
  if (intrinsics.beam_azimuth_deg.size() != rings) {
    return intrinsics_error("beam_azimuth_angles has " + std::to_string(intrinsics.beam_azimuth_deg.size()) +
                            " entries but beam_altitude_angles has " + std::to_string(rings));
  }
  if (intrinsics.columns_per_frame < 16 || intrinsics.columns_per_frame > 4096) {
    return intrinsics_error("columns_per_frame " + std::to_string(intrinsics.columns_per_frame) +
                            " is outside 16…4096");
  }
  for (std::size_t r = 0; r < rings; ++r) {
    const double alt = intrinsics.beam_altitude_deg[r];
    const double az = intrinsics.beam_azimuth_deg[r];
    if (!std::isfinite(alt) || std::abs(alt) > 90.0) {
      return intrinsics_error("beam_altitude_angles[" + std::to_string(r) + "] = " + std::to_string(alt) +
                              " is not a finite angle in [-90, 90] degrees");
    }
    if (!std::isfinite(az) || std::abs(az) > 180.0) {
      return intrinsics_error("beam_azimuth_angles[" + std::to_string(r) + "] = " + std::to_string(az) +
                              " is not a finite angle in [-180, 180] degrees");
    }
  }
  const double n_m = intrinsics.lidar_origin_to_beam_origin_mm * 1e-3;
  if (!std::isfinite(n_m) || n_m < 0.0 || n_m > 0.5) {
    return intrinsics_error("lidar_origin_to_beam_origin_mm " +
                            std::to_string(intrinsics.lidar_origin_to_beam_origin_mm) + " is outside [0, 500]");
  }
  const Eigen::Matrix3d rotation = intrinsics.lidar_to_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d translation_m = intrinsics.lidar_to_sensor.topRightCorner<3, 1>() * 1e-3;
  if (!intrinsics.lidar_to_sensor.allFinite() ||
      !(rotation * rotation.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      std::abs(rotation.determinant() - 1.0) > 1e-6) {
    return intrinsics_error("lidar_to_sensor_transform is not a rigid transform (rotation part not orthonormal)");
  }

  LidarRayTable table;
  table.rings_ = static_cast<std::uint16_t>(rings);
  table.columns_ = intrinsics.columns_per_frame;
  const std::size_t columns = table.columns_;
  table.origin_sensor_.resize(rings * columns);
  table.direction_sensor_.resize(rings * columns);
  table.pixel_shift_.resize(rings);
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (std::size_t r = 0; r < rings; ++r) {
    const double phi = kTwoPi * intrinsics.beam_altitude_deg[r] / 360.0;
    const double theta_a = -kTwoPi * intrinsics.beam_azimuth_deg[r] / 360.0;
    table.pixel_shift_[r] =
        static_cast<int>(std::lround(intrinsics.beam_azimuth_deg[r] / 360.0 * static_cast<double>(columns)));
    for (std::size_t c = 0; c < columns; ++c) {
      const double encoder = static_cast<double>(c) * kEncoderTicksPerRevolution / static_cast<double>(columns);
      const double theta_e = kTwoPi * (1.0 - encoder / kEncoderTicksPerRevolution);
      const Eigen::Vector3d direction_lidar(std::cos(theta_e + theta_a) * std::cos(phi),
                                            std::sin(theta_e + theta_a) * std::cos(phi), std::sin(phi));
      const Eigen::Vector3d origin_lidar(n_m * std::cos(theta_e), n_m * std::sin(theta_e), 0.0);
      const std::size_t i = r * columns + c;
      table.origin_sensor_[i] = (rotation * origin_lidar + translation_m).cast<float>();
      table.direction_sensor_[i] = (rotation * direction_lidar).normalized().cast<float>();
    }
  }
  return table;
}

}  // namespace ballast::mission
