#include "drivers/autopilot/dronecan_messages.hpp"

#include <bit>
#include <cmath>
#include <cstring>

namespace ballast::drivers::dronecan {
namespace {

// Bit i of a buffer is bit (7 − i % 8) of byte i / 8: most significant first (libcanard copyBitArray).
void copy_bits(const std::uint8_t* src, std::size_t src_offset, std::size_t length, std::uint8_t* dst,
               std::size_t dst_offset) {
  for (std::size_t i = 0; i < length; ++i) {
    const std::size_t s = src_offset + i;
    const std::size_t d = dst_offset + i;
    const auto bit = static_cast<std::uint8_t>((src[s / 8] >> (7 - s % 8)) & 1U);
    const auto mask = static_cast<std::uint8_t>(1U << (7 - d % 8));
    dst[d / 8] = static_cast<std::uint8_t>(bit != 0 ? (dst[d / 8] | mask) : (dst[d / 8] & ~mask));
  }
}

// Sequential writer/reader over a transfer payload.
class Bits {
 public:
  explicit Bits(std::span<std::uint8_t> buf) : out_(buf) {}
  explicit Bits(std::span<const std::uint8_t> buf) : in_(buf) {}
  Bits& put(unsigned bits, std::uint64_t value) {
    encode_scalar(out_, offset_, bits, value);
    offset_ += bits;
    return *this;
  }
  Bits& put_f16(float value) { return put(16, float16_from_float(value)); }
  std::uint64_t get(unsigned bits) {
    const std::uint64_t v = decode_scalar(in_, offset_, bits);
    offset_ += bits;
    return v;
  }
  float get_f16() { return float_from_float16(static_cast<std::uint16_t>(get(16))); }
  [[nodiscard]] std::size_t offset() const { return offset_; }

 private:
  std::span<std::uint8_t> out_;
  std::span<const std::uint8_t> in_;
  std::size_t offset_ = 0;
};

}  // namespace

void encode_scalar(std::span<std::uint8_t> buffer, std::size_t bit_offset, unsigned bit_length, std::uint64_t value) {
  if (bit_length == 0 || bit_length > 64 || bit_offset + bit_length > buffer.size() * 8) return;
  std::array<std::uint8_t, 8> storage{};
  for (std::size_t i = 0; i < 8; ++i) storage[i] = static_cast<std::uint8_t>(value >> (8 * i));  // little-endian
  if (bit_length % 8 != 0) {
    // The last partial byte is left-aligned: its bits are the most significant of that byte.
    storage[bit_length / 8] = static_cast<std::uint8_t>(storage[bit_length / 8] << (8 - bit_length % 8));
  }
  copy_bits(storage.data(), 0, bit_length, buffer.data(), bit_offset);
}

std::uint64_t decode_scalar(std::span<const std::uint8_t> buffer, std::size_t bit_offset, unsigned bit_length) {
  if (bit_length == 0 || bit_length > 64) return 0;
  std::array<std::uint8_t, 8> storage{};
  const std::size_t available = buffer.size() * 8 > bit_offset ? buffer.size() * 8 - bit_offset : 0;
  const std::size_t n = bit_length < available ? bit_length : available;
  if (n > 0) copy_bits(buffer.data(), bit_offset, n, storage.data(), 0);
  if (bit_length % 8 != 0) {
    storage[bit_length / 8] = static_cast<std::uint8_t>(storage[bit_length / 8] >> (8 - bit_length % 8));
  }
  std::uint64_t v = 0;
  for (std::size_t i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(storage[i]) << (8 * i);
  return bit_length == 64 ? v : v & ((1ULL << bit_length) - 1);
}

std::int64_t sign_extend(std::uint64_t value, unsigned bits) {
  if (bits == 0 || bits >= 64) return static_cast<std::int64_t>(value);
  const std::uint64_t sign = 1ULL << (bits - 1);
  value &= (1ULL << bits) - 1;
  return static_cast<std::int64_t>((value ^ sign)) - static_cast<std::int64_t>(sign);
}

std::uint16_t float16_from_float(float value) {
  const std::uint32_t f = std::bit_cast<std::uint32_t>(value);
  const auto sign = static_cast<std::uint16_t>((f >> 16) & 0x8000U);
  const std::uint32_t abs = f & 0x7FFFFFFFU;
  if (abs >= 0x7F800000U) return static_cast<std::uint16_t>(sign | (abs > 0x7F800000U ? 0x7E00U : 0x7C00U));
  if (abs >= 0x477FF000U) return static_cast<std::uint16_t>(sign | 0x7C00U);  // ≥ 65520 rounds to inf
  if (abs < 0x38800000U) {               // below the smallest normal half: subnormal or zero
    if (abs < 0x33000000U) return sign;  // < 2^-25: rounds to 0
    const std::uint32_t mantissa = (abs & 0x007FFFFFU) | 0x00800000U;
    const int shift = 126 - static_cast<int>(abs >> 23);  // 14 … 24
    const std::uint32_t half = mantissa >> shift;
    const std::uint32_t rest = mantissa & ((1U << shift) - 1);
    const std::uint32_t midpoint = 1U << (shift - 1);
    const std::uint32_t rounded = half + ((rest > midpoint || (rest == midpoint && (half & 1U))) ? 1U : 0U);
    return static_cast<std::uint16_t>(sign | rounded);
  }
  const std::uint32_t rebased = abs - 0x38000000U;  // exponent 127 → 15
  std::uint32_t half = rebased >> 13;
  const std::uint32_t rest = rebased & 0x1FFFU;
  if (rest > 0x1000U || (rest == 0x1000U && (half & 1U))) ++half;  // round to nearest even
  return static_cast<std::uint16_t>(sign | half);
}

float float_from_float16(std::uint16_t h) {
  const std::uint32_t sign = static_cast<std::uint32_t>(h & 0x8000U) << 16;
  const std::uint32_t exponent = (h >> 10) & 0x1FU;
  const std::uint32_t mantissa = h & 0x3FFU;
  if (exponent == 0x1F) return std::bit_cast<float>(sign | 0x7F800000U | (mantissa << 13));
  if (exponent == 0) {
    const float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return sign != 0 ? -magnitude : magnitude;
  }
  return std::bit_cast<float>(sign | ((exponent + 112) << 23) | (mantissa << 13));
}

std::size_t NodeStatus::encode(std::span<std::uint8_t> out) const {
  if (out.size() < kBytes) return 0;
  std::memset(out.data(), 0, kBytes);
  Bits(out.first(kBytes))
      .put(32, uptime_sec)
      .put(2, health)
      .put(3, mode)
      .put(3, sub_mode)
      .put(16, vendor_specific_status_code);
  return kBytes;
}

bool NodeStatus::decode(std::span<const std::uint8_t> in, NodeStatus& m) {
  if (in.size() < kBytes) return false;
  Bits b(in);
  m.uptime_sec = static_cast<std::uint32_t>(b.get(32));
  m.health = static_cast<std::uint8_t>(b.get(2));
  m.mode = static_cast<std::uint8_t>(b.get(3));
  m.sub_mode = static_cast<std::uint8_t>(b.get(3));
  m.vendor_specific_status_code = static_cast<std::uint16_t>(b.get(16));
  return true;
}

std::size_t BatteryInfo::encode(std::span<std::uint8_t> out) const {
  const std::size_t name = model_name_length > kMaxName ? kMaxName : model_name_length;
  const std::size_t total = kFixedBytes + name;
  if (out.size() < total) return 0;
  std::memset(out.data(), 0, total);
  Bits b(out.first(total));
  b.put_f16(temperature_k).put_f16(voltage_v).put_f16(current_a).put_f16(average_power_10sec_w);
  b.put_f16(remaining_capacity_wh).put_f16(full_charge_capacity_wh).put_f16(hours_to_full_charge);
  b.put(11, status_flags).put(7, state_of_health_pct).put(7, state_of_charge_pct).put(7, state_of_charge_pct_stdev);
  b.put(8, battery_id).put(32, model_instance_id);
  for (std::size_t i = 0; i < name; ++i) b.put(8, static_cast<std::uint8_t>(model_name[i]));  // tail array: no length
  return total;
}

bool BatteryInfo::decode(std::span<const std::uint8_t> in, BatteryInfo& m) {
  if (in.size() < kFixedBytes || in.size() > kFixedBytes + kMaxName) return false;
  Bits b(in);
  m.temperature_k = b.get_f16();
  m.voltage_v = b.get_f16();
  m.current_a = b.get_f16();
  m.average_power_10sec_w = b.get_f16();
  m.remaining_capacity_wh = b.get_f16();
  m.full_charge_capacity_wh = b.get_f16();
  m.hours_to_full_charge = b.get_f16();
  m.status_flags = static_cast<std::uint16_t>(b.get(11));
  m.state_of_health_pct = static_cast<std::uint8_t>(b.get(7));
  m.state_of_charge_pct = static_cast<std::uint8_t>(b.get(7));
  m.state_of_charge_pct_stdev = static_cast<std::uint8_t>(b.get(7));
  m.battery_id = static_cast<std::uint8_t>(b.get(8));
  m.model_instance_id = static_cast<std::uint32_t>(b.get(32));
  m.model_name_length = static_cast<std::uint8_t>(in.size() - kFixedBytes);
  m.model_name.fill('\0');
  for (std::size_t i = 0; i < m.model_name_length; ++i) m.model_name[i] = static_cast<char>(b.get(8));
  return true;
}

std::size_t EscStatus::encode(std::span<std::uint8_t> out) const {
  if (out.size() < kBytes) return 0;
  std::memset(out.data(), 0, kBytes);
  Bits(out.first(kBytes))
      .put(32, error_count)
      .put_f16(voltage_v)
      .put_f16(current_a)
      .put_f16(temperature_k)
      .put(18, static_cast<std::uint64_t>(static_cast<std::uint32_t>(rpm)) & 0x3FFFFU)
      .put(7, power_rating_pct)
      .put(5, esc_index);
  return kBytes;
}

bool EscStatus::decode(std::span<const std::uint8_t> in, EscStatus& m) {
  if (in.size() < kBytes) return false;
  Bits b(in);
  m.error_count = static_cast<std::uint32_t>(b.get(32));
  m.voltage_v = b.get_f16();
  m.current_a = b.get_f16();
  m.temperature_k = b.get_f16();
  m.rpm = static_cast<std::int32_t>(sign_extend(b.get(18), 18));
  m.power_rating_pct = static_cast<std::uint8_t>(b.get(7));
  m.esc_index = static_cast<std::uint8_t>(b.get(5));
  return true;
}

}  // namespace ballast::drivers::dronecan
