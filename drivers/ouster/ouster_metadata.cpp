#include "drivers/ouster/ouster_metadata.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace ballast::drivers::ouster {
namespace {

using nlohmann::json;

// Walks one JSON document, collecting the first error with the key path that caused it.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  [[nodiscard]] bool failed() const { return !error_.empty(); }
  [[nodiscard]] Error error() const { return Error{source_ + ": " + error_}; }
  void fail(const std::string& path, const std::string& why) {
    if (error_.empty()) error_ = path + ": " + why;
  }

  const json* find(const json& object, const std::string& key) {
    if (!object.is_object()) return nullptr;
    auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  double number(const json* value, const std::string& path) {
    if (value == nullptr) {
      fail(path, "missing");
      return 0.0;
    }
    if (!value->is_number()) {
      fail(path, "expected a number, found " + std::string(value->type_name()));
      return 0.0;
    }
    const double v = value->get<double>();
    if (!std::isfinite(v)) fail(path, "not a finite number");
    return v;
  }

  long integer(const json* value, const std::string& path, long lo, long hi) {
    const double v = number(value, path);
    if (failed()) return 0;
    if (v != std::floor(v) || v < static_cast<double>(lo) || v > static_cast<double>(hi)) {
      fail(path,
           "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], found " + json(v).dump());
      return 0;
    }
    return static_cast<long>(v);
  }

  std::string text(const json* value, const std::string& path, bool required) {
    if (value == nullptr) {
      if (required) fail(path, "missing");
      return {};
    }
    if (!value->is_string()) {
      fail(path, "expected a string, found " + std::string(value->type_name()));
      return {};
    }
    return value->get<std::string>();
  }

  std::vector<double> numbers(const json* value, const std::string& path) {
    std::vector<double> out;
    if (value == nullptr) {
      fail(path, "missing");
      return out;
    }
    if (!value->is_array()) {
      fail(path, "expected an array, found " + std::string(value->type_name()));
      return out;
    }
    for (std::size_t i = 0; i < value->size() && !failed(); ++i) {
      out.push_back(number(&(*value)[i], path + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  Transform4 transform(const json* value, const std::string& path) {
    Transform4 t{};
    const std::vector<double> v = numbers(value, path);
    if (failed()) return t;
    if (v.size() != 16) {
      fail(path, "expected 16 numbers (row-major 4x4), found " + std::to_string(v.size()));
      return t;
    }
    for (std::size_t i = 0; i < 16; ++i) t[i] = v[i];
    if (t[12] != 0.0 || t[13] != 0.0 || t[14] != 0.0 || t[15] != 1.0) fail(path, "last row must be 0 0 0 1");
    return t;
  }

 private:
  std::string source_;
  std::string error_;
};

}  // namespace

const char* to_string(LidarProfile profile) {
  switch (profile) {
    case LidarProfile::kLegacy:
      return "LEGACY";
    case LidarProfile::kRng19Rfl8Sig16Nir16:
      return "RNG19_RFL8_SIG16_NIR16";
  }
  return "?";
}

std::uint16_t SensorInfo::columns_in_window() const {
  if (column_window_last >= column_window_first) {
    return static_cast<std::uint16_t>(column_window_last - column_window_first + 1);
  }
  // The window wraps through measurement id 0.
  return static_cast<std::uint16_t>(columns_per_frame - column_window_first + column_window_last + 1);
}

bool SensorInfo::in_window(std::uint16_t m) const {
  if (m >= columns_per_frame) return false;
  if (column_window_last >= column_window_first) return m >= column_window_first && m <= column_window_last;
  return m >= column_window_first || m <= column_window_last;
}

Result<SensorInfo> parse_metadata(std::string_view json_text, const std::string& source) {
  const json doc = json::parse(json_text.begin(), json_text.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return Error{source + ": not valid JSON"};
  if (!doc.is_object()) return Error{source + ": top level must be a JSON object"};

  Reader r(source);
  SensorInfo info;
  // Nested (fw ≥ 2.4 SDK layout) or flat: pick each section's object.
  const bool nested = r.find(doc, "beam_intrinsics") != nullptr || r.find(doc, "lidar_data_format") != nullptr;
  const json empty = json::object();
  const json& beams_obj = nested && r.find(doc, "beam_intrinsics") ? *r.find(doc, "beam_intrinsics") : doc;
  const std::string beams_path = nested ? "beam_intrinsics." : "";
  const json* fmt = r.find(doc, nested ? "lidar_data_format" : "data_format");
  const std::string fmt_path = nested ? "lidar_data_format" : "data_format";
  const json& info_obj = nested && r.find(doc, "sensor_info") ? *r.find(doc, "sensor_info") : doc;
  const json& config_obj = nested && r.find(doc, "config_params") ? *r.find(doc, "config_params") : doc;
  const json& lidar_intr = nested && r.find(doc, "lidar_intrinsics") ? *r.find(doc, "lidar_intrinsics") : doc;
  const json& imu_intr = nested && r.find(doc, "imu_intrinsics") ? *r.find(doc, "imu_intrinsics") : doc;
  const std::string config_path = nested ? "config_params." : "";

  info.product_line = r.text(r.find(info_obj, "prod_line"), "prod_line", false);
  info.serial_number = r.text(r.find(info_obj, "prod_sn"), "prod_sn", false);
  info.firmware = r.text(r.find(info_obj, "build_rev"), "build_rev", false);
  if (const json* id = r.find(info_obj, "initialization_id")) {
    info.initialization_id = static_cast<std::uint32_t>(r.integer(id, "initialization_id", 0, 0xFFFFFF));
  }

  if (fmt == nullptr || !fmt->is_object()) return Error{source + ": " + fmt_path + ": missing or not an object"};
  info.beams = static_cast<std::uint16_t>(
      r.integer(r.find(*fmt, "pixels_per_column"), fmt_path + ".pixels_per_column", 16, 128));
  info.columns_per_frame = static_cast<std::uint16_t>(
      r.integer(r.find(*fmt, "columns_per_frame"), fmt_path + ".columns_per_frame", 16, 4096));
  info.columns_per_packet = static_cast<std::uint16_t>(
      r.integer(r.find(*fmt, "columns_per_packet"), fmt_path + ".columns_per_packet", 1, 64));
  if (r.failed()) return r.error();
  if (info.columns_per_frame % info.columns_per_packet != 0) {
    r.fail(fmt_path + ".columns_per_frame", std::to_string(info.columns_per_frame) + " is not a multiple of " +
                                                "columns_per_packet " + std::to_string(info.columns_per_packet));
  }
  const std::vector<double> window = r.numbers(r.find(*fmt, "column_window"), fmt_path + ".column_window");
  if (!r.failed()) {
    if (window.size() != 2) {
      r.fail(fmt_path + ".column_window",
             "expected [first, last], found " + std::to_string(window.size()) + " entries");
    } else if (window[0] < 0 || window[1] < 0 || window[0] >= info.columns_per_frame ||
               window[1] >= info.columns_per_frame || window[0] != std::floor(window[0]) ||
               window[1] != std::floor(window[1])) {
      r.fail(fmt_path + ".column_window", "entries must be integer measurement ids below columns_per_frame");
    } else {
      info.column_window_first = static_cast<std::uint16_t>(window[0]);
      info.column_window_last = static_cast<std::uint16_t>(window[1]);
    }
  }
  const std::vector<double> shifts = r.numbers(r.find(*fmt, "pixel_shift_by_row"), fmt_path + ".pixel_shift_by_row");
  if (!r.failed() && shifts.size() != info.beams) {
    r.fail(fmt_path + ".pixel_shift_by_row",
           std::to_string(shifts.size()) + " entries but pixels_per_column is " + std::to_string(info.beams));
  }
  for (double s : shifts) {
    if (r.failed()) break;
    if (s != std::floor(s) || std::abs(s) >= info.columns_per_frame) {
      r.fail(fmt_path + ".pixel_shift_by_row", "entries must be integers smaller than columns_per_frame");
    }
    info.pixel_shift_by_row.push_back(static_cast<int>(s));
  }

  // The profile sits in data_format (fw ≥ 2.2) or config_params; absent on older firmware = LEGACY.
  std::string profile = r.text(r.find(*fmt, "udp_profile_lidar"), fmt_path + ".udp_profile_lidar", false);
  if (profile.empty())
    profile = r.text(r.find(config_obj, "udp_profile_lidar"), config_path + "udp_profile_lidar", false);
  if (profile.empty() || profile == "LEGACY") {
    info.profile = LidarProfile::kLegacy;
  } else if (profile == "RNG19_RFL8_SIG16_NIR16") {
    info.profile = LidarProfile::kRng19Rfl8Sig16Nir16;
  } else if (!r.failed()) {
    r.fail(fmt_path + ".udp_profile_lidar",
           "profile '" + profile + "' is not supported (LEGACY or RNG19_RFL8_SIG16_NIR16)");
  }

  info.beam_altitude_deg = r.numbers(r.find(beams_obj, "beam_altitude_angles"), beams_path + "beam_altitude_angles");
  info.beam_azimuth_deg = r.numbers(r.find(beams_obj, "beam_azimuth_angles"), beams_path + "beam_azimuth_angles");
  if (!r.failed() && info.beam_altitude_deg.size() != info.beams) {
    r.fail(beams_path + "beam_altitude_angles", std::to_string(info.beam_altitude_deg.size()) +
                                                    " entries but pixels_per_column is " + std::to_string(info.beams));
  }
  if (!r.failed() && info.beam_azimuth_deg.size() != info.beams) {
    r.fail(beams_path + "beam_azimuth_angles", std::to_string(info.beam_azimuth_deg.size()) +
                                                   " entries but pixels_per_column is " + std::to_string(info.beams));
  }
  for (std::size_t i = 0; i < info.beam_altitude_deg.size() && !r.failed(); ++i) {
    if (std::abs(info.beam_altitude_deg[i]) > 90.0) {
      r.fail(beams_path + "beam_altitude_angles[" + std::to_string(i) + "]", "outside [-90, 90] degrees");
    }
  }
  info.lidar_origin_to_beam_origin_mm =
      r.number(r.find(beams_obj, "lidar_origin_to_beam_origin_mm"), beams_path + "lidar_origin_to_beam_origin_mm");
  info.lidar_to_sensor = r.transform(r.find(lidar_intr, "lidar_to_sensor_transform"),
                                     (nested ? "lidar_intrinsics." : "") + std::string("lidar_to_sensor_transform"));
  if (const json* imu = r.find(imu_intr, "imu_to_sensor_transform")) {
    info.imu_to_sensor = r.transform(imu, (nested ? "imu_intrinsics." : "") + std::string("imu_to_sensor_transform"));
  }

  const std::string mode = r.text(r.find(config_obj, "lidar_mode"), config_path + "lidar_mode", false);
  if (!mode.empty()) {
    const auto x = mode.find('x');
    const std::string cols = x == std::string::npos ? "" : mode.substr(0, x);
    const std::string hz = x == std::string::npos ? "" : mode.substr(x + 1);
    if (cols != std::to_string(info.columns_per_frame) || (hz != "10" && hz != "20")) {
      r.fail(config_path + "lidar_mode", "'" + mode + "' does not match columns_per_frame " +
                                             std::to_string(info.columns_per_frame) + " at 10 or 20 Hz");
    } else {
      info.frequency_hz = static_cast<std::uint16_t>(std::stoi(hz));
    }
  }
  if (const json* p = r.find(config_obj, "udp_port_lidar")) {
    info.udp_port_lidar = static_cast<std::uint16_t>(r.integer(p, config_path + "udp_port_lidar", 1, 65535));
  }
  if (const json* p = r.find(config_obj, "udp_port_imu")) {
    info.udp_port_imu = static_cast<std::uint16_t>(r.integer(p, config_path + "udp_port_imu", 1, 65535));
  }
  (void)empty;
  if (r.failed()) return r.error();
  return info;
}

Result<SensorInfo> load_metadata(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path.string() + ": cannot open"};
  std::ostringstream text;
  text << in.rdbuf();
  return parse_metadata(text.str(), path.filename().string());
}

}  // namespace ballast::drivers::ouster
