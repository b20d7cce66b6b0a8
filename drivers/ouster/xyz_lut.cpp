#include "drivers/ouster/xyz_lut.hpp"

#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace ballast::drivers::ouster {

XyzLut::XyzLut(const SensorInfo& info) : rings_(info.beams), columns_(info.columns_per_frame) {
  direction_.assign(rings_ * columns_, Eigen::Vector3f::Zero());
  offset_m_.assign(rings_ * columns_, Eigen::Vector3f::Zero());
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation_mm;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col)
      rotation(row, col) = info.lidar_to_sensor[static_cast<std::size_t>(row * 4 + col)];
    translation_mm(row) = info.lidar_to_sensor[static_cast<std::size_t>(row * 4 + 3)];
  }
  const double n_mm = info.lidar_origin_to_beam_origin_mm;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  for (std::size_t m = 0; m < columns_; ++m) {
    const double theta_e = kTwoPi * (1.0 - static_cast<double>(m) / static_cast<double>(columns_));
    for (std::size_t ring = 0; ring < rings_; ++ring) {
      const double theta_a = -kTwoPi * info.beam_azimuth_deg[ring] / 360.0;
      const double phi = kTwoPi * info.beam_altitude_deg[ring] / 360.0;
      // p_lidar(r) = (r − n)·d + n·b = r·d + n·(b − d), with d the beam direction, b the beam origin direction.
      const Eigen::Vector3d d(std::cos(theta_e + theta_a) * std::cos(phi), std::sin(theta_e + theta_a) * std::cos(phi),
                              std::sin(phi));
      const Eigen::Vector3d b(std::cos(theta_e), std::sin(theta_e), 0.0);
      const Eigen::Vector3d offset_lidar_mm = n_mm * (b - d);
      const std::size_t i = ring * columns_ + m;
      direction_[i] = (rotation * d).cast<float>();
      offset_m_[i] = ((rotation * offset_lidar_mm + translation_mm) * 0.001).cast<float>();
    }
  }
}

}  // namespace ballast::drivers::ouster
