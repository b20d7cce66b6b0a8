#pragma once
// The DroneCAN data types the flight computer speaks (DSDL, uavcan namespace, DroneCAN v0):
//   uavcan.protocol.NodeStatus         id 341,  signature 0x0F0868D0C1A7C6F1, 56 bits, we publish at 1 Hz
//   uavcan.equipment.power.BatteryInfo id 1092, signature 0x249C26548A711966, 184 bits + name, we listen
//   uavcan.equipment.esc.Status        id 1034, signature 0xA9AF28AEA2FBB254, 110 bits, we listen
// DSDL serialisation: fields packed back to back at bit granularity, most significant bit first within
// each byte, multi-byte values little-endian with the last partial byte left-aligned (libcanard's
// canardEncodeScalar); float16 is IEEE 754 binary16; the last dynamic array of a transfer omits its
// length prefix (tail array optimisation).
#include <array>
#include <cstdint>
#include <span>

namespace ballast::drivers::dronecan {

/// Writes the low `bit_length` bits of `value` at `bit_offset` of `buffer` (libcanard canardEncodeScalar).
void encode_scalar(std::span<std::uint8_t> buffer, std::size_t bit_offset, unsigned bit_length, std::uint64_t value);
/// Reads `bit_length` bits at `bit_offset` (zero past the end of `buffer`, as libcanard does for a short transfer).
std::uint64_t decode_scalar(std::span<const std::uint8_t> buffer, std::size_t bit_offset, unsigned bit_length);
/// Sign-extends a `bit_length`-bit two's complement value.
std::int64_t sign_extend(std::uint64_t value, unsigned bit_length);

std::uint16_t float16_from_float(float value);  ///< round to nearest even; saturates to ±inf; NaN kept
float float_from_float16(std::uint16_t half);

struct NodeStatus {
  static constexpr std::uint16_t kId = 341;
  static constexpr std::uint64_t kSignature = 0x0F0868D0C1A7C6F1ULL;
  static constexpr std::size_t kBytes = 7;
  enum Health : std::uint8_t { kOk = 0, kWarning = 1, kError = 2, kCritical = 3 };
  enum Mode : std::uint8_t {
    kOperational = 0,
    kInitialization = 1,
    kMaintenance = 2,
    kSoftwareUpdate = 3,
    kOffline = 7
  };
  std::uint32_t uptime_sec = 0;
  std::uint8_t health = kOk;         ///< 2 bits
  std::uint8_t mode = kOperational;  ///< 3 bits
  std::uint8_t sub_mode = 0;         ///< 3 bits
  std::uint16_t vendor_specific_status_code = 0;
  std::size_t encode(std::span<std::uint8_t> out) const;  ///< returns 7, or 0 if out is too small
  static bool decode(std::span<const std::uint8_t> in, NodeStatus& out);
};

struct BatteryInfo {
  static constexpr std::uint16_t kId = 1092;
  static constexpr std::uint64_t kSignature = 0x249C26548A711966ULL;
  static constexpr std::size_t kFixedBytes = 23;  ///< 184 bits before the name
  static constexpr std::size_t kMaxName = 31;
  // status_flags bits (DSDL constants)
  static constexpr std::uint16_t kFlagInUse = 1, kFlagCharging = 2, kFlagCharged = 4, kFlagTempHot = 8,
                                 kFlagTempCold = 16, kFlagOverload = 32, kFlagBadBattery = 64, kFlagNeedService = 128,
                                 kFlagBmsError = 256;
  float temperature_k = 0;
  float voltage_v = 0;
  float current_a = 0;
  float average_power_10sec_w = 0;
  float remaining_capacity_wh = 0;
  float full_charge_capacity_wh = 0;
  float hours_to_full_charge = 0;
  std::uint16_t status_flags = 0;          ///< 11 bits
  std::uint8_t state_of_health_pct = 127;  ///< 7 bits; 127 = unknown
  std::uint8_t state_of_charge_pct = 0;    ///< 7 bits
  std::uint8_t state_of_charge_pct_stdev = 0;
  std::uint8_t battery_id = 0;
  std::uint32_t model_instance_id = 0;
  std::uint8_t model_name_length = 0;
  std::array<char, kMaxName> model_name{};
  /// Encodes with the tail array optimisation (classic CAN). Returns bytes, or 0 if out is too small.
  std::size_t encode(std::span<std::uint8_t> out) const;
  /// Decodes; false when shorter than the fixed part or the name is longer than 31 bytes.
  static bool decode(std::span<const std::uint8_t> in, BatteryInfo& out);
};

struct EscStatus {
  static constexpr std::uint16_t kId = 1034;
  static constexpr std::uint64_t kSignature = 0xA9AF28AEA2FBB254ULL;
  static constexpr std::size_t kBytes = 14;  ///< 110 bits
  std::uint32_t error_count = 0;
  float voltage_v = 0;
  float current_a = 0;
  float temperature_k = 0;
  std::int32_t rpm = 0;               ///< int18
  std::uint8_t power_rating_pct = 0;  ///< 7 bits
  std::uint8_t esc_index = 0;         ///< 5 bits
  std::size_t encode(std::span<std::uint8_t> out) const;
  static bool decode(std::span<const std::uint8_t> in, EscStatus& out);
};

}  // namespace ballast::drivers::dronecan
