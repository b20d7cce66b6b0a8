#include "wire/vn100_csv.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

namespace ballast::wire {
namespace {

namespace vn = drivers::vn100;

class CsvRows : public vn::Vn100Handler {
 public:
  explicit CsvRows(std::ostream& out) : out_(&out) {}
  void on_measurement(const vn::Vn100Measurement& m, TimeNs /*receive_ns*/) override {
    row_.clear();
    append(std::to_string(packet_++));
    char mask[8];
    std::snprintf(mask, sizeof mask, "0x%04X", m.fields);
    append(mask);
    const auto has = [&](std::uint16_t bit) { return (m.fields & bit) != 0; };
    integer(has(vn::kTimeStartup), m.time_startup_ns);
    vec(has(vn::kYawPitchRoll), m.yaw_pitch_roll_deg.data(), 3);
    vec(has(vn::kQuaternion), m.quaternion_xyzw.data(), 4);
    vec(has(vn::kAngularRate), m.angular_rate_frd_radps.data(), 3);
    vec(has(vn::kAccel), m.accel_frd_mps2.data(), 3);
    vec(has(vn::kImu), m.uncomp_accel_frd_mps2.data(), 3);
    vec(has(vn::kImu), m.uncomp_gyro_frd_radps.data(), 3);
    vec(has(vn::kMagPres), m.mag_frd_gauss.data(), 3);
    vec(has(vn::kMagPres), &m.temperature_c, 1);
    vec(has(vn::kMagPres), &m.pressure_kpa, 1);
    vec(has(vn::kDeltaTheta), &m.delta_time_s, 1);
    vec(has(vn::kDeltaTheta), m.delta_theta_deg.data(), 3);
    vec(has(vn::kDeltaTheta), m.delta_velocity_mps.data(), 3);
    integer(has(vn::kSyncInCnt), m.sync_in_count);
    *out_ << row_ << '\n';
  }
  void on_ascii(std::string_view /*body*/, TimeNs /*receive_ns*/) override {}

 private:
  void append(const std::string& cell) {
    if (!first_cell()) row_ += ',';
    row_ += cell;
  }
  [[nodiscard]] bool first_cell() const { return row_.empty(); }
  template <class T>
  void integer(bool present, T v) {
    row_ += ',';
    if (present) row_ += std::to_string(v);
  }
  void vec(bool present, const float* v, int n) {
    for (int i = 0; i < n; ++i) {
      row_ += ',';
      if (!present) continue;
      char cell[32];
      std::snprintf(cell, sizeof cell, "%.9g", static_cast<double>(v[i]));
      row_ += cell;
    }
  }

  std::ostream* out_;
  std::string row_;
  std::uint64_t packet_ = 0;
};

}  // namespace

const char* vn100_csv_header() {
  return "packet,fields,time_startup_ns,yaw_deg,pitch_deg,roll_deg,quat_x,quat_y,quat_z,quat_w,"
         "gyro_x_radps,gyro_y_radps,gyro_z_radps,accel_x_mps2,accel_y_mps2,accel_z_mps2,"
         "uncomp_accel_x_mps2,uncomp_accel_y_mps2,uncomp_accel_z_mps2,uncomp_gyro_x_radps,uncomp_gyro_y_radps,"
         "uncomp_gyro_z_radps,mag_x_gauss,mag_y_gauss,mag_z_gauss,temperature_c,pressure_kpa,delta_time_s,"
         "delta_theta_x_deg,delta_theta_y_deg,delta_theta_z_deg,delta_vel_x_mps,delta_vel_y_mps,delta_vel_z_mps,"
         "sync_in_count";
}

vn::Vn100ParserStats write_vn100_csv(std::span<const std::uint8_t> bytes, std::ostream& csv) {
  csv << vn100_csv_header() << '\n';
  CsvRows rows(csv);
  vn::Vn100Parser parser(rows);
  // Fed in serial-read-sized pieces: the parser's buffer is fixed, as on the flight computer.
  constexpr std::size_t kChunk = 256;
  for (std::size_t at = 0; at < bytes.size(); at += kChunk) {
    parser.feed(bytes.subspan(at, std::min(kChunk, bytes.size() - at)), 0);
  }
  return parser.stats();
}

}  // namespace ballast::wire
