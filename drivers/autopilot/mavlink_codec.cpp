#include "drivers/autopilot/mavlink_codec.hpp"

#include <cstring>

#include "drivers/io/bytes.hpp"

namespace ballast::drivers::mavlink {

std::uint16_t crc_mcrf4xx(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) crc = crc_accumulate(b, crc);
  return crc;
}

std::size_t encode_frame(std::uint32_t msgid, std::uint8_t crc_extra, std::span<const std::uint8_t> payload,
                         const FrameHeader& header, std::span<std::uint8_t> out) {
  std::size_t len = payload.size();
  while (len > 1 && payload[len - 1] == 0) --len;  // MAVLink 2 payload truncation; first byte always sent
  const std::size_t total = kHeaderBytes + len + 2;
  if (out.size() < total || len > kMaxPayload) return 0;
  std::uint8_t* p = out.data();
  p[0] = kStx2;
  p[1] = static_cast<std::uint8_t>(len);
  p[2] = 0;  // incompat flags: unsigned
  p[3] = 0;  // compat flags
  p[4] = header.seq;
  p[5] = header.sysid;
  p[6] = header.compid;
  p[7] = static_cast<std::uint8_t>(msgid & 0xFF);
  p[8] = static_cast<std::uint8_t>((msgid >> 8) & 0xFF);
  p[9] = static_cast<std::uint8_t>((msgid >> 16) & 0xFF);
  std::memcpy(p + kHeaderBytes, payload.data(), len);
  std::uint16_t crc = crc_mcrf4xx(std::span<const std::uint8_t>(p + 1, kHeaderBytes - 1 + len));
  crc = crc_accumulate(crc_extra, crc);
  io::store_le<std::uint16_t>(p + kHeaderBytes + len, crc);
  return total;
}

void Parser::feed(std::span<const std::uint8_t> bytes) {
  while (!bytes.empty()) {
    const std::size_t room = buf_.size() - len_;
    const std::size_t n = bytes.size() < room ? bytes.size() : room;
    std::memcpy(buf_.data() + len_, bytes.data(), n);
    len_ += n;
    bytes = bytes.subspan(n);
    while (len_ > 0) {
      if (buf_[0] != kStx2 && buf_[0] != kStx1) {
        std::size_t skip = 1;
        while (skip < len_ && buf_[skip] != kStx2 && buf_[skip] != kStx1) ++skip;
        stats_.garbage_bytes += skip;
        consume(skip);
        continue;
      }
      const Step step = buf_[0] == kStx2 ? try_v2() : try_v1();
      if (step == Step::kNeedMore) break;
      if (step == Step::kInvalid) consume(1);
    }
  }
}

void Parser::consume(std::size_t n) {
  std::memmove(buf_.data(), buf_.data() + n, len_ - n);
  len_ -= n;
}

Parser::Step Parser::try_v2() {
  if (len_ < kHeaderBytes) return Step::kNeedMore;
  const std::uint8_t len = buf_[1];
  const std::uint8_t incompat = buf_[2];
  const std::uint32_t msgid = io::load_le_u24(buf_.data() + 7);
  std::uint8_t crc_extra = 0;
  std::uint8_t full_len = 0;
  if (!message_info(msgid, crc_extra, full_len)) {
    ++stats_.unknown_message;
    return Step::kInvalid;
  }
  const std::size_t signature = (incompat & kIncompatSigned) != 0 ? kSignatureBytes : 0;
  const std::size_t total = kHeaderBytes + len + 2 + signature;
  if (len_ < total) return Step::kNeedMore;
  std::uint16_t crc = crc_mcrf4xx(std::span<const std::uint8_t>(buf_.data() + 1, kHeaderBytes - 1 + len));
  crc = crc_accumulate(crc_extra, crc);
  if (crc != io::load_le<std::uint16_t>(buf_.data() + kHeaderBytes + len)) {
    ++stats_.bad_crc;
    return Step::kInvalid;
  }
  if ((incompat & ~kIncompatSigned) != 0) {
    ++stats_.incompatible;  // a flag we do not understand: the spec says drop the frame
    consume(total);
    return Step::kConsumed;
  }
  if (signature != 0) ++stats_.signed_frames;
  frame_.len = len;
  frame_.incompat_flags = incompat;
  frame_.compat_flags = buf_[3];
  frame_.seq = buf_[4];
  frame_.sysid = buf_[5];
  frame_.compid = buf_[6];
  frame_.msgid = msgid;
  std::memcpy(frame_.payload.data(), buf_.data() + kHeaderBytes, len);
  std::memset(frame_.payload.data() + len, 0, kMaxPayload - len);  // undo payload truncation
  consume(total);
  if (!have_seq_) {
    have_seq_ = true;
    seq_sysid_ = frame_.sysid;
    seq_compid_ = frame_.compid;
  } else if (frame_.sysid == seq_sysid_ && frame_.compid == seq_compid_) {
    stats_.sequence_gaps += static_cast<std::uint8_t>(frame_.seq - last_seq_ - 1);
  }
  if (frame_.sysid == seq_sysid_ && frame_.compid == seq_compid_) last_seq_ = frame_.seq;
  ++stats_.frames;
  handler_->on_frame(frame_);
  return Step::kConsumed;
}

Parser::Step Parser::try_v1() {
  // 0xFE | len | seq | sysid | compid | msgid u8 | payload | crc u16. Only skipped, and only when its
  // checksum proves it is one (a known id); anything else is a false start.
  if (len_ < 6) return Step::kNeedMore;
  const std::uint8_t len = buf_[1];
  std::uint8_t crc_extra = 0;
  std::uint8_t full_len = 0;
  if (!message_info(buf_[5], crc_extra, full_len)) return Step::kInvalid;
  const std::size_t total = 6 + static_cast<std::size_t>(len) + 2;
  if (len_ < total) return Step::kNeedMore;
  std::uint16_t crc = crc_mcrf4xx(std::span<const std::uint8_t>(buf_.data() + 1, 5U + len));
  crc = crc_accumulate(crc_extra, crc);
  if (crc != io::load_le<std::uint16_t>(buf_.data() + 6 + len)) return Step::kInvalid;
  ++stats_.mavlink1_ignored;
  consume(total);
  return Step::kConsumed;
}

}  // namespace ballast::drivers::mavlink
