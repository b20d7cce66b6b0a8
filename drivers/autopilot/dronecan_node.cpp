#include "drivers/autopilot/dronecan_node.hpp"

namespace ballast::drivers::dronecan {

bool accepted_signature(std::uint16_t data_type_id, bool service, std::uint64_t& signature) {
  if (service) return false;
  switch (data_type_id) {
    case NodeStatus::kId:
      signature = NodeStatus::kSignature;
      return true;
    case BatteryInfo::kId:
      signature = BatteryInfo::kSignature;
      return true;
    case EscStatus::kId:
      signature = EscStatus::kSignature;
      return true;
    default:
      return false;
  }
}

void DroneCanNode::step(TimeNs now_ns, TimeNs timeout_ns) {
  if (boot_ns_ < 0) boot_ns_ = now_ns;
  TimeNs wait_ns = timeout_ns;
  for (int i = 0; i < 256; ++i) {  // bounded drain
    can_frame frame{};
    TimeNs stamp_ns = 0;
    if (transport_->receive(frame, stamp_ns, wait_ns) != ReceiveResult::kFrame) break;
    wait_ns = 0;
    Transfer t;
    if (reassembler_.accept(frame, now_ns, t)) handle(t);
  }
  if (now_ns >= next_status_ns_) {
    NodeStatus s;
    s.uptime_sec = static_cast<std::uint32_t>((now_ns - boot_ns_) / kNsPerS);
    s.health = config_.health;
    s.mode = config_.mode;
    if (publish(s, status_transfer_id_)) ++stats_.node_status_sent;
    next_status_ns_ = now_ns + config_.node_status_period_ns;
  }
}

void DroneCanNode::handle(const Transfer& t) {
  switch (t.id.data_type_id) {
    case BatteryInfo::kId: {
      BatteryInfo b;
      if (!BatteryInfo::decode(t.payload, b)) {
        ++stats_.decode_errors;
        return;
      }
      ++stats_.battery_infos;
      battery_.stamp_ns = t.stamp_ns;
      battery_.source_node = t.id.source;
      battery_.voltage_v = b.voltage_v;
      battery_.current_a = b.current_a;
      battery_.temperature_k = b.temperature_k;
      battery_.remaining_capacity_wh = b.remaining_capacity_wh;
      battery_.full_charge_capacity_wh = b.full_charge_capacity_wh;
      battery_.state_of_charge_pct = b.state_of_charge_pct;
      battery_.status_flags = b.status_flags;
      return;
    }
    case EscStatus::kId: {
      EscStatus e;
      if (!EscStatus::decode(t.payload, e) || e.esc_index >= kMaxEscs) {
        ++stats_.decode_errors;
        return;
      }
      ++stats_.esc_statuses;
      escs_[e.esc_index] = {t.stamp_ns, e};
      return;
    }
    case NodeStatus::kId:
      ++stats_.node_statuses_heard;
      return;
    default:
      return;
  }
}

}  // namespace ballast::drivers::dronecan
