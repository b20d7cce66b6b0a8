// Fuzz target: Ouster lidar packets into the scan assembler, both profiles. The first input byte picks
// the profile and how the rest is cut into packets, so the frame logic (late, duplicate, out-of-order,
// restarts) is exercised across packets, not only single-packet parsing.
#include <array>

#include "drivers/ouster/ouster_packet_writer.hpp"
#include "drivers/ouster/scan_assembler.hpp"
#include "fuzz_target.hpp"

namespace {

using namespace ballast;
using namespace ballast::drivers::ouster;

SensorInfo sensor(LidarProfile profile) {
  SensorInfo info;
  info.beams = 16;              // small so inputs stay small; the layout code is the same for 64 beams
  info.columns_per_frame = 64;  // 4 packets per frame: frame boundaries come often
  info.columns_per_packet = 16;
  info.column_window_last = 63;
  info.profile = profile;
  info.initialization_id = 0x123456;
  for (int b = 0; b < 16; ++b) {
    info.beam_altitude_deg.push_back(15.0 - 2.0 * b);
    info.beam_azimuth_deg.push_back(b % 2 == 0 ? 3.0 : -3.0);
    info.pixel_shift_by_row.push_back(b % 4);
  }
  info.lidar_origin_to_beam_origin_mm = 27.67;
  return info;
}

class Sink : public ScanSink {
 public:
  explicit Sink(const SensorInfo& info) {
    for (auto& s : scans_) s.reset(info.beams, info.columns_per_frame);
  }
  LidarScan* acquire_scan() override { return &scans_[next_++ % scans_.size()]; }
  void publish_scan(LidarScan& scan) override {
    // Touch what mapping would read, so a bad index shows under the sanitizers.
    volatile float sink = 0;
    for (std::size_t i = 0; i < scan.size(); i += 97) sink = sink + scan.points_sensor[i].x();
    (void)sink;
  }

 private:
  std::array<LidarScan, 2> scans_{};
  std::size_t next_ = 0;
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const SensorInfo legacy = sensor(LidarProfile::kLegacy);
  static const SensorInfo rng19 = sensor(LidarProfile::kRng19Rfl8Sig16Nir16);
  // Built once per profile (the tables are start-up work); reset_state() gives every input a fresh start.
  static Sink legacy_sink(legacy);
  static Sink rng19_sink(rng19);
  static ScanAssembler legacy_assembler(legacy, legacy_sink);
  static ScanAssembler rng19_assembler(rng19, rng19_sink);
  ScanAssembler& assembler = (data[0] & 1) != 0 ? rng19_assembler : legacy_assembler;
  assembler.reset_state();
  const std::size_t packet = assembler.layout().packet_bytes;
  std::size_t offset = 1;
  // Whole packets, then whatever is left as one (usually wrong-size) packet.
  while (offset < size) {
    const std::size_t n = size - offset >= packet ? packet : size - offset;
    (void)assembler.add_packet(std::span(data + offset, n));
    offset += n;
  }
  assembler.flush();
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  for (LidarProfile profile : {LidarProfile::kLegacy, LidarProfile::kRng19Rfl8Sig16Nir16}) {
    const SensorInfo info = sensor(profile);
    const PacketWriter writer(info);
    LidarScan scan;
    scan.reset(info.beams, info.columns_per_frame);
    for (std::size_t c = 0; c < scan.columns; ++c) {
      scan.column_valid[c] = 1;
      scan.column_stamp_ns[c] = static_cast<TimeNs>(1'000'000 + c * 195'312);
      for (std::size_t r = 0; r < scan.rings; ++r)
        scan.range_mm[scan.index(r, c)] = static_cast<std::uint32_t>(500 + 37 * r + c);
    }
    std::vector<std::uint8_t> packet(writer.layout().packet_bytes);
    for (std::uint32_t frame = 7; frame < 9; ++frame) {
      scan.frame_id = frame;
      std::vector<std::uint8_t> seed = {static_cast<std::uint8_t>(profile == LidarProfile::kLegacy ? 0 : 1)};
      for (std::uint16_t first : {std::uint16_t{0}, std::uint16_t{16}, std::uint16_t{48}}) {
        (void)writer.write_lidar_packet(scan, first, packet);
        seed.insert(seed.end(), packet.begin(), packet.end());
      }
      out.push_back(std::move(seed));
    }
  }
  return out;
}
