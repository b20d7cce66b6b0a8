#include "drivers/ouster/scan_assembler.hpp"

#include <limits>

namespace ballast::drivers::ouster {

ScanAssembler::ScanAssembler(const SensorInfo& info, ScanSink& sink)
    : info_(info), layout_(PacketLayout::for_sensor(info)), lut_(info), sink_(&sink) {}

std::uint16_t ScanAssembler::window_position(std::uint16_t m) const {
  const int w = info_.columns_per_frame;
  return static_cast<std::uint16_t>((static_cast<int>(m) - static_cast<int>(info_.column_window_first) + w) % w);
}

PacketError ScanAssembler::add_packet(std::span<const std::uint8_t> packet) {
  ++stats_.packets;
  const LidarPacketView view(layout_, packet);
  const PacketError error = view.check();
  if (error == PacketError::kWrongSize) {
    ++stats_.packets_wrong_size;
    return error;
  }
  if (error == PacketError::kBadPacketType) {
    ++stats_.packets_bad_type;
    return error;
  }
  if (layout_.profile != LidarProfile::kLegacy && info_.initialization_id != 0 &&
      view.init_id() != info_.initialization_id) {
    ++stats_.packets_init_id_mismatch;
  }
  bool counted_late = false;
  for (std::size_t i = 0; i < layout_.columns_per_packet; ++i) {
    const ColumnHeader header = view.column(i, info_.columns_per_frame);
    if (!have_current_ || header.frame_id != current_frame_) {
      if (!begin_frame(header.frame_id)) {
        if (!counted_late) ++stats_.packets_late;
        counted_late = true;
        continue;
      }
    }
    store_column(view, i, header);
  }
  return PacketError::kNone;
}

bool ScanAssembler::begin_frame(std::uint16_t frame_id) {
  // Called when frame_id is not the frame in progress.
  if (have_last_frame_) {
    const auto behind = static_cast<std::int16_t>(static_cast<std::uint16_t>(last_frame_ - frame_id));
    if (behind >= 0 && behind <= kLateFrames) return false;  // already delivered, or older: late
    const auto ahead = static_cast<std::uint16_t>(frame_id - last_frame_);
    if (ahead > 1 && ahead < 0x8000) stats_.frames_skipped += ahead - 1U;
  }
  if (have_current_) deliver();
  have_current_ = true;
  current_frame_ = frame_id;
  have_last_frame_ = true;
  last_frame_ = frame_id;
  filled_ = 0;
  last_position_ = -1;
  first_stamp_ns_ = std::numeric_limits<TimeNs>::max();
  current_ = sink_->acquire_scan();
  if (current_ == nullptr) {
    ++stats_.frames_dropped_no_buffer;
  } else if (current_->rings != info_.beams || current_->columns != info_.columns_per_frame ||
             current_->size() != static_cast<std::size_t>(info_.beams) * info_.columns_per_frame ||
             current_->column_valid.size() != info_.columns_per_frame) {
    ++stats_.scans_wrong_shape;
    sink_->publish_scan(*current_);  // hand it back untouched; never resize (that would allocate)
    current_ = nullptr;
  } else {
    current_->clear();
    current_->frame_id = frame_id;
  }
  return true;
}

void ScanAssembler::store_column(const LidarPacketView& view, std::size_t index, const ColumnHeader& header) {
  if (header.measurement_id >= info_.columns_per_frame || !info_.in_window(header.measurement_id)) {
    ++stats_.columns_bad_measurement_id;
    return;
  }
  if (!header.valid) {
    ++stats_.columns_invalid_status;
    return;
  }
  if (current_ == nullptr) return;  // frame dropped for lack of a buffer (counted once in begin_frame)
  const std::size_t m = header.measurement_id;
  if (current_->column_valid[m] != 0) {
    ++stats_.columns_duplicate;
    return;
  }
  const int position = window_position(header.measurement_id);
  if (position < last_position_) ++stats_.columns_out_of_order;
  last_position_ = position;

  LidarScan& scan = *current_;
  const std::size_t columns = scan.columns;
  for (std::size_t ring = 0; ring < layout_.beams; ++ring) {
    const ChannelData c = view.channel(index, ring);
    const std::size_t i = ring * columns + m;
    scan.range_mm[i] = c.range_mm;
    scan.reflectivity[i] = c.reflectivity;
    scan.signal[i] = c.signal;
    scan.near_ir[i] = c.near_ir;
    if (c.range_mm != 0) scan.points_sensor[i] = lut_.point(ring, m, c.range_mm);
  }
  const auto stamp = static_cast<TimeNs>(header.timestamp_ns);
  scan.column_stamp_ns[m] = stamp;
  scan.column_valid[m] = 1;
  if (stamp < first_stamp_ns_) first_stamp_ns_ = stamp;
  ++filled_;
  ++stats_.columns;
  if (filled_ == info_.columns_in_window()) deliver();
}

void ScanAssembler::deliver() {
  if (!have_current_) return;
  have_current_ = false;
  if (current_ == nullptr) return;
  LidarScan& scan = *current_;
  current_ = nullptr;
  scan.missing_columns = static_cast<std::uint32_t>(info_.columns_in_window() - filled_);
  scan.stamp_ns = filled_ > 0 ? first_stamp_ns_ : 0;
  ++stats_.scans_delivered;
  if (scan.missing_columns > 0) {
    ++stats_.scans_incomplete;
    stats_.missing_columns += scan.missing_columns;
  }
  sink_->publish_scan(scan);
}

void ScanAssembler::flush() { deliver(); }

void ScanAssembler::reset_state() {
  deliver();
  current_ = nullptr;
  have_current_ = false;
  have_last_frame_ = false;
  filled_ = 0;
  last_position_ = -1;
  stats_ = ScanAssemblerStats{};
}

}  // namespace ballast::drivers::ouster
