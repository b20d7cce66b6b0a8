#pragma once
// The look-up table that turns a range into a point: for every (ring, measurement id) a unit
// direction and an offset, already moved into the sensor frame, so a point costs one multiply-add:
//
//   p_sensor[m] = direction[i] * range_m + offset[i],   i = ring * columns + measurement_id
//
// Source: Ouster Firmware User Manual, "Lidar Range to XYZ" (also DESIGN §4):
//   θe = 2π(1 − m/W)  (encoder angle of measurement id m out of W columns; = 2π(1 − enc/90112))
//   θa = −2π·azimuth/360,  φ = 2π·altitude/360,  n = lidar_origin_to_beam_origin_mm
//   x = (r−n)cos(θe+θa)cosφ + n·cosθe,  y = (r−n)sin(θe+θa)cosφ + n·sinθe,  z = (r−n)sinφ
// then p_sensor = lidar_to_sensor_transform · p_lidar (translation in mm).
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "drivers/ouster/ouster_metadata.hpp"

namespace ballast::drivers::ouster {

class XyzLut {
 public:
  XyzLut() = default;
  /// Builds the table for `info` (allocates beams × columns_per_frame entries, once).
  explicit XyzLut(const SensorInfo& info);

  /// The sensor-frame point in metres for `range_mm` at (ring, measurement id). Range 0 means no return;
  /// callers check that first.
  [[nodiscard]] Eigen::Vector3f point(std::size_t ring, std::size_t measurement_id, std::uint32_t range_mm) const {
    const std::size_t i = ring * columns_ + measurement_id;
    return direction_[i] * (static_cast<float>(range_mm) * 0.001f) + offset_m_[i];
  }

  [[nodiscard]] std::size_t rings() const { return rings_; }
  [[nodiscard]] std::size_t columns() const { return columns_; }

 private:
  std::size_t rings_ = 0;
  std::size_t columns_ = 0;
  std::vector<Eigen::Vector3f> direction_;  // unit vectors, sensor frame
  std::vector<Eigen::Vector3f> offset_m_;   // metres, sensor frame
};

/// Encoder ticks per revolution (Ouster manual: 90112 on every model).
inline constexpr std::uint32_t kEncoderTicksPerRevolution = 90'112;

/// Destaggers one channel image (ring-major, `columns` wide): row r is shifted right by
/// pixel_shift_by_row[r] with wrap-around, so a vertical edge in the scene is vertical in the image.
/// `out` must not alias `staggered`. Same convention as the Ouster SDK's destagger().
template <class T>
void destagger(const T* staggered, T* out, std::size_t rings, std::size_t columns, const std::vector<int>& shifts) {
  const long w = static_cast<long>(columns);
  for (std::size_t r = 0; r < rings; ++r) {
    const long shift = ((static_cast<long>(shifts[r]) % w) + w) % w;
    for (long c = 0; c < w; ++c) {
      out[r * columns + static_cast<std::size_t>((c + shift) % w)] =
          staggered[r * columns + static_cast<std::size_t>(c)];
    }
  }
}

}  // namespace ballast::drivers::ouster
