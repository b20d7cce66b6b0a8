#pragma once
// One LiDAR sweep as the Ouster driver delivers it and the simulator produces it, so the mapping task
// cannot tell the two apart. Storage is sized once (reset) and reused: clear() keeps the capacity,
// so a pooled scan never touches the heap after start-up.
//
// Layout: image order, index = ring * columns + column. Ring 0 is the top beam (highest altitude
// angle), as in Ouster's metadata; column 0 is the first column of the frame (measurement id order).
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/time.hpp"

namespace ballast {

struct LidarScan {
  TimeNs stamp_ns = 0;                ///< time of the first column
  std::uint32_t frame_id = 0;         ///< sensor frame counter (wraps)
  std::uint16_t rings = 0;            ///< beams (16 … 128)
  std::uint16_t columns = 0;          ///< columns per frame (512, 1024, 2048)
  std::uint32_t missing_columns = 0;  ///< columns with no data (lost packets); 0 = complete

  std::vector<Eigen::Vector3f> points_sensor;  ///< metres, sensor frame; NaN where no return
  std::vector<std::uint32_t> range_mm;         ///< 0 = no return
  std::vector<std::uint16_t> reflectivity;
  std::vector<std::uint16_t> signal;
  std::vector<std::uint16_t> near_ir;
  std::vector<TimeNs> column_stamp_ns;     ///< per column (motion during the sweep)
  std::vector<std::uint8_t> column_valid;  ///< 1 when the column arrived and its status was valid

  /// Sizes every buffer for rings × columns. The only call that allocates.
  void reset(std::uint16_t ring_count, std::uint16_t column_count) {
    rings = ring_count;
    columns = column_count;
    const std::size_t n = static_cast<std::size_t>(rings) * columns;
    points_sensor.assign(n, Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN()));
    range_mm.assign(n, 0);
    reflectivity.assign(n, 0);
    signal.assign(n, 0);
    near_ir.assign(n, 0);
    column_stamp_ns.assign(columns, 0);
    column_valid.assign(columns, 0);
    stamp_ns = 0;
    frame_id = 0;
    missing_columns = column_count;
  }

  /// Marks every return empty without releasing memory.
  void clear() {
    const Eigen::Vector3f nan = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
    for (auto& p : points_sensor) p = nan;
    for (auto& r : range_mm) r = 0;
    for (auto& v : reflectivity) v = 0;
    for (auto& v : signal) v = 0;
    for (auto& v : near_ir) v = 0;
    for (auto& t : column_stamp_ns) t = 0;
    for (auto& c : column_valid) c = 0;
    missing_columns = columns;
  }

  [[nodiscard]] std::size_t size() const { return points_sensor.size(); }
  [[nodiscard]] std::size_t index(std::size_t ring, std::size_t column) const { return ring * columns + column; }
  [[nodiscard]] bool complete() const { return missing_columns == 0; }
};

}  // namespace ballast
