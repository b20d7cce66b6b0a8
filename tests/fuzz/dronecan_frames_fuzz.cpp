// Fuzz target: DroneCAN reassembly and message decoding. The input is a sequence of CAN frames, each
// 4 bytes of id (little-endian, flags included) + 1 byte dlc + up to 8 data bytes, plus one time step byte.
#include <cstring>

#include "drivers/autopilot/dronecan_codec.hpp"
#include "drivers/autopilot/dronecan_messages.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "fuzz_target.hpp"

using namespace ballast;
using namespace ballast::drivers::dronecan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Reassembler r(&accepted_signature);
  TimeNs now = 0;
  std::size_t offset = 0;
  while (offset + 6 <= size) {
    can_frame f{};
    std::uint32_t id = 0;
    std::memcpy(&id, data + offset, 4);
    f.can_id = id;
    f.can_dlc = data[offset + 4];  // may be > 8: the reassembler must refuse it
    const std::size_t n = f.can_dlc < 8 ? f.can_dlc : 8;
    const std::size_t available = size - offset - 5 - 1;
    std::memcpy(f.data, data + offset + 5, n < available ? n : available);
    now += static_cast<TimeNs>(data[offset + 5 + (n < available ? n : available)]) * 20 * kNsPerMs;
    offset += 5 + (n < available ? n : available) + 1;
    Transfer t;
    if (r.accept(f, now, t)) {
      NodeStatus ns;
      BatteryInfo bi;
      EscStatus es;
      (void)NodeStatus::decode(t.payload, ns);
      (void)BatteryInfo::decode(t.payload, bi);
      (void)EscStatus::decode(t.payload, es);
    }
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  auto serialise = [](std::span<const can_frame> frames) {
    std::vector<std::uint8_t> v;
    for (const can_frame& f : frames) {
      const std::uint32_t id = f.can_id;
      const auto* p = reinterpret_cast<const std::uint8_t*>(&id);
      v.insert(v.end(), p, p + 4);
      v.push_back(f.can_dlc);
      v.insert(v.end(), f.data, f.data + f.can_dlc);
      v.push_back(1);
    }
    return v;
  };
  std::array<can_frame, 16> frames{};
  std::array<std::uint8_t, 64> payload{};
  CanId id;
  id.source = 10;
  BatteryInfo b;
  b.voltage_v = 16.0F;
  b.model_name_length = 5;
  std::memcpy(b.model_name.data(), "pm-01", 5);
  id.data_type_id = BatteryInfo::kId;
  std::size_t n = encode_transfer(id, BatteryInfo::kSignature, 3, std::span(payload.data(), b.encode(payload)), frames);
  out.push_back(serialise(std::span(frames.data(), n)));
  EscStatus e;
  e.rpm = -100;
  id.data_type_id = EscStatus::kId;
  n = encode_transfer(id, EscStatus::kSignature, 4, std::span(payload.data(), e.encode(payload)), frames);
  out.push_back(serialise(std::span(frames.data(), n)));
  NodeStatus s;
  s.uptime_sec = 77;
  id.data_type_id = NodeStatus::kId;
  n = encode_transfer(id, NodeStatus::kSignature, 5, std::span(payload.data(), s.encode(payload)), frames);
  out.push_back(serialise(std::span(frames.data(), n)));
  return out;
}
