// Fuzz target: the candump -L line parser and the DroneCAN log decoder (driver reassembler + JSON of the
// known types). Seeds are logs of NodeStatus (single frame) and BatteryInfo / esc.Status (multi-frame)
// transfers written with the driver's encoder and the tool's line formatter.
#include <cstring>
#include <string>

#include "drivers/autopilot/dronecan_codec.hpp"
#include "drivers/autopilot/dronecan_messages.hpp"
#include "fuzz_target.hpp"
#include "wire/candump_log.hpp"
#include "wire/dronecan_json.hpp"

using namespace ballast;
namespace can = drivers::dronecan;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::uint64_t events = 0;
  const auto stats = wire::decode_dronecan_log(text, [&](const wire::DronecanLogEvent& e) {
    ++events;
    if (e.kind == wire::DronecanLogEvent::Kind::kTransfer) {
      std::string error;
      (void)wire::dronecan_fields(e.id.data_type_id, e.transfer.payload, error).dump();
    }
  });
  if (stats.frames > stats.lines || events > stats.lines) __builtin_trap();
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::string log;
  TimeNs t = 1'700'000'000 * kNsPerS;
  auto add = [&](auto message, std::uint8_t transfer_id) {
    std::array<std::uint8_t, 64> payload{};
    const std::size_t n = message.encode(payload);
    std::array<can_frame, 16> frames{};
    can::CanId id;
    id.data_type_id = decltype(message)::kId;
    id.source = 10;
    const std::size_t count = can::encode_transfer(id, decltype(message)::kSignature, transfer_id,
                                                   std::span<const std::uint8_t>(payload.data(), n), frames);
    for (std::size_t k = 0; k < count; ++k) log += wire::format_candump_line(t += 1000, "can0", frames[k]) + "\n";
  };
  can::NodeStatus status;
  status.uptime_sec = 5;
  add(status, 1);
  can::BatteryInfo battery;
  battery.voltage_v = 16.0F;
  battery.model_name_length = 3;
  std::memcpy(battery.model_name.data(), "pm1", 3);
  add(battery, 2);
  can::EscStatus esc;
  esc.rpm = 1000;
  add(esc, 3);
  log += "(1700000001.000000) can0 123#R\n(1700000001.000001) can0 20000004#0004000000000000\n";
  return {std::vector<std::uint8_t>(log.begin(), log.end())};
}
