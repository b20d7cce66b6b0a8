#pragma once
// DroneCAN (UAVCAN v0) transport layer over classic CAN 2.0B (DESIGN §4; DroneCAN specification,
// "CAN bus transport layer"):
//   29-bit id, message frame: priority 28:24 | data type id 23:8 | service=0 bit 7 | source node 6:0
//              service frame: priority 28:24 | service type 23:16 | request 15 | destination 14:8 | 1 | source
//   last data byte = tail byte: start 7 | end 6 | toggle 5 | transfer id 4:0
//   single frame: up to 7 payload bytes, toggle 0; multi-frame: the first frame begins with the
//   transfer CRC (little-endian) = CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF; check value 0x29B1)
//   seeded with the data type signature (8 bytes, little-endian) and run over the payload; toggle
//   alternates from 0; every frame but the last carries 7 data bytes.
#include <array>
#include <cstdint>
#include <span>

#include <linux/can.h>

#include "core/time.hpp"

namespace ballast::drivers::dronecan {

inline constexpr std::size_t kMaxTransferPayload = 256;    ///< BatteryInfo ≤ 55 B; room for larger types
inline constexpr TimeNs kTransferTimeoutNs = 2 * kNsPerS;  ///< libcanard CANARD_TRANSFER_TIMEOUT_USEC

std::uint16_t crc16_ccitt_false(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);
/// The transfer CRC's seed: the data type signature fed in little-endian order.
std::uint16_t crc_add_signature(std::uint16_t crc, std::uint64_t data_type_signature);

struct CanId {
  std::uint8_t priority = 16;      ///< 0 highest … 31 lowest; 16 = medium
  std::uint16_t data_type_id = 0;  ///< message: 16 bits; service: 8 bits
  bool service = false;
  bool request = false;          ///< service frames only
  std::uint8_t destination = 0;  ///< service frames only
  std::uint8_t source = 0;       ///< 0 = anonymous (message frames only)
};

std::uint32_t encode_id(const CanId& id);  ///< the 29-bit identifier (no CAN_EFF_FLAG)
CanId decode_id(std::uint32_t id29);

inline std::uint8_t tail_byte(bool start, bool end, bool toggle, std::uint8_t transfer_id) {
  return static_cast<std::uint8_t>((start ? 0x80 : 0) | (end ? 0x40 : 0) | (toggle ? 0x20 : 0) | (transfer_id & 0x1F));
}

/// Splits one transfer into CAN frames (extended ids, CAN_EFF_FLAG set). Returns the number of frames,
/// or 0 when `out` cannot hold them or the payload exceeds kMaxTransferPayload. Never allocates.
std::size_t encode_transfer(const CanId& id, std::uint64_t data_type_signature, std::uint8_t transfer_id,
                            std::span<const std::uint8_t> payload, std::span<can_frame> out);

/// One received transfer. `payload` views the reassembler's buffer until the next accept().
struct Transfer {
  CanId id;
  std::uint8_t transfer_id = 0;
  TimeNs stamp_ns = 0;  ///< time of the first frame
  std::span<const std::uint8_t> payload;
};

/// The data type signature for a data type we accept, or false to ignore the type (libcanard's
/// shouldAccept). A plain function pointer: no allocation, no captured state.
using SignatureLookup = bool (*)(std::uint16_t data_type_id, bool service, std::uint64_t& signature);

struct ReassemblerStats {
  std::uint64_t frames = 0;
  std::uint64_t transfers = 0;
  std::uint64_t ignored_types = 0;  ///< frames of a type the lookup rejects
  std::uint64_t not_extended = 0;   ///< standard-id, RTR or error frames
  std::uint64_t empty_frames = 0;   ///< no tail byte
  std::uint64_t bad_crc = 0;
  std::uint64_t toggle_errors = 0;
  std::uint64_t missing_start = 0;  ///< a continuation with no transfer in progress
  std::uint64_t wrong_transfer_id = 0;
  std::uint64_t interrupted = 0;  ///< a new start replaced an unfinished transfer
  std::uint64_t timeouts = 0;     ///< unfinished transfer older than kTransferTimeoutNs, dropped
  std::uint64_t too_long = 0;
  std::uint64_t no_slot = 0;            ///< more concurrent transfers than slots
  std::uint64_t short_first_frame = 0;  ///< a multi-frame start without room for its CRC
};

/// Reassembles transfers from frames, with a fixed number of concurrent transfer slots.
class Reassembler {
 public:
  static constexpr std::size_t kSlots = 16;
  explicit Reassembler(SignatureLookup lookup) : lookup_(lookup) {}

  /// Offers one frame received at `now_ns`. Returns true and fills `out` when it completes a transfer.
  bool accept(const can_frame& frame, TimeNs now_ns, Transfer& out);
  [[nodiscard]] const ReassemblerStats& stats() const { return stats_; }

 private:
  struct Slot {
    bool active = false;
    std::uint32_t key = 0;  // id without priority: one transfer stream per (type, source, destination)
    std::uint8_t transfer_id = 0;
    bool toggle = false;
    std::uint16_t crc_expected = 0;
    std::uint64_t signature = 0;
    TimeNs start_ns = 0;
    std::size_t length = 0;
    std::array<std::uint8_t, kMaxTransferPayload> payload{};
  };
  Slot* find(std::uint32_t key, TimeNs now_ns, bool create);

  SignatureLookup lookup_;
  std::array<Slot, kSlots> slots_{};
  std::array<std::uint8_t, 8> single_{};  // payload of the last single-frame transfer
  ReassemblerStats stats_;
};

}  // namespace ballast::drivers::dronecan
