#include "sim/lidar.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace ballast::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Reflectivity per label (Ouster's calibrated 0-255 scale): painted steel is a diffuse ~60; the
// zinc/aluminium anodes are bright. Only the mapping's intensity display uses this.
constexpr std::array<std::uint16_t, kLabelCount> kReflectivity = {60, 60, 60, 60, 60, 140};

const nlohmann::json* find_key(const nlohmann::json& root, const char* key, const char* nested) {
  if (root.contains(key)) return &root[key];
  if (root.contains(nested) && root[nested].is_object() && root[nested].contains(key)) return &root[nested][key];
  return nullptr;
}

}  // namespace

Result<LidarIntrinsics> LidarIntrinsics::load(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error{path.string() + ": cannot open LiDAR metadata (missing or unreadable)"};
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    return Error{path.string() + ": not valid JSON: " + e.what()};
  }
  if (!root.is_object()) return Error{path.string() + ": the top level must be an object"};
  LidarIntrinsics out;
  auto numbers = [&](const char* key, const char* nested, std::vector<double>& dst) -> Status {
    const nlohmann::json* node = find_key(root, key, nested);
    if (node == nullptr) return Error{path.string() + ": missing key '" + key + "'"};
    if (!node->is_array()) return Error{path.string() + ": '" + key + "' must be an array of numbers"};
    for (const auto& v : *node) {
      if (!v.is_number()) return Error{path.string() + ": '" + key + "' must be an array of numbers"};
      const double d = v.get<double>();
      if (!std::isfinite(d)) return Error{path.string() + ": '" + key + "' holds a non-finite number"};
      dst.push_back(d);
    }
    return {};
  };
  if (Status s = numbers("beam_altitude_angles", "beam_intrinsics", out.altitude_deg); !s.ok()) return s.error();
  if (Status s = numbers("beam_azimuth_angles", "beam_intrinsics", out.azimuth_deg); !s.ok()) return s.error();
  if (out.altitude_deg.size() != out.azimuth_deg.size()) {
    return Error{path.string() + ": beam_altitude_angles and beam_azimuth_angles differ in length"};
  }
  if (out.altitude_deg.size() < 8 || out.altitude_deg.size() > 128) {
    return Error{path.string() + ": expected 8 to 128 beams, got " + std::to_string(out.altitude_deg.size())};
  }
  if (const nlohmann::json* n = find_key(root, "lidar_origin_to_beam_origin_mm", "beam_intrinsics")) {
    if (!n->is_number()) return Error{path.string() + ": 'lidar_origin_to_beam_origin_mm' must be a number"};
    out.origin_to_beam_origin_mm = n->get<double>();
  }
  std::vector<double> transform;
  if (find_key(root, "lidar_to_sensor_transform", "lidar_intrinsics") != nullptr) {
    if (Status s = numbers("lidar_to_sensor_transform", "lidar_intrinsics", transform); !s.ok()) return s.error();
    if (transform.size() != 16) return Error{path.string() + ": 'lidar_to_sensor_transform' must hold 16 numbers"};
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out.lidar_to_sensor(r, c) = transform[static_cast<std::size_t>(4 * r + c)];
    }
  }
  return out;
}

LidarModel::LidarModel(const LidarSpec& spec, const LidarIntrinsics& intrinsics, std::uint64_t seed)
    : spec_(spec),
      rings_(static_cast<std::uint16_t>(intrinsics.rings())),
      columns_(static_cast<std::uint16_t>(spec.columns)),
      frame_period_ns_(period_ns_from_hz(spec.rate_hz)),
      beam_offset_m_(static_cast<float>(intrinsics.origin_to_beam_origin_mm * 1e-3)),
      rng_(seed) {
  const Eigen::Vector3d rpy = spec.mount_rpy_deg * kDegToRad;
  body_to_sensor_.position = spec.mount_xyz_m;
  body_to_sensor_.orientation = Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX());
  const Eigen::Matrix3d rot = intrinsics.lidar_to_sensor.topLeftCorner<3, 3>();
  const Eigen::Vector3d trans_m = intrinsics.lidar_to_sensor.topRightCorner<3, 1>() * 1e-3;
  const double n_m = intrinsics.origin_to_beam_origin_mm * 1e-3;
  directions_.resize(static_cast<std::size_t>(rings_) * columns_);
  origins_.resize(columns_);
  for (std::size_t c = 0; c < columns_; ++c) {
    const double encoder = static_cast<double>(c) * kEncoderTicksPerRev / columns_;
    const double theta_e = 2.0 * std::numbers::pi * (1.0 - encoder / kEncoderTicksPerRev);
    const Eigen::Vector3d origin_lidar(n_m * std::cos(theta_e), n_m * std::sin(theta_e), 0.0);
    origins_[c] = (rot * origin_lidar + trans_m).cast<float>();
    for (std::size_t r = 0; r < rings_; ++r) {
      const double theta_a = -2.0 * std::numbers::pi * intrinsics.azimuth_deg[r] / 360.0;
      const double phi = 2.0 * std::numbers::pi * intrinsics.altitude_deg[r] / 360.0;
      const Eigen::Vector3d dir_lidar(std::cos(theta_e + theta_a) * std::cos(phi),
                                      std::sin(theta_e + theta_a) * std::cos(phi), std::sin(phi));
      directions_[c * rings_ + r] = (rot * dir_lidar).normalized().cast<float>();
    }
  }
  batch_.reserve(rings_);
  distance_.assign(rings_, 0.0f);
  triangle_.assign(rings_, kNoHit);
}

void LidarModel::cast_column(const RayScene& scene, const WorldGeometry& geometry, const Pose& world_sensor,
                             std::size_t c, TimeNs stamp_ns, LidarScan& scan) {
  const Eigen::Matrix3f rot = world_sensor.orientation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f pos = world_sensor.position.cast<float>();
  const Eigen::Vector3f origin_world = rot * origins_[c] + pos;
  // The ray starts at the beam origin; ranges shorter than min_range are dropped below, but the
  // ray itself must see everything past the origin so nothing close is skipped.
  const auto max_t = static_cast<float>(spec_.max_range_m + 5.0 * spec_.range_noise_sigma_m + 0.1);
  batch_.count = rings_;
  for (std::size_t r = 0; r < rings_; ++r) batch_.set(r, origin_world, rot * directions_[c * rings_ + r], max_t);
  scene.cast(batch_, distance_.data(), triangle_.data(), RayMode::kPacket16);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t r = 0; r < rings_; ++r) {
    const std::size_t i = scan.index(r, c);
    std::uint32_t range_mm = 0;
    if (triangle_[r] != kNoHit) {
      const double range_m = static_cast<double>(distance_[r]) + static_cast<double>(beam_offset_m_) +
                             rng_.normal(spec_.range_noise_sigma_m);
      if (range_m >= spec_.min_range_m && range_m <= spec_.max_range_m) {
        range_mm = static_cast<std::uint32_t>(std::lround(range_m * 1000.0));
      }
    }
    scan.range_mm[i] = range_mm;
    if (range_mm == 0) {
      scan.points_sensor[i] = Eigen::Vector3f(nan, nan, nan);
      scan.reflectivity[i] = 0;
      scan.signal[i] = 0;
      scan.near_ir[i] = 0;
      continue;
    }
    const float r_m = static_cast<float>(range_mm) * 1e-3f;
    scan.points_sensor[i] = origins_[c] + (r_m - beam_offset_m_) * directions_[c * rings_ + r];
    const std::uint16_t refl = kReflectivity[static_cast<std::size_t>(geometry.triangle_label(triangle_[r]))];
    scan.reflectivity[i] = refl;
    // Return strength falls with range squared (photon counts; the scale is arbitrary but monotone).
    const double signal = 40.0 * refl / std::max(0.09, static_cast<double>(r_m) * static_cast<double>(r_m));
    scan.signal[i] = static_cast<std::uint16_t>(std::min(65535.0, signal));
    scan.near_ir[i] = 8;  // a dark tank: little ambient light
  }
  scan.column_stamp_ns[c] = stamp_ns;
  if (scan.column_valid[c] == 0) {
    scan.column_valid[c] = 1;
    if (scan.missing_columns > 0) --scan.missing_columns;
  }
}

}  // namespace ballast::sim
