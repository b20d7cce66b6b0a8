#include "wire/mavlink_log.hpp"

#include <cstring>

#include "drivers/io/bytes.hpp"

namespace ballast::wire {
namespace {

namespace mav = drivers::mavlink;

/// A tlog time stamp this far from the previous record's is not one: the bytes are not a record start.
constexpr std::uint64_t kMaxTlogStepUs = 24ULL * 3600 * 1'000'000;

std::uint64_t load_be_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}

class FirstFrame : public mav::FrameHandler {
 public:
  void on_frame(const mav::Frame& frame) override {
    if (count++ == 0) first = frame;
  }
  mav::Frame first;
  int count = 0;
};

class Reader {
 public:
  Reader(std::span<const std::uint8_t> bytes, MavlinkLogFormat format,
         const std::function<void(const MavlinkLogEntry&)>& on_entry)
      : d_(bytes), stamp_bytes_(format == MavlinkLogFormat::kTlog ? 8 : 0), on_entry_(on_entry) {}

  MavlinkLogStats run() {
    std::size_t pos = 0;
    std::size_t last_end = 0;
    bool ran_past_end = false;  // a candidate since the last accepted frame claimed more bytes than remain
    while (pos < d_.size()) {
      const Step step = try_at(pos);
      if (step.accepted) {
        pos = step.next;
        last_end = pos;
        ran_past_end = false;
      } else {
        ran_past_end = ran_past_end || step.past_end;
        ++stats_.garbage_bytes;
        ++pos;
      }
    }
    if (ran_past_end && last_end < d_.size()) {
      // The file ends inside a frame: the bytes since the last frame are its beginning, not garbage.
      const std::uint64_t tail = d_.size() - last_end;
      stats_.garbage_bytes -= tail;
      stats_.truncated_tail = tail;
    }
    return stats_;
  }

 private:
  struct Step {
    bool accepted = false;
    bool past_end = false;
    std::size_t next = 0;
  };

  [[nodiscard]] bool time_plausible(std::size_t record, std::optional<std::uint64_t> reference) const {
    if (stamp_bytes_ == 0 || !reference) return true;
    const std::uint64_t t = load_be_u64(d_.data() + record);
    const std::uint64_t step = t > *reference ? t - *reference : *reference - t;
    return step <= kMaxTlogStepUs;
  }

  /// The next record starts at `at` (or the file ends there).
  [[nodiscard]] bool plausible_next(std::size_t at, std::optional<std::uint64_t> time_us) const {
    if (at == d_.size()) return true;
    if (at + stamp_bytes_ >= d_.size()) return false;
    const std::uint8_t b = d_[at + stamp_bytes_];
    return (b == mav::kStx2 || b == mav::kStx1) && time_plausible(at, time_us);
  }

  Step try_at(std::size_t pos) {
    Step step;
    const std::size_t start = pos + stamp_bytes_;
    if (start >= d_.size()) {
      step.past_end = true;
      return step;
    }
    const std::uint8_t stx = d_[start];
    if (stx != mav::kStx2 && stx != mav::kStx1) return step;
    if (!time_plausible(pos, last_time_us_)) return step;
    const bool v2 = stx == mav::kStx2;
    const std::size_t header = v2 ? mav::kHeaderBytes : 6;
    if (start + header > d_.size()) {
      step.past_end = true;
      return step;
    }
    const std::uint8_t* p = d_.data() + start;
    const std::size_t len = p[1];
    const std::size_t total =
        v2 ? header + len + 2 + ((p[2] & mav::kIncompatSigned) != 0 ? mav::kSignatureBytes : 0) : header + len + 2;
    if (start + total > d_.size()) {
      step.past_end = true;
      return step;
    }
    MavlinkLogEntry e;
    e.offset = start;
    e.frame_bytes = total;
    if (stamp_bytes_ != 0) e.time_us = load_be_u64(d_.data() + pos);
    e.frame.len = static_cast<std::uint8_t>(len);
    if (v2) {
      e.frame.incompat_flags = p[2];
      e.frame.compat_flags = p[3];
      e.frame.seq = p[4];
      e.frame.sysid = p[5];
      e.frame.compid = p[6];
      e.frame.msgid = drivers::io::load_le_u24(p + 7);
    } else {
      e.frame.seq = p[2];
      e.frame.sysid = p[3];
      e.frame.compid = p[4];
      e.frame.msgid = p[5];
    }
    const std::size_t next = start + total;
    const bool next_ok = plausible_next(next, e.time_us);
    std::uint8_t crc_extra = 0;
    std::uint8_t full_length = 0;
    const bool known = mav::message_info(e.frame.msgid, crc_extra, full_length);
    if (v2 && known) {
      // The driver's own parser decides: CRC with CRC_EXTRA, incompat flags, payload zero-fill.
      FirstFrame handler;
      mav::Parser parser(handler);
      parser.feed(std::span<const std::uint8_t>(p, total));
      const mav::ParserStats& s = parser.stats();
      if (handler.count > 0 && s.bad_crc == 0 && s.unknown_message == 0 && s.garbage_bytes == 0) {
        e.kind = MavlinkLogEntry::Kind::kMessage;
        e.frame = handler.first;
      } else if (s.incompatible > 0 && s.bad_crc == 0) {
        e.kind = MavlinkLogEntry::Kind::kIncompatible;
      } else if (next_ok) {
        e.kind = MavlinkLogEntry::Kind::kBadCrc;
      } else {
        return step;  // a false start (or a frame whose length byte is corrupt): search on
      }
    } else if (v2) {
      if (!next_ok) return step;
      e.kind = MavlinkLogEntry::Kind::kUnknown;
    } else {
      if (known) {
        std::uint16_t crc = mav::crc_mcrf4xx(std::span<const std::uint8_t>(p + 1, 5 + len));
        crc = mav::crc_accumulate(crc_extra, crc);
        if (crc != drivers::io::load_le<std::uint16_t>(p + 6 + len)) {
          if (!next_ok) return step;
          e.kind = MavlinkLogEntry::Kind::kBadCrc;
        } else {
          e.kind = MavlinkLogEntry::Kind::kMavlink1;
        }
      } else {
        if (!next_ok) return step;
        e.kind = MavlinkLogEntry::Kind::kMavlink1;
      }
    }
    switch (e.kind) {
      case MavlinkLogEntry::Kind::kMessage:
        ++stats_.messages;
        break;
      case MavlinkLogEntry::Kind::kBadCrc:
        ++stats_.bad_crc;
        break;
      case MavlinkLogEntry::Kind::kUnknown:
        ++stats_.unknown;
        break;
      case MavlinkLogEntry::Kind::kMavlink1:
        ++stats_.mavlink1;
        break;
      case MavlinkLogEntry::Kind::kIncompatible:
        ++stats_.incompatible;
        break;
    }
    if (e.time_us) last_time_us_ = e.time_us;
    on_entry_(e);
    step.accepted = true;
    step.next = next;
    return step;
  }

  std::span<const std::uint8_t> d_;
  std::size_t stamp_bytes_;
  const std::function<void(const MavlinkLogEntry&)>& on_entry_;
  std::optional<std::uint64_t> last_time_us_;
  MavlinkLogStats stats_;
};

}  // namespace

MavlinkLogStats read_mavlink_log(std::span<const std::uint8_t> bytes, MavlinkLogFormat format,
                                 const std::function<void(const MavlinkLogEntry&)>& on_entry) {
  return Reader(bytes, format, on_entry).run();
}

void append_tlog_record(std::uint64_t time_us, std::span<const std::uint8_t> frame, std::vector<std::uint8_t>& out) {
  for (int shift = 56; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(time_us >> shift));
  out.insert(out.end(), frame.begin(), frame.end());
}

}  // namespace ballast::wire
