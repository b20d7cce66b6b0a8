#pragma once
// Little- and big-endian loads and stores on byte spans. Every wire format in drivers/ is read and
// written through these, so no parser ever casts a packet pointer to a struct (alignment, strict
// aliasing and host byte order stay out of the protocol code).
#include <bit>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace ballast::drivers::io {

static_assert(std::endian::native == std::endian::little, "Ballast targets little-endian hosts (x86-64, AArch64)");

/// Reads a little-endian T at `p` (no alignment needed). T is an integer or an IEEE float.
template <class T>
[[nodiscard]] inline T load_le(const std::uint8_t* p) {
  static_assert(std::is_trivially_copyable_v<T>);
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

/// Writes `value` little-endian at `p`.
template <class T>
inline void store_le(std::uint8_t* p, T value) {
  static_assert(std::is_trivially_copyable_v<T>);
  std::memcpy(p, &value, sizeof(T));
}

/// A 24-bit little-endian unsigned integer (MAVLink 2 message ids, Ouster init_id).
[[nodiscard]] inline std::uint32_t load_le_u24(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16);
}

[[nodiscard]] inline std::uint16_t load_be_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}

inline void store_be_u16(std::uint8_t* p, std::uint16_t value) {
  p[0] = static_cast<std::uint8_t>(value >> 8);
  p[1] = static_cast<std::uint8_t>(value & 0xFF);
}

}  // namespace ballast::drivers::io
