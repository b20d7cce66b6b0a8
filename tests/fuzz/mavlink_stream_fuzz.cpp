// Fuzz target: the MAVLink stream parser and the autopilot session's handling of every message
// (decode, NED/FRD → ENU/FLU conversion, offboard state machine), fed through an in-memory link.
#include <algorithm>
#include <cstring>

#include "drivers/autopilot/autopilot_session.hpp"
#include "fuzz_target.hpp"

using namespace ballast;
using namespace ballast::drivers;

namespace {
class MemoryLink : public autopilot::ByteLink {
 public:
  MemoryLink(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}
  long read(std::span<std::uint8_t> out) override {
    const std::size_t n = std::min({out.size(), size_ - offset_, chunk_});
    std::memcpy(out.data(), data_ + offset_, n);
    offset_ += n;
    chunk_ = chunk_ * 5 % 97 + 1;
    return static_cast<long>(n);
  }
  bool write(std::span<const std::uint8_t>) override { return true; }
  [[nodiscard]] int fd() const override { return -1; }
  [[nodiscard]] bool done() const { return offset_ >= size_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_ = 0;
  std::size_t chunk_ = 7;
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  MemoryLink link(data, size);
  autopilot::SessionConfig config;
  config.send_odometry = true;
  autopilot::AutopilotSession session(config, link);
  autopilot::PositionSetpointEnu sp;
  session.set_setpoint(sp);
  session.request_offboard();
  TimeNs now = 0;
  for (int i = 0; i < 4096 && !link.done(); ++i, now += 20 * kNsPerMs) session.step(now);
  session.step(now);
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  namespace ml = mavlink;
  std::vector<std::vector<std::uint8_t>> out;
  std::vector<std::uint8_t> stream;
  std::array<std::uint8_t, ml::kMaxFrameBytes> f{};
  auto add = [&](auto m, std::uint8_t seq) {
    const std::size_t n = ml::encode(m, {seq, 1, 1}, f);
    stream.insert(stream.end(), f.begin(), f.begin() + static_cast<long>(n));
  };
  ml::Heartbeat hb;
  hb.autopilot = ml::kMavAutopilotPx4;
  hb.base_mode = ml::kModeFlagCustomModeEnabled | ml::kModeFlagSafetyArmed;
  hb.custom_mode = ml::px4_custom_mode(ml::kPx4MainModeOffboard);
  add(hb, 0);
  ml::CommandAck ack;
  ack.command = ml::kCmdDoSetMode;
  add(ack, 1);
  ack.command = ml::kCmdComponentArmDisarm;
  add(ack, 2);
  ml::Attitude att;
  att.roll = 0.1F;
  att.yaw = 1.0F;
  add(att, 3);
  ml::LocalPositionNed lp;
  lp.x = 1;
  add(lp, 4);
  ml::Odometry od;
  od.x = 2;
  add(od, 5);
  ml::BatteryStatus b;
  b.voltages.fill(ml::BatteryStatus::kCellUnused);
  b.voltages[0] = 16000;
  add(b, 6);
  ml::SysStatus ss;
  add(ss, 7);
  ml::ExtendedSysState es;
  es.landed_state = 2;
  add(es, 8);
  ml::StatusText st;
  std::memcpy(st.text.data(), "Armed by external command", 25);
  add(st, 9);
  out.push_back(stream);
  // A MAVLink 1 heartbeat followed by a MAVLink 2 one.
  out.push_back({0xFE, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 12, 0, 3, 3, 0x00, 0x00});
  return out;
}
