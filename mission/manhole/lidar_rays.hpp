#pragma once
// The ray of every pixel of a LiDAR scan, in the sensor frame. The manhole detector needs the direction
// of pixels that returned nothing (their point is NaN): a ray that leaves through an open manhole into a
// large compartment often never comes back, and that absence is evidence of the opening.
//
// Built once at start-up from the Ouster beam intrinsics (the metadata JSON, DESIGN §4):
//   θe = 2π(1 − enc/90112), θa = −2π·az/360, φ = 2π·alt/360, n = lidar_origin_to_beam_origin_mm
//   point_lidar = (r − n)·(cos(θe+θa)cosφ, sin(θe+θa)cosφ, sinφ) + n·(cosθe, sinθe, 0)
//   point_sensor = lidar_to_sensor · point_lidar
// so the ray of pixel (ring, column) starts at n·(cosθe, sinθe, 0) and runs along the unit vector above,
// both mapped into the sensor frame. The encoder count of column c of a full frame is c·90112/columns.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"

namespace ballast::mission {

/// Beam intrinsics of an Ouster sensor, with the meaning and units of its metadata JSON.
struct OusterBeamIntrinsics {
  std::vector<double> beam_altitude_deg;        ///< per ring, ring 0 = top beam (`beam_altitude_angles`)
  std::vector<double> beam_azimuth_deg;         ///< per ring (`beam_azimuth_angles`)
  std::uint16_t columns_per_frame = 0;          ///< 512, 1024 or 2048 (`data_format.columns_per_frame`)
  double lidar_origin_to_beam_origin_mm = 0.0;  ///< `lidar_origin_to_beam_origin_mm`
  /// `lidar_to_sensor_transform`, row-major 4×4; its translation is in millimetres, as in the metadata.
  Eigen::Matrix4d lidar_to_sensor = Eigen::Matrix4d::Identity();
};

/// Per-pixel rays in image layout (index = ring·columns + column, as `LidarScan`), plus the column
/// shift per ring that destaggers the image (columns of equal azimuth side by side).
class LidarRayTable {
 public:
  /// Validates the intrinsics (matching ring counts, 1…256 rings, 16…4096 columns, finite angles in
  /// range, a rigid lidar_to_sensor rotation) and computes every ray. Allocates; call at start-up.
  static Result<LidarRayTable> from_ouster(const OusterBeamIntrinsics& intrinsics);

  [[nodiscard]] std::uint16_t rings() const { return rings_; }
  [[nodiscard]] std::uint16_t columns() const { return columns_; }
  [[nodiscard]] std::size_t size() const { return origin_sensor_.size(); }

  /// Start of the ray of pixel `index`, metres, sensor frame.
  [[nodiscard]] const Eigen::Vector3f& origin_sensor(std::size_t index) const { return origin_sensor_[index]; }
  /// Unit direction of the ray of pixel `index`, sensor frame.
  [[nodiscard]] const Eigen::Vector3f& direction_sensor(std::size_t index) const { return direction_sensor_[index]; }
  /// Columns to add (modulo columns) to a raw column of `ring` to reach its destaggered column:
  /// round(azimuth_deg / 360 · columns), which is Ouster's `pixel_shift_by_row`.
  [[nodiscard]] int pixel_shift(std::size_t ring) const { return pixel_shift_[ring]; }
  /// The destaggered column of raw column `column` on `ring`, in [0, columns).
  [[nodiscard]] std::uint16_t destaggered_column(std::size_t ring, std::size_t column) const {
    const int c = static_cast<int>(column) + pixel_shift_[ring];
    const int n = static_cast<int>(columns_);
    return static_cast<std::uint16_t>(((c % n) + n) % n);
  }

 private:
  std::uint16_t rings_ = 0;
  std::uint16_t columns_ = 0;
  std::vector<Eigen::Vector3f> origin_sensor_;
  std::vector<Eigen::Vector3f> direction_sensor_;
  std::vector<int> pixel_shift_;
};

}  // namespace ballast::mission
