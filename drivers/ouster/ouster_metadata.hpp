#pragma once
// Ouster sensor metadata (the JSON the sensor serves at /api/v1/sensor/metadata, or the file saved
// with a recording): beam intrinsics, data format, transforms and the UDP profile. Two layouts are
// read: the flat one of firmware 2.x and ouster_client ≤ 0.7 (every file in shared/data/ouster uses
// it; no `udp_profile_lidar` means LEGACY), and the nested one of firmware ≥ 2.4 / SDK ≥ 0.8
// (`beam_intrinsics`, `lidar_data_format`, `config_params`, `lidar_intrinsics`, `imu_intrinsics`).
//
// Source: Ouster Sensor Firmware User Manual v2.x–3.x, "Lidar Data Format" and "Sensor Metadata".
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/result.hpp"

namespace ballast::drivers::ouster {

/// The lidar packet layouts this driver reads (DESIGN §4).
enum class LidarProfile : std::uint8_t {
  kLegacy,               ///< no packet header; 16-byte column header; status word after the channels
  kRng19Rfl8Sig16Nir16,  ///< 32-byte packet header, 12-byte column header, 32-byte footer
};

[[nodiscard]] const char* to_string(LidarProfile profile);

/// A 4×4 homogeneous transform, row-major, translation in millimetres (as Ouster writes it).
using Transform4 = std::array<double, 16>;

struct SensorInfo {
  std::string product_line;  ///< e.g. "OS-0-64-U13"
  std::string serial_number;
  std::string firmware;
  std::uint32_t initialization_id = 0;  ///< 0 when the metadata does not say

  std::uint16_t beams = 0;                ///< pixels per column (16 … 128); ring 0 is the top beam
  std::uint16_t columns_per_frame = 0;    ///< 512, 1024 or 2048
  std::uint16_t columns_per_packet = 16;  ///< 16 on every current firmware
  std::uint16_t column_window_first = 0;  ///< first measurement id the sensor sends
  std::uint16_t column_window_last = 0;   ///< last one (inclusive); may wrap past columns_per_frame
  std::uint16_t frequency_hz = 10;        ///< from lidar_mode "512x10" → 10
  LidarProfile profile = LidarProfile::kLegacy;

  std::vector<double> beam_altitude_deg;  ///< per beam, positive up
  std::vector<double> beam_azimuth_deg;   ///< per beam, offset from the encoder angle
  std::vector<int> pixel_shift_by_row;    ///< destaggering shift per beam, in columns
  double lidar_origin_to_beam_origin_mm = 0.0;
  Transform4 lidar_to_sensor = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  Transform4 imu_to_sensor = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

  std::uint16_t udp_port_lidar = 7502;  ///< metadata value when present, else the factory default
  std::uint16_t udp_port_imu = 7503;

  /// Number of measurement ids in the column window (the columns a complete frame carries).
  [[nodiscard]] std::uint16_t columns_in_window() const;
  /// True when measurement id `m` is inside the column window.
  [[nodiscard]] bool in_window(std::uint16_t measurement_id) const;
};

/// Parses metadata text. `source` names it in errors ("rmf_os0_64.json: data_format.pixel_shift_by_row:
/// 63 entries but pixels_per_column is 64"). Validates every size and range the driver relies on.
Result<SensorInfo> parse_metadata(std::string_view json_text, const std::string& source);
/// Reads and parses a metadata file.
Result<SensorInfo> load_metadata(const std::filesystem::path& path);

}  // namespace ballast::drivers::ouster
