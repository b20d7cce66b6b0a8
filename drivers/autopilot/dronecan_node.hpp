#pragma once
// The flight computer as a DroneCAN node: publishes its NodeStatus at 1 Hz (the DroneCAN requirement
// for every node, period ≤ 1 s), listens to the power module's BatteryInfo and the ESCs' Status, and
// keeps the latest battery state for the mission's reserve logic. step() is one bounded, non-blocking
// iteration; after construction nothing allocates.
#include <array>
#include <cstdint>

#include "core/time.hpp"
#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_codec.hpp"
#include "drivers/autopilot/dronecan_messages.hpp"

namespace ballast::drivers::dronecan {

struct NodeConfig {
  std::uint8_t node_id = 100;  ///< 1 … 127, unique on the bus
  std::uint8_t priority = 16;
  TimeNs node_status_period_ns = kNsPerS;
  std::uint8_t health = NodeStatus::kOk;
  std::uint8_t mode = NodeStatus::kOperational;
};

/// The battery as the mission reads it.
struct BatteryReading {
  TimeNs stamp_ns = 0;  ///< 0 = never heard
  std::uint8_t source_node = 0;
  float voltage_v = 0;
  float current_a = 0;
  float temperature_k = 0;
  float remaining_capacity_wh = 0;
  float full_charge_capacity_wh = 0;
  std::uint8_t state_of_charge_pct = 0;
  std::uint16_t status_flags = 0;
};

struct EscReading {
  TimeNs stamp_ns = 0;
  EscStatus status;
};

struct NodeStats {
  std::uint64_t node_status_sent = 0;
  std::uint64_t send_back_pressure = 0;
  std::uint64_t battery_infos = 0;
  std::uint64_t esc_statuses = 0;
  std::uint64_t node_statuses_heard = 0;
  std::uint64_t decode_errors = 0;  ///< a reassembled transfer that did not decode
};

/// The types this node accepts (the reassembler's lookup).
bool accepted_signature(std::uint16_t data_type_id, bool service, std::uint64_t& signature);

class DroneCanNode {
 public:
  static constexpr std::size_t kMaxEscs = 8;

  DroneCanNode(const NodeConfig& config, CanTransport& transport) : config_(config), transport_(&transport) {}

  /// Receives for up to `timeout_ns`, drains what is queued, and sends NodeStatus when due at `now_ns`.
  void step(TimeNs now_ns, TimeNs timeout_ns = 0);
  /// Publishes any message (the HIL power-module emulator uses this for BatteryInfo).
  template <class M>
  bool publish(const M& message, std::uint8_t& transfer_id);

  [[nodiscard]] const BatteryReading& battery() const { return battery_; }
  [[nodiscard]] const std::array<EscReading, kMaxEscs>& escs() const { return escs_; }
  [[nodiscard]] const NodeStats& stats() const { return stats_; }
  [[nodiscard]] const ReassemblerStats& reassembler_stats() const { return reassembler_.stats(); }
  [[nodiscard]] TimeNs boot_ns() const { return boot_ns_; }

 private:
  void handle(const Transfer& t);

  NodeConfig config_;
  CanTransport* transport_;
  Reassembler reassembler_{&accepted_signature};
  std::array<can_frame, 40> tx_frames_{};
  std::array<std::uint8_t, kMaxTransferPayload> tx_payload_{};
  TimeNs boot_ns_ = -1;
  TimeNs next_status_ns_ = 0;
  std::uint8_t status_transfer_id_ = 0;
  BatteryReading battery_;
  std::array<EscReading, kMaxEscs> escs_{};
  NodeStats stats_;
};

template <class M>
bool DroneCanNode::publish(const M& message, std::uint8_t& transfer_id) {
  const std::size_t n = message.encode(tx_payload_);
  CanId id;
  id.priority = config_.priority;
  id.data_type_id = M::kId;
  id.source = config_.node_id;
  const std::size_t frames =
      encode_transfer(id, M::kSignature, transfer_id, std::span<const std::uint8_t>(tx_payload_.data(), n), tx_frames_);
  transfer_id = static_cast<std::uint8_t>((transfer_id + 1) & 0x1F);
  for (std::size_t k = 0; k < frames; ++k) {
    const SendResult r = transport_->send(tx_frames_[k]);
    if (r != SendResult::kSent) {
      ++stats_.send_back_pressure;  // a transfer cut short is discarded by receivers (toggle/CRC)
      return false;
    }
  }
  return frames > 0;
}

}  // namespace ballast::drivers::dronecan
