#pragma once
// MAVLink 2 framing (mavlink.io "MAVLink 2 Packet Serialization"):
//   0xFD | len | incompat_flags | compat_flags | seq | sysid | compid | msgid u24 LE | payload[len]
//   | checksum u16 LE | signature[13] if incompat_flags & 0x01
// checksum = CRC-16/MCRF4XX (X.25: poly 0x1021 reflected, init 0xFFFF) over len … payload, then the
// message's CRC_EXTRA byte. Trailing zero bytes of the payload are not sent (the first byte always is);
// the receiver zero-fills to the full length. MAVLink 1 frames (0xFE) are recognised and ignored.
#include <array>
#include <cstdint>
#include <span>

#include "drivers/autopilot/mavlink_messages.hpp"

namespace ballast::drivers::mavlink {

inline constexpr std::uint8_t kStx2 = 0xFD;
inline constexpr std::uint8_t kStx1 = 0xFE;
inline constexpr std::size_t kHeaderBytes = 10;
inline constexpr std::size_t kSignatureBytes = 13;
inline constexpr std::uint8_t kIncompatSigned = 0x01;
inline constexpr std::size_t kMaxFrameBytes = kHeaderBytes + kMaxPayload + 2 + kSignatureBytes;  // 280

/// CRC-16/MCRF4XX, one byte (the MAVLink crc_accumulate). Check value over "123456789": 0x6F91.
inline std::uint16_t crc_accumulate(std::uint8_t byte, std::uint16_t crc) {
  std::uint8_t tmp = static_cast<std::uint8_t>(byte ^ static_cast<std::uint8_t>(crc & 0xFF));
  tmp = static_cast<std::uint8_t>(tmp ^ (tmp << 4));
  return static_cast<std::uint16_t>((crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4));
}
std::uint16_t crc_mcrf4xx(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

struct FrameHeader {
  std::uint8_t seq = 0;
  std::uint8_t sysid = 1;
  std::uint8_t compid = 1;
};

/// A received frame; payload zero-filled to kMaxPayload past `len`.
struct Frame {
  std::uint8_t len = 0;
  std::uint8_t incompat_flags = 0;
  std::uint8_t compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0;
  std::uint8_t compid = 0;
  std::uint32_t msgid = 0;
  std::array<std::uint8_t, kMaxPayload> payload{};

  /// Decodes the payload as message T (the caller checked msgid == T::kId).
  template <class T>
  [[nodiscard]] T as() const {
    return T::decode(payload.data());
  }
};

/// Serialises one payload (already encoded, full length) into a frame. Returns the frame size, or 0
/// when `out` is too small. Never allocates.
std::size_t encode_frame(std::uint32_t msgid, std::uint8_t crc_extra, std::span<const std::uint8_t> payload,
                         const FrameHeader& header, std::span<std::uint8_t> out);

/// Serialises message `m` into a frame.
template <class T>
std::size_t encode(const T& m, const FrameHeader& header, std::span<std::uint8_t> out) {
  std::array<std::uint8_t, T::kLength> payload{};
  m.encode(payload.data());
  return encode_frame(T::kId, T::kCrcExtra, payload, header, out);
}

class FrameHandler {
 public:
  virtual ~FrameHandler() = default;
  virtual void on_frame(const Frame& frame) = 0;
};

struct ParserStats {
  std::uint64_t frames = 0;            ///< good MAVLink 2 frames delivered
  std::uint64_t bad_crc = 0;           ///< known message id, checksum wrong
  std::uint64_t unknown_message = 0;   ///< a 0xFD start with a message id this codec does not know (skipped byte-wise)
  std::uint64_t incompatible = 0;      ///< good CRC but incompat flags other than signing: dropped per spec
  std::uint64_t signed_frames = 0;     ///< delivered; signature not verified (signing not used)
  std::uint64_t mavlink1_ignored = 0;  ///< valid MAVLink 1 frames skipped
  std::uint64_t garbage_bytes = 0;
  std::uint64_t sequence_gaps = 0;  ///< frames lost between two from the same sysid/compid (first link only)
};

/// Incremental MAVLink stream parser with resynchronisation after a false start (same method as the
/// VN-100 parser: a failed candidate costs one byte, buffered bytes are re-examined). Fixed buffer.
class Parser {
 public:
  explicit Parser(FrameHandler& handler) : handler_(&handler) {}
  void feed(std::span<const std::uint8_t> bytes);
  [[nodiscard]] const ParserStats& stats() const { return stats_; }

 private:
  enum class Step : std::uint8_t { kNeedMore, kConsumed, kInvalid };
  Step try_v2();
  Step try_v1();
  void consume(std::size_t n);

  FrameHandler* handler_;
  std::array<std::uint8_t, 2 * kMaxFrameBytes> buf_{};
  std::size_t len_ = 0;
  Frame frame_;
  bool have_seq_ = false;
  std::uint8_t last_seq_ = 0;
  std::uint8_t seq_sysid_ = 0;
  std::uint8_t seq_compid_ = 0;
  ParserStats stats_;
};

}  // namespace ballast::drivers::mavlink
