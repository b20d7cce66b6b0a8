#include "drivers/vn100/vn100_protocol.hpp"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include <Eigen/Geometry>

#include "core/frames.hpp"
#include "drivers/io/bytes.hpp"

namespace ballast::drivers::vn100 {
namespace {

using io::load_le;
using io::store_le;

constexpr std::array<std::uint8_t, 15> kCommonSizes = {8, 8, 8, 12, 16, 12, 24, 12, 12, 24, 20, 28, 2, 4, 8};

constexpr char kHex[] = "0123456789ABCDEF";

Eigen::Vector3f load_v3f(const std::uint8_t* p) {
  return {load_le<float>(p), load_le<float>(p + 4), load_le<float>(p + 8)};
}
void store_v3f(std::uint8_t* p, const Eigen::Vector3f& v) {
  store_le<float>(p, v.x());
  store_le<float>(p + 4, v.y());
  store_le<float>(p + 8, v.z());
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Splits "a,b,c" without allocating: returns the next field and advances `rest`.
std::string_view next_field(std::string_view& rest) {
  const auto comma = rest.find(',');
  std::string_view field = rest.substr(0, comma);
  rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  return field;
}

bool parse_uint(std::string_view s, int base, unsigned long& out) {
  if (s.empty()) return false;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), out, base);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

}  // namespace

std::uint16_t crc16_xmodem(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  // UM001 "16-bit CRC": the byte-wise form VectorNav publishes.
  for (std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>((crc >> 8) | (crc << 8));
    crc ^= b;
    crc ^= static_cast<std::uint16_t>((crc & 0xFF) >> 4);
    crc ^= static_cast<std::uint16_t>(crc << 12);
    crc ^= static_cast<std::uint16_t>((crc & 0x00FF) << 5);
  }
  return crc;
}

std::uint8_t xor8(std::string_view body) {
  std::uint8_t x = 0;
  for (char c : body) x = static_cast<std::uint8_t>(x ^ static_cast<std::uint8_t>(c));
  return x;
}

std::size_t common_field_size(unsigned bit) { return bit < kCommonSizes.size() ? kCommonSizes[bit] : 0; }

std::size_t common_payload_size(std::uint16_t mask) {
  std::size_t n = 0;
  for (unsigned bit = 0; bit < kCommonSizes.size(); ++bit) {
    if ((mask & (1U << bit)) != 0) n += kCommonSizes[bit];
  }
  return n;
}

bool decode_common_payload(std::uint16_t mask, std::span<const std::uint8_t> payload, Vn100Measurement& m) {
  if ((mask & 0x8000U) != 0 || payload.size() != common_payload_size(mask)) return false;
  const std::uint8_t* p = payload.data();
  m.fields = mask;
  if (mask & kTimeStartup) m.time_startup_ns = load_le<std::uint64_t>(p), p += 8;
  if (mask & kTimeGps) m.time_gps_ns = load_le<std::uint64_t>(p), p += 8;
  if (mask & kTimeSyncIn) m.time_sync_in_ns = load_le<std::uint64_t>(p), p += 8;
  if (mask & kYawPitchRoll) m.yaw_pitch_roll_deg = load_v3f(p), p += 12;
  if (mask & kQuaternion) {
    m.quaternion_xyzw = {load_le<float>(p), load_le<float>(p + 4), load_le<float>(p + 8), load_le<float>(p + 12)};
    p += 16;
  }
  if (mask & kAngularRate) m.angular_rate_frd_radps = load_v3f(p), p += 12;
  if (mask & kPosition) {
    m.position_lla = {load_le<double>(p), load_le<double>(p + 8), load_le<double>(p + 16)};
    p += 24;
  }
  if (mask & kVelocity) m.velocity_ned_mps = load_v3f(p), p += 12;
  if (mask & kAccel) m.accel_frd_mps2 = load_v3f(p), p += 12;
  if (mask & kImu) {
    m.uncomp_accel_frd_mps2 = load_v3f(p);
    m.uncomp_gyro_frd_radps = load_v3f(p + 12);
    p += 24;
  }
  if (mask & kMagPres) {
    m.mag_frd_gauss = load_v3f(p);
    m.temperature_c = load_le<float>(p + 12);
    m.pressure_kpa = load_le<float>(p + 16);
    p += 20;
  }
  if (mask & kDeltaTheta) {
    m.delta_time_s = load_le<float>(p);
    m.delta_theta_deg = load_v3f(p + 4);
    m.delta_velocity_mps = load_v3f(p + 16);
    p += 28;
  }
  if (mask & kInsStatus) m.ins_status = load_le<std::uint16_t>(p), p += 2;
  if (mask & kSyncInCnt) m.sync_in_count = load_le<std::uint32_t>(p), p += 4;
  if (mask & kTimeGpsPps) m.time_gps_pps_ns = load_le<std::uint64_t>(p), p += 8;
  return p == payload.data() + payload.size();
}

std::size_t write_common_packet(const Vn100Measurement& m, std::uint16_t mask, std::span<std::uint8_t> out) {
  if ((mask & 0x8000U) != 0) return 0;
  const std::size_t size = common_packet_size(mask);
  if (out.size() < size) return 0;
  std::uint8_t* p = out.data();
  p[0] = kSync;
  p[1] = kCommonGroup;
  store_le<std::uint16_t>(p + 2, mask);
  std::uint8_t* q = p + 4;
  if (mask & kTimeStartup) store_le<std::uint64_t>(q, m.time_startup_ns), q += 8;
  if (mask & kTimeGps) store_le<std::uint64_t>(q, m.time_gps_ns), q += 8;
  if (mask & kTimeSyncIn) store_le<std::uint64_t>(q, m.time_sync_in_ns), q += 8;
  if (mask & kYawPitchRoll) store_v3f(q, m.yaw_pitch_roll_deg), q += 12;
  if (mask & kQuaternion) {
    for (int i = 0; i < 4; ++i) store_le<float>(q + 4 * i, m.quaternion_xyzw(i));
    q += 16;
  }
  if (mask & kAngularRate) store_v3f(q, m.angular_rate_frd_radps), q += 12;
  if (mask & kPosition) {
    for (int i = 0; i < 3; ++i) store_le<double>(q + 8 * i, m.position_lla(i));
    q += 24;
  }
  if (mask & kVelocity) store_v3f(q, m.velocity_ned_mps), q += 12;
  if (mask & kAccel) store_v3f(q, m.accel_frd_mps2), q += 12;
  if (mask & kImu) {
    store_v3f(q, m.uncomp_accel_frd_mps2);
    store_v3f(q + 12, m.uncomp_gyro_frd_radps);
    q += 24;
  }
  if (mask & kMagPres) {
    store_v3f(q, m.mag_frd_gauss);
    store_le<float>(q + 12, m.temperature_c);
    store_le<float>(q + 16, m.pressure_kpa);
    q += 20;
  }
  if (mask & kDeltaTheta) {
    store_le<float>(q, m.delta_time_s);
    store_v3f(q + 4, m.delta_theta_deg);
    store_v3f(q + 16, m.delta_velocity_mps);
    q += 28;
  }
  if (mask & kInsStatus) store_le<std::uint16_t>(q, m.ins_status), q += 2;
  if (mask & kSyncInCnt) store_le<std::uint32_t>(q, m.sync_in_count), q += 4;
  if (mask & kTimeGpsPps) store_le<std::uint64_t>(q, m.time_gps_pps_ns), q += 8;
  const std::uint16_t crc = crc16_xmodem(std::span<const std::uint8_t>(p + 1, static_cast<std::size_t>(q - p - 1)));
  io::store_be_u16(q, crc);
  return size;
}

bool to_imu_sample(const Vn100Measurement& m, TimeNs stamp_ns, ImuSample& out) {
  const bool has_gyro = (m.fields & (kAngularRate | kImu)) != 0;
  const bool has_accel = (m.fields & (kAccel | kImu)) != 0;
  if (!has_gyro && !has_accel) return false;
  out.stamp_ns = stamp_ns;
  out.sensor_time_ns = (m.fields & kTimeStartup) != 0 ? m.time_startup_ns : 0;
  const Eigen::Vector3f gyro = (m.fields & kAngularRate) != 0 ? m.angular_rate_frd_radps : m.uncomp_gyro_frd_radps;
  const Eigen::Vector3f accel = (m.fields & kAccel) != 0 ? m.accel_frd_mps2 : m.uncomp_accel_frd_mps2;
  out.gyro_flu_radps = has_gyro ? frames::frd_to_flu(gyro.cast<double>()) : Eigen::Vector3d::Zero();
  out.accel_flu_mps2 = has_accel ? frames::frd_to_flu(accel.cast<double>()) : Eigen::Vector3d::Zero();
  out.has_orientation = false;
  Eigen::Quaterniond q_ned_frd;
  if ((m.fields & kQuaternion) != 0) {
    const Eigen::Vector4d q = m.quaternion_xyzw.cast<double>();
    if (q.allFinite() && q.norm() > 0.5) {
      q_ned_frd = Eigen::Quaterniond(q(3), q(0), q(1), q(2)).normalized();
      out.has_orientation = true;
    }
  } else if ((m.fields & kYawPitchRoll) != 0 && m.yaw_pitch_roll_deg.allFinite()) {
    const Eigen::Vector3d ypr_rad = m.yaw_pitch_roll_deg.cast<double>() * (std::numbers::pi / 180.0);
    q_ned_frd = Eigen::AngleAxisd(ypr_rad(0), Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(ypr_rad(1), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(ypr_rad(2), Eigen::Vector3d::UnitX());
    out.has_orientation = true;
  }
  out.orientation_enu_flu =
      out.has_orientation ? frames::ned_frd_to_enu_flu(q_ned_frd) : Eigen::Quaterniond::Identity();
  return true;
}

// ---- stream parser -----------------------------------------------------------------------------

void Vn100Parser::feed(std::span<const std::uint8_t> bytes, TimeNs receive_ns) {
  while (!bytes.empty()) {
    const std::size_t room = buf_.size() - len_;
    const std::size_t n = bytes.size() < room ? bytes.size() : room;
    std::memcpy(buf_.data() + len_, bytes.data(), n);
    len_ += n;
    bytes = bytes.subspan(n);
    parse(receive_ns);
  }
}

void Vn100Parser::consume(std::size_t n) {
  std::memmove(buf_.data(), buf_.data() + n, len_ - n);
  len_ -= n;
  ascii_scanned_ = 0;
}

void Vn100Parser::parse(TimeNs receive_ns) {
  while (len_ > 0) {
    if (buf_[0] != kSync && buf_[0] != '$') {
      std::size_t skip = 1;
      while (skip < len_ && buf_[skip] != kSync && buf_[skip] != '$') ++skip;
      stats_.garbage_bytes += skip;
      consume(skip);
      continue;
    }
    const Step step = buf_[0] == kSync ? try_binary(receive_ns) : try_ascii(receive_ns);
    if (step == Step::kNeedMore) return;
    if (step == Step::kInvalid) consume(1);  // resynchronise just after the false start
  }
}

Vn100Parser::Step Vn100Parser::try_binary(TimeNs receive_ns) {
  if (len_ < 2) return Step::kNeedMore;
  const std::uint8_t group = buf_[1];
  if (group == 0) {
    ++stats_.bad_header;
    return Step::kInvalid;
  }
  if (group != kCommonGroup) {
    ++stats_.unsupported;
    return Step::kInvalid;
  }
  if (len_ < 4) return Step::kNeedMore;
  const auto mask = load_le<std::uint16_t>(buf_.data() + 2);
  if (mask == 0) {
    ++stats_.bad_header;
    return Step::kInvalid;
  }
  if ((mask & 0x8000U) != 0) {
    ++stats_.unsupported;
    return Step::kInvalid;
  }
  const std::size_t size = common_packet_size(mask);
  if (len_ < size) return Step::kNeedMore;
  if (crc16_xmodem(std::span<const std::uint8_t>(buf_.data() + 1, size - 1)) != 0) {
    ++stats_.bad_crc;
    return Step::kInvalid;
  }
  scratch_ = Vn100Measurement{};
  (void)decode_common_payload(mask, std::span<const std::uint8_t>(buf_.data() + 4, size - 6), scratch_);
  ++stats_.packets;
  consume(size);
  handler_->on_measurement(scratch_, receive_ns);
  return Step::kConsumed;
}

Vn100Parser::Step Vn100Parser::try_ascii(TimeNs receive_ns) {
  // "$" body "*" checksum "\r\n"; accept a bare "\n" too.
  std::size_t i = ascii_scanned_ == 0 ? 1 : ascii_scanned_;
  for (; i < len_; ++i) {
    const std::uint8_t c = buf_[i];
    if (c == '\n') break;
    if (c != '\r' && (c < 0x20 || c > 0x7E)) {
      ++stats_.ascii_malformed;
      return Step::kInvalid;
    }
    if (i >= kMaxAscii) {
      ++stats_.ascii_malformed;
      return Step::kInvalid;
    }
  }
  if (i >= len_) {
    ascii_scanned_ = i;
    return Step::kNeedMore;
  }
  std::size_t end = i;  // index of '\n'
  if (end > 0 && buf_[end - 1] == '\r') --end;
  const std::string_view line(reinterpret_cast<const char*>(buf_.data()) + 1, end - 1);
  const auto star = line.rfind('*');
  bool ok = false;
  if (star != std::string_view::npos) {
    const std::string_view body = line.substr(0, star);
    const std::string_view sum = line.substr(star + 1);
    if (sum.size() == 2 && hex_value(sum[0]) >= 0 && hex_value(sum[1]) >= 0) {
      ok = static_cast<std::uint8_t>(hex_value(sum[0]) * 16 + hex_value(sum[1])) == xor8(body);
    } else if (sum.size() == 4) {
      int v = 0;
      bool digits = true;
      for (char c : sum) {
        const int h = hex_value(c);
        digits = digits && h >= 0;
        v = v * 16 + (h < 0 ? 0 : h);
      }
      ok = digits &&
           static_cast<std::uint16_t>(v) == crc16_xmodem(std::span<const std::uint8_t>(
                                                reinterpret_cast<const std::uint8_t*>(body.data()), body.size()));
    }
    if (!ok) {
      ++stats_.ascii_bad_checksum;
      return Step::kInvalid;
    }
    ++stats_.ascii_lines;
    // Copy the body out of the buffer before consuming it: the handler may look at it after.
    std::array<char, kMaxAscii> copy{};
    std::memcpy(copy.data(), body.data(), body.size());
    const std::size_t body_size = body.size();
    consume(i + 1);
    handler_->on_ascii(std::string_view(copy.data(), body_size), receive_ns);
    return Step::kConsumed;
  }
  ++stats_.ascii_malformed;
  return Step::kInvalid;
}

// ---- ASCII commands ----------------------------------------------------------------------------

Status check_output_config(const BinaryOutputConfig& c, std::uint32_t baud) {
  if (c.output_index < 1 || c.output_index > 3) {
    return Error{"vn100: binary output index " + std::to_string(c.output_index) + " is not 1, 2 or 3"};
  }
  if (c.async_mode > 3) return Error{"vn100: async mode " + std::to_string(c.async_mode) + " is not 0…3"};
  if (c.rate_divisor == 0) return Error{"vn100: rate divisor 0 (output rate = 800 Hz / divisor)"};
  if (c.common_fields == 0 || (c.common_fields & 0x8000U) != 0) {
    return Error{"vn100: common field mask must be non-zero with bit 15 clear"};
  }
  const double bits_per_s = static_cast<double>(common_packet_size(c.common_fields)) * 10.0 * c.rate_hz();
  if (c.async_mode != 0 && bits_per_s > 0.95 * baud) {
    return Error{"vn100: " + std::to_string(common_packet_size(c.common_fields)) + "-byte packets at " +
                 std::to_string(c.rate_hz()) + " Hz need " + std::to_string(static_cast<long>(bits_per_s)) +
                 " bit/s, more than " + std::to_string(baud) + " baud carries"};
  }
  return {};
}

std::size_t format_command(std::string_view body, std::span<char> out) {
  const std::size_t n = body.size() + 6;  // $ body * XX \r \n
  if (out.size() < n) return 0;
  const std::uint8_t sum = xor8(body);
  out[0] = '$';
  std::memcpy(out.data() + 1, body.data(), body.size());
  char* p = out.data() + 1 + body.size();
  p[0] = '*';
  p[1] = kHex[sum >> 4];
  p[2] = kHex[sum & 0xF];
  p[3] = '\r';
  p[4] = '\n';
  return n;
}

std::size_t format_write_binary_output(const BinaryOutputConfig& c, std::span<char> out) {
  // VNWRG,<reg>,<AsyncMode>,<RateDivisor>,<OutputGroup hex>,<GroupField hex>
  std::array<char, 64> body{};
  const int n = std::snprintf(body.data(), body.size(), "VNWRG,%u,%u,%u,01,%04X", unsigned{c.register_id()},
                              unsigned{c.async_mode}, unsigned{c.rate_divisor}, unsigned{c.common_fields});
  if (n <= 0 || static_cast<std::size_t>(n) >= body.size()) return 0;
  return format_command(std::string_view(body.data(), static_cast<std::size_t>(n)), out);
}

AsciiResponse parse_response(std::string_view body) {
  AsciiResponse r;
  std::string_view rest = body;
  const std::string_view head = next_field(rest);
  unsigned long v = 0;
  if (head == "VNERR") {
    if (parse_uint(next_field(rest), 10, v)) {
      r.kind = AsciiResponse::Kind::kError;
      r.error_code = static_cast<int>(v);
    }
    return r;
  }
  if (head != "VNWRG" && head != "VNRRG") return r;
  if (!parse_uint(next_field(rest), 10, v) || v < 75 || v > 77) return r;
  r.output.output_index = static_cast<std::uint8_t>(v - 74);
  unsigned long async = 0;
  unsigned long divisor = 0;
  unsigned long groups = 0;
  unsigned long fields = 0;
  if (!parse_uint(next_field(rest), 10, async) || !parse_uint(next_field(rest), 10, divisor) ||
      !parse_uint(next_field(rest), 16, groups)) {
    return r;
  }
  if (groups != kCommonGroup) {
    if (groups != 0 || !rest.empty()) return r;  // other groups: not ours to describe
  } else if (!parse_uint(next_field(rest), 16, fields) || !rest.empty()) {
    return r;
  }
  r.output.async_mode = static_cast<std::uint8_t>(async);
  r.output.rate_divisor = static_cast<std::uint16_t>(divisor);
  r.output.common_fields = static_cast<std::uint16_t>(fields);
  r.kind = head == "VNWRG" ? AsciiResponse::Kind::kBinaryOutputWrite : AsciiResponse::Kind::kBinaryOutputRead;
  return r;
}

const char* error_text(int code) {
  switch (code) {
    case 1:
      return "hard fault";
    case 2:
      return "serial buffer overflow";
    case 3:
      return "invalid checksum";
    case 4:
      return "invalid command";
    case 5:
      return "not enough parameters";
    case 6:
      return "too many parameters";
    case 7:
      return "invalid parameter";
    case 8:
      return "invalid register";
    case 9:
      return "unauthorized access";
    case 10:
      return "watchdog reset";
    case 11:
      return "output buffer overflow";
    case 12:
      return "insufficient baud rate";
    case 255:
      return "error buffer overflow";
    default:
      return "unknown error";
  }
}

}  // namespace ballast::drivers::vn100
