// Fuzz target: the MAVLink log reader (.tlog and raw framing, resynchronisation, the driver's parser per
// candidate frame) and the JSON view of every decoded message. The first byte picks the format.
#include "drivers/autopilot/mavlink_codec.hpp"
#include "fuzz_target.hpp"
#include "wire/mavlink_json.hpp"
#include "wire/mavlink_log.hpp"

using namespace ballast;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const auto format = (data[0] & 1U) != 0 ? wire::MavlinkLogFormat::kTlog : wire::MavlinkLogFormat::kRaw;
  const std::span<const std::uint8_t> bytes(data + 1, size - 1);
  std::size_t frames = 0;
  const auto stats = wire::read_mavlink_log(bytes, format, [&](const wire::MavlinkLogEntry& e) {
    ++frames;
    if (e.offset + e.frame_bytes > bytes.size()) __builtin_trap();  // an entry must lie inside the input
    if (e.kind == wire::MavlinkLogEntry::Kind::kMessage) {
      if (const auto* codec = wire::find_mavlink_codec(e.frame.msgid))
        (void)codec->to_json(e.frame.payload.data()).dump();
    }
  });
  const std::uint64_t listed = stats.messages + stats.bad_crc + stats.unknown + stats.mavlink1 + stats.incompatible;
  if (listed != frames || stats.garbage_bytes + stats.truncated_tail > bytes.size()) __builtin_trap();
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  std::vector<std::uint8_t> tlog{1};
  std::vector<std::uint8_t> raw{0};
  std::array<std::uint8_t, drivers::mavlink::kMaxFrameBytes> frame{};
  std::uint64_t t = 1'700'000'000'000'000ULL;
  for (const auto& c : wire::mavlink_codecs()) {
    const auto payload = c.from_json(nlohmann::json::object());
    if (!payload.ok()) continue;
    const std::size_t n = drivers::mavlink::encode_frame(c.id, c.crc_extra, *payload, {}, frame);
    wire::append_tlog_record(t += 1000, std::span<const std::uint8_t>(frame.data(), n), tlog);
    raw.insert(raw.end(), frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(n));
  }
  out.push_back(tlog);
  out.push_back(raw);
  return out;
}
