#pragma once
// VectorNav VN-100 serial protocol: binary output packets and ASCII commands (DESIGN §4; VN-100 User
// Manual UM001, sections "Binary Output Messages", "Checksum / CRC", "Binary Output Register 1–3").
//
// Binary packet:  0xFA | group u8 | one u16 field mask per group set in `group` | payload | CRC u16 BE
//   - little-endian payload, fields in bit order; CRC-16/XMODEM (poly 0x1021, init 0) over everything
//     after the sync byte; the CRC over the packet including its CRC is 0 (check value 0x31C3).
//   - this driver reads the Common group (group bit 0) only — the group the flight computer configures;
//     a packet with any other group, or a field mask with bit 15 (extension) set, is counted unsupported.
// ASCII:  $<body>*<XOR-8 as 2 hex digits, or CRC-16 as 4>\r\n ; responses echo the command.
#include <array>
#include <cstdint>
#include <span>
#include <string_view>

#include <Eigen/Core>

#include "core/imu_sample.hpp"
#include "core/result.hpp"
#include "core/time.hpp"

namespace ballast::drivers::vn100 {

inline constexpr std::uint8_t kSync = 0xFA;
inline constexpr std::uint8_t kCommonGroup = 0x01;
inline constexpr double kImuRateHz = 800.0;  ///< the VN-100's IMU rate: output rate = 800 Hz / divisor

/// CRC-16/XMODEM as VectorNav computes it (check value over "123456789": 0x31C3).
std::uint16_t crc16_xmodem(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0);
/// The 8-bit XOR checksum of ASCII messages, over the characters between '$' and '*'.
std::uint8_t xor8(std::string_view body);

/// Common-group field bits (UM001 table "Binary Group 1 – Common Outputs").
enum CommonField : std::uint16_t {
  kTimeStartup = 1U << 0,   ///< u64 ns since start-up                                 8 B
  kTimeGps = 1U << 1,       ///< u64 ns (VN-200/300; zero on a VN-100)                 8 B
  kTimeSyncIn = 1U << 2,    ///< u64 ns since the last SyncIn edge                     8 B
  kYawPitchRoll = 1U << 3,  ///< 3 × f32 deg                                          12 B
  kQuaternion = 1U << 4,    ///< 4 × f32, vector part first, scalar last               16 B
  kAngularRate = 1U << 5,   ///< 3 × f32 rad/s, compensated, body frame                12 B
  kPosition = 1U << 6,      ///< 3 × f64 LLA (VN-200/300)                              24 B
  kVelocity = 1U << 7,      ///< 3 × f32 m/s NED (VN-200/300)                          12 B
  kAccel = 1U << 8,         ///< 3 × f32 m/s², compensated, body frame                 12 B
  kImu = 1U << 9,           ///< uncompensated accel 3 × f32 m/s² + gyro 3 × f32 rad/s 24 B
  kMagPres = 1U << 10,      ///< mag 3 × f32 gauss, temperature f32 °C, pressure f32 kPa 20 B
  kDeltaTheta = 1U << 11,   ///< dtime f32 s, dtheta 3 × f32 deg, dvel 3 × f32 m/s     28 B
  kInsStatus = 1U << 12,    ///< u16 (VN-200/300)                                      2 B
  kSyncInCnt = 1U << 13,    ///< u32                                                   4 B
  kTimeGpsPps = 1U << 14,   ///< u64 ns (VN-200/300)                                   8 B
};

/// Size in bytes of one common-group field (bit 0 … 14), per the table above.
std::size_t common_field_size(unsigned bit);
/// Payload bytes for a common-group field mask (bit 15 must be clear).
std::size_t common_payload_size(std::uint16_t mask);
/// Total packet bytes (sync + group + mask + payload + CRC) for a common-group-only packet.
inline std::size_t common_packet_size(std::uint16_t mask) { return 1 + 1 + 2 + common_payload_size(mask) + 2; }

/// One decoded binary packet, in the sensor's own units and body frame (x forward, y right, z down).
/// Only the fields whose bit is set in `fields` are meaningful.
struct Vn100Measurement {
  std::uint16_t fields = 0;
  std::uint64_t time_startup_ns = 0;
  std::uint64_t time_gps_ns = 0;
  std::uint64_t time_sync_in_ns = 0;
  Eigen::Vector3f yaw_pitch_roll_deg = Eigen::Vector3f::Zero();
  Eigen::Vector4f quaternion_xyzw = Eigen::Vector4f(0, 0, 0, 1);  ///< body (FRD) → local NED (magnetic)
  Eigen::Vector3f angular_rate_frd_radps = Eigen::Vector3f::Zero();
  Eigen::Vector3d position_lla = Eigen::Vector3d::Zero();
  Eigen::Vector3f velocity_ned_mps = Eigen::Vector3f::Zero();
  Eigen::Vector3f accel_frd_mps2 = Eigen::Vector3f::Zero();
  Eigen::Vector3f uncomp_accel_frd_mps2 = Eigen::Vector3f::Zero();
  Eigen::Vector3f uncomp_gyro_frd_radps = Eigen::Vector3f::Zero();
  Eigen::Vector3f mag_frd_gauss = Eigen::Vector3f::Zero();
  float temperature_c = 0.0F;
  float pressure_kpa = 0.0F;
  float delta_time_s = 0.0F;
  Eigen::Vector3f delta_theta_deg = Eigen::Vector3f::Zero();
  Eigen::Vector3f delta_velocity_mps = Eigen::Vector3f::Zero();
  std::uint16_t ins_status = 0;
  std::uint32_t sync_in_count = 0;
  std::uint64_t time_gps_pps_ns = 0;
};

/// Decodes the payload of a common-group packet with field mask `mask`. `payload` must be exactly
/// common_payload_size(mask) bytes; returns false otherwise.
bool decode_common_payload(std::uint16_t mask, std::span<const std::uint8_t> payload, Vn100Measurement& out);

/// Converts a measurement into Ballast's IMU sample: FRD → FLU body axes, NED → ENU orientation
/// (core/frames.hpp). Gyro from AngularRate (else the uncompensated Imu gyro), specific force from
/// Accel (else Imu); orientation from Quaternion (else YawPitchRoll, 3-2-1 sequence). `stamp_ns` is the
/// host receive time; sensor_time_ns is TimeStartup when present. Returns false when the packet has
/// neither a gyro nor an accelerometer field.
bool to_imu_sample(const Vn100Measurement& m, TimeNs stamp_ns, ImuSample& out);

/// Encodes a measurement as a common-group binary packet (the emulator's writer). Returns the packet
/// size, or 0 when `out` is too small or `mask` has bit 15 set.
std::size_t write_common_packet(const Vn100Measurement& m, std::uint16_t mask, std::span<std::uint8_t> out);

/// Receives what the stream parser recognises. Must not block.
class Vn100Handler {
 public:
  virtual ~Vn100Handler() = default;
  virtual void on_measurement(const Vn100Measurement& m, TimeNs receive_ns) = 0;
  /// A checksum-verified ASCII line, without '$', checksum and line end (e.g. "VNWRG,75,2,16,01,0129").
  virtual void on_ascii(std::string_view body, TimeNs receive_ns) = 0;
};

struct Vn100ParserStats {
  std::uint64_t packets = 0;  ///< good binary packets
  std::uint64_t bad_crc = 0;
  std::uint64_t unsupported = 0;    ///< a group other than Common, or an extension mask
  std::uint64_t bad_header = 0;     ///< group 0 or empty field mask
  std::uint64_t garbage_bytes = 0;  ///< skipped while hunting for a sync byte
  std::uint64_t ascii_lines = 0;
  std::uint64_t ascii_bad_checksum = 0;
  std::uint64_t ascii_malformed = 0;  ///< no '*', non-printable character, or longer than kMaxAscii
};

/// Incremental stream parser: feed it whatever read() returned. Survives garbage, packets split at
/// any byte, bad CRCs (it resynchronises on the next 0xFA or '$' after the false start, so a real
/// packet hidden behind a corrupt one is still found). Fixed buffer, never allocates.
class Vn100Parser {
 public:
  static constexpr std::size_t kMaxPacket = 256;  ///< largest common-group packet is 205 B
  static constexpr std::size_t kMaxAscii = 160;

  explicit Vn100Parser(Vn100Handler& handler) : handler_(&handler) {}
  void feed(std::span<const std::uint8_t> bytes, TimeNs receive_ns);
  [[nodiscard]] const Vn100ParserStats& stats() const { return stats_; }

 private:
  enum class Step : std::uint8_t { kNeedMore, kConsumed, kInvalid };
  void parse(TimeNs receive_ns);
  Step try_binary(TimeNs receive_ns);
  Step try_ascii(TimeNs receive_ns);
  void consume(std::size_t n);

  Vn100Handler* handler_;
  std::array<std::uint8_t, 512> buf_{};
  std::size_t len_ = 0;
  std::size_t ascii_scanned_ = 0;
  Vn100ParserStats stats_;
  Vn100Measurement scratch_;
};

// ---- ASCII commands ------------------------------------------------------------------------------

/// What goes into a binary output register (75, 76 or 77): UM001 "Binary Output Register 1".
struct BinaryOutputConfig {
  std::uint8_t output_index = 1;   ///< 1 … 3 → register 74 + index
  std::uint8_t async_mode = 1;     ///< 0 off, 1 serial port 1, 2 port 2, 3 both
  std::uint16_t rate_divisor = 4;  ///< output rate = 800 Hz / divisor (4 → 200 Hz)
  std::uint16_t common_fields = kTimeStartup | kQuaternion | kAngularRate | kAccel;

  [[nodiscard]] std::uint8_t register_id() const { return static_cast<std::uint8_t>(74 + output_index); }
  [[nodiscard]] double rate_hz() const { return rate_divisor == 0 ? 0.0 : kImuRateHz / rate_divisor; }
};

/// Checks a configuration against the link: indices, divisor, and that packets × rate fit the baud
/// rate (10 bits per byte on 8N1; the sensor answers VNERR 12 otherwise).
Status check_output_config(const BinaryOutputConfig& config, std::uint32_t baud);

/// Writes "$<body>*XX\r\n" into `out` and returns its length (0 if it does not fit).
std::size_t format_command(std::string_view body, std::span<char> out);
/// The register write for `config`, e.g. "$VNWRG,75,1,4,01,0131*XX\r\n". Returns length or 0.
std::size_t format_write_binary_output(const BinaryOutputConfig& config, std::span<char> out);

/// Parses one ASCII response body as received by Vn100Handler::on_ascii.
struct AsciiResponse {
  enum class Kind : std::uint8_t { kOther, kBinaryOutputWrite, kBinaryOutputRead, kError };
  Kind kind = Kind::kOther;
  BinaryOutputConfig output;  ///< for kBinaryOutputWrite/Read
  int error_code = 0;         ///< for kError (VNERR,<code>)
};
AsciiResponse parse_response(std::string_view body);
/// The VNERR code's meaning (UM001 "Error Codes").
const char* error_text(int code);

}  // namespace ballast::drivers::vn100
