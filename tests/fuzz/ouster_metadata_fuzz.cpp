// Fuzz target: Ouster metadata JSON (start-up path, but a malformed file must still be an error, not a crash).
#include <string_view>

#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/xyz_lut.hpp"
#include "fuzz_target.hpp"

using namespace ballast::drivers::ouster;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto info = parse_metadata(text, "fuzz.json");
  if (info.ok()) {
    // Whatever it accepted must be internally consistent enough to build the tables from.
    const SensorInfo& s = info.value();
    if (s.beam_altitude_deg.size() != s.beams || s.beam_azimuth_deg.size() != s.beams ||
        s.pixel_shift_by_row.size() != s.beams || s.columns_per_frame % s.columns_per_packet != 0) {
      __builtin_trap();
    }
    if (static_cast<std::size_t>(s.beams) * s.columns_per_frame <= 128 * 1024) {
      const XyzLut lut(s);
      (void)lut.point(0, 0, 1000);
    }
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  const std::string_view flat = R"({
  "beam_altitude_angles": [15.0, 13.0, 11.0, 9.0, 7.0, 5.0, 3.0, 1.0, -1.0, -3.0, -5.0, -7.0, -9.0, -11.0, -13.0, -15.0],
  "beam_azimuth_angles": [3.1, -3.1, 3.1, -3.1, 3.1, -3.1, 3.1, -3.1, 3.1, -3.1, 3.1, -3.1, 3.1, -3.1, 3.1, -3.1],
  "data_format": {"column_window": [0, 511], "columns_per_frame": 512, "columns_per_packet": 16,
                  "pixel_shift_by_row": [6, 2, -2, -6, 6, 2, -2, -6, 6, 2, -2, -6, 6, 2, -2, -6],
                  "pixels_per_column": 16, "udp_profile_imu": "LEGACY", "udp_profile_lidar": "RNG19_RFL8_SIG16_NIR16"},
  "imu_to_sensor_transform": [1, 0, 0, 6.253, 0, 1, 0, -11.775, 0, 0, 1, 7.645, 0, 0, 0, 1],
  "initialization_id": 8247301, "lidar_mode": "512x10", "lidar_origin_to_beam_origin_mm": 27.67,
  "lidar_to_sensor_transform": [-1, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 36.18, 0, 0, 0, 1],
  "prod_line": "OS-0-16-U0", "prod_sn": "122150000854", "udp_port_imu": 7503, "udp_port_lidar": 7502})";
  const std::string_view nested = R"({
  "beam_intrinsics": {"beam_altitude_angles": [1,0,-1,-2,1,0,-1,-2,1,0,-1,-2,1,0,-1,-2],
                      "beam_azimuth_angles": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0], "lidar_origin_to_beam_origin_mm": 15.8},
  "lidar_data_format": {"column_window": [500, 11], "columns_per_frame": 512, "columns_per_packet": 16,
                        "pixel_shift_by_row": [0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0], "pixels_per_column": 16},
  "config_params": {"lidar_mode": "512x20", "udp_port_lidar": 7502, "udp_profile_lidar": "LEGACY"},
  "lidar_intrinsics": {"lidar_to_sensor_transform": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}})";
  return {std::vector<std::uint8_t>(flat.begin(), flat.end()), std::vector<std::uint8_t>(nested.begin(), nested.end())};
}
