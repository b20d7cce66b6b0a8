#pragma once
// Assembles Ouster lidar packets into whole scans (ballast::LidarScan), in caller-provided storage.
//
// Storage comes from a ScanSink: acquire_scan() lends a LidarScan already sized with reset(beams,
// columns_per_frame) — for the flight program a slot of the rt scan Pool; publish_scan() hands the
// filled scan on (push its handle into the SPSC ring to mapping). The assembler never allocates
// after construction, so one receive task can run it at packet rate on a little core.
//
// Frame logic (DESIGN §4, issue 9): a scan is keyed by frame_id; columns by measurement_id.
//  - A scan is delivered as soon as every column of the column window has arrived, or when a packet
//    of a newer frame arrives (then it is incomplete: missing_columns > 0, column_valid marks gaps).
//  - A column already filled is a duplicate: counted, the first copy kept.
//  - A column whose measurement id is lower than the previous one of the same frame is out of order:
//    counted, stored.
//  - A packet of a frame already delivered (or up to kLateFrames older) is late: counted, dropped.
//    Further back than that is taken as a sensor restart and starts a new scan.
//  - Columns with an invalid status carry no data: counted, left missing.
#include <cstdint>
#include <span>

#include "core/lidar_scan.hpp"
#include "core/time.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet.hpp"
#include "drivers/ouster/xyz_lut.hpp"

namespace ballast::drivers::ouster {

/// Where scans come from and go to. Implementations must not block.
class ScanSink {
 public:
  virtual ~ScanSink() = default;
  /// A scan to fill, sized rings × columns; nullptr when none is free (the frame is then dropped, counted).
  virtual LidarScan* acquire_scan() = 0;
  /// The filled scan; ownership returns to the sink.
  virtual void publish_scan(LidarScan& scan) = 0;
};

struct ScanAssemblerStats {
  std::uint64_t packets = 0;             ///< lidar packets offered
  std::uint64_t packets_wrong_size = 0;  ///< size does not match profile × beams
  std::uint64_t packets_bad_type = 0;    ///< RNG19 packet_type ≠ 1
  std::uint64_t packets_init_id_mismatch =
      0;                           ///< RNG19 init_id differs from the metadata (kept; metadata may be stale)
  std::uint64_t packets_late = 0;  ///< belong to a frame already delivered
  std::uint64_t columns = 0;       ///< columns stored
  std::uint64_t columns_invalid_status = 0;
  std::uint64_t columns_bad_measurement_id = 0;  ///< ≥ columns_per_frame or outside the column window
  std::uint64_t columns_duplicate = 0;
  std::uint64_t columns_out_of_order = 0;
  std::uint64_t scans_delivered = 0;
  std::uint64_t scans_incomplete = 0;          ///< delivered with missing columns
  std::uint64_t missing_columns = 0;           ///< summed over delivered scans
  std::uint64_t frames_skipped = 0;            ///< frame ids never seen between two scans
  std::uint64_t frames_dropped_no_buffer = 0;  ///< the sink had no free scan
  std::uint64_t scans_wrong_shape = 0;         ///< the sink lent a scan not sized beams × columns
};

class ScanAssembler {
 public:
  /// Frames this far behind the current one are late packets, not a restart.
  static constexpr int kLateFrames = 8;

  /// Builds the XYZ table and packet layout for `info` (allocates here, never later).
  ScanAssembler(const SensorInfo& info, ScanSink& sink);

  /// Offers one lidar packet (the UDP payload). Malformed packets are counted and ignored.
  /// Returns the packet-level verdict.
  PacketError add_packet(std::span<const std::uint8_t> packet);

  /// Delivers the scan in progress, if any, as it is (e.g. when the sensor went silent).
  void flush();
  /// Delivers the scan in progress, then forgets every frame seen and zeroes the statistics (the sensor
  /// was restarted or reconfigured with the same intrinsics). Keeps the tables: no allocation.
  void reset_state();

  [[nodiscard]] const ScanAssemblerStats& stats() const { return stats_; }
  [[nodiscard]] const PacketLayout& layout() const { return layout_; }
  [[nodiscard]] const SensorInfo& info() const { return info_; }
  [[nodiscard]] const XyzLut& lut() const { return lut_; }

 private:
  void store_column(const LidarPacketView& view, std::size_t index, const ColumnHeader& header);
  bool begin_frame(std::uint16_t frame_id);
  void deliver();
  [[nodiscard]] std::uint16_t window_position(std::uint16_t measurement_id) const;

  SensorInfo info_;
  PacketLayout layout_;
  XyzLut lut_;
  ScanSink* sink_;
  ScanAssemblerStats stats_;

  LidarScan* current_ = nullptr;  // scan being filled, or null
  std::uint16_t current_frame_ = 0;
  bool have_current_ = false;  // a frame is in progress (current_ may still be null: no buffer)
  std::uint16_t filled_ = 0;
  int last_position_ = -1;
  bool have_last_frame_ = false;  // some frame was started before
  std::uint16_t last_frame_ = 0;  // the last frame started (delivered or in progress)
  TimeNs first_stamp_ns_ = 0;
};

}  // namespace ballast::drivers::ouster
