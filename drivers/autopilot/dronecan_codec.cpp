#include "drivers/autopilot/dronecan_codec.hpp"

#include <cstring>

namespace ballast::drivers::dronecan {

std::uint16_t crc16_ccitt_false(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) {
    crc = static_cast<std::uint16_t>(crc ^ (static_cast<std::uint16_t>(b) << 8));
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc & 0x8000U) != 0 ? static_cast<std::uint16_t>((static_cast<unsigned>(crc) << 1U) ^ 0x1021U)
                                 : static_cast<std::uint16_t>(static_cast<unsigned>(crc) << 1U);
    }
  }
  return crc;
}

std::uint16_t crc_add_signature(std::uint16_t crc, std::uint64_t signature) {
  std::array<std::uint8_t, 8> bytes{};
  for (std::size_t i = 0; i < 8; ++i) bytes[i] = static_cast<std::uint8_t>(signature >> (8 * i));
  return crc16_ccitt_false(bytes, crc);
}

std::uint32_t encode_id(const CanId& id) {
  std::uint32_t v = (static_cast<std::uint32_t>(id.priority & 0x1F) << 24) | (id.source & 0x7FU);
  if (id.service) {
    v |= (static_cast<std::uint32_t>(id.data_type_id & 0xFF) << 16) | (id.request ? 1U << 15 : 0U) |
         (static_cast<std::uint32_t>(id.destination & 0x7F) << 8) | (1U << 7);
  } else {
    v |= static_cast<std::uint32_t>(id.data_type_id) << 8;
  }
  return v;
}

CanId decode_id(std::uint32_t v) {
  CanId id;
  id.priority = static_cast<std::uint8_t>((v >> 24) & 0x1F);
  id.source = static_cast<std::uint8_t>(v & 0x7F);
  id.service = (v & (1U << 7)) != 0;
  if (id.service) {
    id.data_type_id = static_cast<std::uint16_t>((v >> 16) & 0xFF);
    id.request = (v & (1U << 15)) != 0;
    id.destination = static_cast<std::uint8_t>((v >> 8) & 0x7F);
  } else {
    id.data_type_id = static_cast<std::uint16_t>((v >> 8) & 0xFFFF);
    // Anonymous message (source 0): only the low 2 bits of the type id are the type (the rest is a
    // discriminator); such frames carry node-id allocation and are not reassembled here.
  }
  return id;
}

std::size_t encode_transfer(const CanId& id, std::uint64_t signature, std::uint8_t transfer_id,
                            std::span<const std::uint8_t> payload, std::span<can_frame> out) {
  if (payload.size() > kMaxTransferPayload) return 0;
  const canid_t can_id = encode_id(id) | CAN_EFF_FLAG;
  if (payload.size() <= 7) {
    if (out.empty()) return 0;
    can_frame& f = out[0];
    f = can_frame{};
    f.can_id = can_id;
    if (!payload.empty()) std::memcpy(f.data, payload.data(), payload.size());
    f.data[payload.size()] = tail_byte(true, true, false, transfer_id);
    f.can_dlc = static_cast<std::uint8_t>(payload.size() + 1);
    return 1;
  }
  const std::uint16_t crc = crc16_ccitt_false(payload, crc_add_signature(0xFFFF, signature));
  const std::size_t frames = (payload.size() + 2 + 6) / 7;
  if (out.size() < frames) return 0;
  std::size_t index = 0;
  bool toggle = false;
  for (std::size_t k = 0; k < frames; ++k) {
    can_frame& f = out[k];
    f = can_frame{};
    f.can_id = can_id;
    std::size_t i = 0;
    if (k == 0) {
      f.data[0] = static_cast<std::uint8_t>(crc & 0xFF);
      f.data[1] = static_cast<std::uint8_t>(crc >> 8);
      i = 2;
    }
    for (; i < 7 && index < payload.size(); ++i, ++index) f.data[i] = payload[index];
    f.data[i] = tail_byte(k == 0, index == payload.size(), toggle, transfer_id);
    f.can_dlc = static_cast<std::uint8_t>(i + 1);
    toggle = !toggle;
  }
  return frames;
}

Reassembler::Slot* Reassembler::find(std::uint32_t key, TimeNs now_ns, bool create) {
  Slot* free_slot = nullptr;
  for (Slot& s : slots_) {
    if (s.active && now_ns - s.start_ns > kTransferTimeoutNs) {
      s.active = false;  // stale: its sender went away mid-transfer
      ++stats_.timeouts;
    }
    if (s.active && s.key == key) return &s;
    if (!s.active && free_slot == nullptr) free_slot = &s;
  }
  if (!create) return nullptr;
  if (free_slot == nullptr) ++stats_.no_slot;
  return free_slot;
}

bool Reassembler::accept(const can_frame& frame, TimeNs now_ns, Transfer& out) {
  ++stats_.frames;
  if ((frame.can_id & CAN_EFF_FLAG) == 0 || (frame.can_id & (CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
    ++stats_.not_extended;
    return false;
  }
  if (frame.can_dlc == 0 || frame.can_dlc > 8) {
    ++stats_.empty_frames;
    return false;
  }
  const std::uint32_t id29 = frame.can_id & CAN_EFF_MASK;
  const CanId id = decode_id(id29);
  std::uint64_t signature = 0;
  if ((!id.service && id.source == 0) || !lookup_(id.data_type_id, id.service, signature)) {
    ++stats_.ignored_types;
    return false;
  }
  const std::uint8_t tail = frame.data[frame.can_dlc - 1];
  const bool start = (tail & 0x80) != 0;
  const bool end = (tail & 0x40) != 0;
  const bool toggle = (tail & 0x20) != 0;
  const std::uint8_t tid = tail & 0x1F;
  const std::size_t data_len = frame.can_dlc - 1U;
  const std::uint32_t key = id29 & 0x00FFFFFFU;  // priority is not part of the transfer's identity

  if (start && end) {  // single-frame transfer: no CRC
    if (toggle) {
      ++stats_.toggle_errors;
      return false;
    }
    if (Slot* s = find(key, now_ns, false)) {
      s->active = false;
      ++stats_.interrupted;
    }
    std::memcpy(single_.data(), frame.data, data_len);
    out = Transfer{id, tid, now_ns, std::span<const std::uint8_t>(single_.data(), data_len)};
    ++stats_.transfers;
    return true;
  }
  if (start) {
    if (toggle) {
      ++stats_.toggle_errors;
      return false;
    }
    if (data_len < 3) {
      ++stats_.short_first_frame;
      return false;
    }
    Slot* s = find(key, now_ns, true);
    if (s == nullptr) return false;
    if (s->active) ++stats_.interrupted;
    s->active = true;
    s->key = key;
    s->transfer_id = tid;
    s->toggle = true;  // the next frame's toggle
    s->crc_expected = static_cast<std::uint16_t>(frame.data[0] | (frame.data[1] << 8));
    s->signature = signature;
    s->start_ns = now_ns;
    s->length = data_len - 2;
    std::memcpy(s->payload.data(), frame.data + 2, s->length);
    return false;
  }
  Slot* s = find(key, now_ns, false);
  if (s == nullptr) {
    ++stats_.missing_start;
    return false;
  }
  if (tid != s->transfer_id) {
    ++stats_.wrong_transfer_id;
    s->active = false;
    return false;
  }
  if (toggle != s->toggle) {
    ++stats_.toggle_errors;
    s->active = false;
    return false;
  }
  if (s->length + data_len > kMaxTransferPayload) {
    ++stats_.too_long;
    s->active = false;
    return false;
  }
  std::memcpy(s->payload.data() + s->length, frame.data, data_len);
  s->length += data_len;
  s->toggle = !s->toggle;
  if (!end) return false;
  s->active = false;
  const std::span<const std::uint8_t> payload(s->payload.data(), s->length);
  if (crc16_ccitt_false(payload, crc_add_signature(0xFFFF, s->signature)) != s->crc_expected) {
    ++stats_.bad_crc;
    return false;
  }
  out = Transfer{id, s->transfer_id, s->start_ns, payload};
  ++stats_.transfers;
  return true;
}

}  // namespace ballast::drivers::dronecan
