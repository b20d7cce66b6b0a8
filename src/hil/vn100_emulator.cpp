#include "hil/vn100_emulator.hpp"

#include <array>
#include <charconv>
#include <cstring>

namespace ballast::hil {

namespace vn = drivers::vn100;

void Vn100Emulator::service_commands() {
  std::array<std::uint8_t, 512> buf{};
  for (int i = 0; i < 8; ++i) {
    const long n = port_.read_some(buf, 0);
    if (n <= 0) break;
    parser_.feed(std::span<const std::uint8_t>(buf.data(), static_cast<std::size_t>(n)), 0);
  }
  // A command with a wrong checksum gets VNERR 3, as the sensor answers it.
  while (bad_checksums_seen_ < parser_.stats().ascii_bad_checksum) {
    ++bad_checksums_seen_;
    if (!silent_) reply("VNERR,03");
  }
}

void Vn100Emulator::reply(std::string_view body) {
  std::array<char, 128> line{};
  const std::size_t n = vn::format_command(body, line);
  (void)port_.write_all(std::span(reinterpret_cast<const std::uint8_t*>(line.data()), n), 100 * kNsPerMs);
  ++answered_;
}

void Vn100Emulator::on_ascii(std::string_view body, TimeNs /*receive_ns*/) {
  if (silent_) return;
  if (body == "VNRRG,01" || body == "VNRRG,1") {
    reply("VNRRG,01,VN-100T-CR");
    return;
  }
  const vn::AsciiResponse r = vn::parse_response(body);
  if (r.kind == vn::AsciiResponse::Kind::kBinaryOutputWrite) {
    if (refuse_code_ != 0) {
      std::array<char, 16> err{};
      std::memcpy(err.data(), "VNERR,", 6);
      char* end = std::to_chars(err.data() + 6, err.data() + err.size(), refuse_code_).ptr;
      reply(std::string_view(err.data(), static_cast<std::size_t>(end - err.data())));
      return;
    }
    if (r.output.rate_divisor == 0 || r.output.async_mode > 3) {
      reply("VNERR,07");  // invalid parameter
      return;
    }
    output_ = r.output;
    enabled_ = output_.async_mode != 0 && output_.common_fields != 0;
    next_due_ns_ = 0;
    reply(body);  // the sensor echoes the write
    return;
  }
  if (r.kind == vn::AsciiResponse::Kind::kBinaryOutputRead) return;
  reply("VNERR,04");  // invalid command
}

std::size_t Vn100Emulator::emit(const vn::Vn100Measurement& m) {
  std::array<std::uint8_t, vn::Vn100Parser::kMaxPacket> packet{};
  const std::size_t n = vn::write_common_packet(m, output_.common_fields, packet);
  if (n == 0) return 0;
  if (!port_.write_all(std::span<const std::uint8_t>(packet.data(), n), 100 * kNsPerMs)) return 0;
  ++written_;
  return n;
}

bool Vn100Emulator::step(TimeNs now_ns, const vn::Vn100Measurement& m) {
  if (!enabled_) return false;
  const TimeNs period_ns = static_cast<TimeNs>(output_.rate_divisor) * kNsPerS / 800;
  if (next_due_ns_ == 0) next_due_ns_ = now_ns;
  if (now_ns < next_due_ns_) return false;
  next_due_ns_ += period_ns;
  if (next_due_ns_ <= now_ns) next_due_ns_ = now_ns + period_ns;  // fell behind: do not burst
  return emit(m) > 0;
}

void Vn100Emulator::write_raw(std::span<const std::uint8_t> bytes) { (void)port_.write_all(bytes, 100 * kNsPerMs); }

}  // namespace ballast::hil
